spoutdem_module(diagnostics SOURCES psd.cpp bed_pressure.cpp
  DEPS spoutdem::particles spoutdem::grid spoutdem::core)
