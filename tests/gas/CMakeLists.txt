spoutdem_test(test_gas SOURCES test_gas.cpp DEPS spoutdem::gas LABELS verification)
