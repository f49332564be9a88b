spoutdem_test(test_coupling SOURCES test_mapping.cpp test_exchange.cpp DEPS spoutdem::coupling spoutdem::closures LABELS unit)
