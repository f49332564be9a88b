spoutdem_module(closures
  SOURCES drag.cpp
  DEPS spoutdem::core)
