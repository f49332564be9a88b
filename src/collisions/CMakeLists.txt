spoutdem_module(collisions
  SOURCES rules.cpp wall_flight.cpp
  DEPS spoutdem::particles spoutdem::geometry spoutdem::config spoutdem::core)
