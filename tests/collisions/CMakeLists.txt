spoutdem_test(test_collisions SOURCES test_rules.cpp test_event_engine.cpp test_event_queue.cpp test_growth.cpp test_lanes.cpp test_cell_bins.cpp
  DEPS spoutdem::collisions LABELS unit)
spoutdem_test(test_collisions_physics SOURCES test_physics.cpp
  DEPS spoutdem::collisions LABELS verification)
spoutdem_test(test_collisions_statics SOURCES test_statics.cpp
  DEPS spoutdem::collisions LABELS verification)
