spoutdem_test(test_soft_physics SOURCES test_soft_impacts.cpp test_soft_engine.cpp
  test_soft_statics.cpp
  DEPS spoutdem::soft LABELS verification)
