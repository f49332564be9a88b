spoutdem_module(gas SOURCES gas_solver.cpp inlet_channel.cpp momentum_budget.cpp pressure_solver.cpp
  DEPS spoutdem::grid spoutdem::core
  PRIVATE_DEPS OpenMP::OpenMP_CXX)
