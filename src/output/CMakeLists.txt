spoutdem_module(output
  SOURCES snapshot.cpp
  DEPS spoutdem::particles spoutdem::core
  PRIVATE_DEPS spoutdem::checkpoint HDF5::HDF5)
