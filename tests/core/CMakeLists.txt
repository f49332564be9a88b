spoutdem_test(test_core SOURCES test_core.cpp DEPS spoutdem::core LABELS unit)
