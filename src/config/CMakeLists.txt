spoutdem_module(config
  SOURCES manifest.cpp reader.cpp scene.cpp checks.cpp
  DEPS spoutdem::core
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
