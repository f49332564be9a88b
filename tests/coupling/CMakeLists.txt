spoutdem_test(test_coupling SOURCES test_mapping.cpp test_exchange.cpp DEPS spoutdem::coupling spoutdem::closures spoutdem::sim spoutdem::config LABELS unit)
