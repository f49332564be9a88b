spoutdem_test(test_closures SOURCES test_drag.cpp DEPS spoutdem::closures LABELS unit)
