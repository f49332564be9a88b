spoutdem_module(sim
  SOURCES simulation.cpp
  DEPS spoutdem::collisions spoutdem::particles spoutdem::geometry spoutdem::config spoutdem::core)
