#include "spoutdem/core/logging.hpp"

#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/sinks/stdout_sinks.h>

#include <mutex>

#include "spoutdem/core/error.hpp"

namespace spoutdem {
namespace {
std::shared_ptr<spdlog::logger>& logger_ptr() {
  static std::shared_ptr<spdlog::logger> logger = [] {
    auto console = std::make_shared<spdlog::sinks::stderr_sink_mt>();
    console->set_pattern("[%H:%M:%S] %^%l%$ %v");
    auto l = std::make_shared<spdlog::logger>("spoutdem", console);
    l->set_level(spdlog::level::info);
    l->flush_on(spdlog::level::info);
    return l;
  }();
  return logger;
}
}  // namespace

spdlog::logger& log() {
  return *logger_ptr();
}

void log_to_file(const std::filesystem::path& file) {
  try {
    auto sink = std::make_shared<spdlog::sinks::basic_file_sink_mt>(file.string(), false);
    sink->set_pattern("[%Y-%m-%d %H:%M:%S.%e] %l %v");
    logger_ptr()->sinks().push_back(sink);
  } catch (const spdlog::spdlog_ex& e) {
    throw RuntimeError("cannot open log file " + file.string() + ": " + e.what());
  }
}

void log_close_files() {
  auto& sinks = logger_ptr()->sinks();
  if (sinks.size() > 1) sinks.erase(sinks.begin() + 1, sinks.end());
}

void log_set_console_level(spdlog::level::level_enum level) {
  logger_ptr()->sinks().front()->set_level(level);
}

}  // namespace spoutdem
