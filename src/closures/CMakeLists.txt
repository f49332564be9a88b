spoutdem_module(closures
  SOURCES drag.cpp
  DEPS spoutdem::config spoutdem::core)
