spoutdem_test(test_service SOURCES test_service.cpp
  DEPS spoutdem::checkpoint spoutdem::catalog nlohmann_json::nlohmann_json LABELS service)
