spoutdem_module(core
  SOURCES error.cpp rng.cpp hash.cpp logging.cpp fault.cpp
  DEPS Eigen3::Eigen spdlog::spdlog
  PRIVATE_DEPS OpenSSL::Crypto)
