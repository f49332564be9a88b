spoutdem_test(test_catalog
  SOURCES test_catalog.cpp test_query.cpp
  DEPS spoutdem::catalog SQLite::SQLite3)
