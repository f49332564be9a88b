spoutdem_module(particles
  SOURCES particle_store.cpp size_distribution.cpp insertion.cpp
  DEPS spoutdem::core)
