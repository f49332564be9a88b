spoutdem_test(test_gas SOURCES test_gas.cpp test_gas_momentum.cpp test_gas_threads.cpp test_inlet_channel.cpp DEPS spoutdem::gas LABELS verification)
