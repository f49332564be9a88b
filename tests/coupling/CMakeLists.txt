spoutdem_test(test_coupling SOURCES test_mapping.cpp DEPS spoutdem::coupling LABELS unit)
