spoutdem_test(test_collisions SOURCES test_rules.cpp DEPS spoutdem::collisions LABELS unit)
