spoutdem_module(collisions
  SOURCES rules.cpp prediction.cpp wall_flight.cpp cell_list.cpp flight_set.cpp search_cells.cpp search_nlist.cpp event_engine.cpp growth.cpp
  DEPS spoutdem::particles spoutdem::geometry spoutdem::core
  PRIVATE_DEPS OpenMP::OpenMP_CXX)
