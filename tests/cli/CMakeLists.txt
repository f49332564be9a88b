spoutdem_test(test_cli SOURCES test_cli.cpp DEPS nlohmann_json::nlohmann_json LABELS service)
spoutdem_test(test_jobs_smoke SOURCES test_jobs_smoke.cpp
  DEPS spoutdem::checkpoint nlohmann_json::nlohmann_json LABELS service)
