spoutdem_test(test_gas SOURCES test_gas.cpp test_gas_momentum.cpp DEPS spoutdem::gas LABELS verification)
