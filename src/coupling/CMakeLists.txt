spoutdem_module(coupling
  SOURCES mapping.cpp exchange.cpp
  DEPS spoutdem::grid spoutdem::closures spoutdem::particles spoutdem::core
  PRIVATE_DEPS OpenMP::OpenMP_CXX)
