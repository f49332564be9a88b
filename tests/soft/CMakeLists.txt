spoutdem_test(test_soft_physics SOURCES test_soft_impacts.cpp test_soft_engine.cpp
  test_soft_statics.cpp test_soft_reference.cpp reference_engine.cpp
  DEPS spoutdem::soft OpenMP::OpenMP_CXX LABELS verification)
