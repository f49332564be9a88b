spoutdem_test(test_grid SOURCES test_grid.cpp DEPS spoutdem::grid LABELS unit)
