spoutdem_test(test_grid SOURCES test_grid.cpp DEPS spoutdem::grid spoutdem::sim spoutdem::config LABELS unit)
