spoutdem_module(coupling
  SOURCES mapping.cpp
  DEPS spoutdem::grid spoutdem::particles spoutdem::config spoutdem::core)
