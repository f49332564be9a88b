spoutdem_test(test_cli SOURCES test_cli.cpp DEPS nlohmann_json::nlohmann_json LABELS service)
