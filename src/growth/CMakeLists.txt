spoutdem_module(growth
  SOURCES merger.cpp
  DEPS spoutdem::particles spoutdem::core)
