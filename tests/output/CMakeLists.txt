# check_xdmf.py runs under Debian's /usr/bin/python3 (xml.etree + python3-h5py).
spoutdem_test(test_output
  SOURCES test_snapshot.cpp
  DEPS spoutdem::output spoutdem::grid spoutdem::checkpoint HDF5::HDF5
  LABELS unit)
