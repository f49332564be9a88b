spoutdem_test(test_checkpoint
  SOURCES test_checkpoint.cpp test_checkpoint_disk.cpp
  DEPS spoutdem::checkpoint HDF5::HDF5
  LABELS unit)
