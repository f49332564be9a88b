spoutdem_module(checkpoint
  SOURCES h5.cpp durable_file.cpp checkpoint_files.cpp checkpoint_write.cpp checkpoint_read.cpp
  DEPS spoutdem::sim spoutdem::spray spoutdem::particles spoutdem::core
  PRIVATE_DEPS HDF5::HDF5)
