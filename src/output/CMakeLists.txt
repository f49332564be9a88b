spoutdem_module(output
  SOURCES snapshot.cpp gas_snapshot.cpp
  DEPS spoutdem::spray spoutdem::particles spoutdem::grid spoutdem::core
  PRIVATE_DEPS spoutdem::checkpoint HDF5::HDF5)
