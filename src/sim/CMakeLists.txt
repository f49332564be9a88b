spoutdem_module(sim
  SOURCES simulation.cpp gas_coupling.cpp assemble.cpp
  DEPS spoutdem::spray spoutdem::growth spoutdem::soft spoutdem::collisions spoutdem::gas spoutdem::coupling spoutdem::grid spoutdem::closures
       spoutdem::particles spoutdem::geometry spoutdem::config spoutdem::core
  PRIVATE_DEPS OpenMP::OpenMP_CXX)
