spoutdem_module(coupling
  SOURCES mapping.cpp exchange.cpp
  DEPS spoutdem::grid spoutdem::closures spoutdem::particles spoutdem::config spoutdem::core)
