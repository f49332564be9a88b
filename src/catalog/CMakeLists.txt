spoutdem_module(catalog
  SOURCES catalog.cpp query.cpp format.cpp sqlite_handle.cpp
  DEPS spoutdem::core
  PRIVATE_DEPS SQLite::SQLite3)
