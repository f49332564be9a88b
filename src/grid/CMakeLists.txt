spoutdem_module(grid SOURCES field.cpp staggered_grid.cpp
  DEPS spoutdem::geometry spoutdem::core)
