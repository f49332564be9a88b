spoutdem_test(test_cli SOURCES test_cli.cpp DEPS nlohmann_json::nlohmann_json LABELS service)
spoutdem_test(test_jobs_smoke SOURCES test_jobs_smoke.cpp
  DEPS spoutdem::checkpoint nlohmann_json::nlohmann_json LABELS service)
# The stiff and extreme suite (tests/data/extreme/): each scene runs cleanly or is refused.
spoutdem_test(test_extreme SOURCES test_extreme.cpp
  DEPS spoutdem::checkpoint spoutdem::catalog LABELS verification)
