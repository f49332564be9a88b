spoutdem_test(test_collisions SOURCES test_rules.cpp test_event_engine.cpp
  DEPS spoutdem::collisions LABELS unit)
