spoutdem_module(output
  SOURCES snapshot.cpp
  DEPS spoutdem::spray spoutdem::particles spoutdem::core
  PRIVATE_DEPS spoutdem::checkpoint HDF5::HDF5)
