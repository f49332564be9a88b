// Logging set-up: spdlog to the console and, for a run, to its log.txt. Modules log through
// spoutdem::log() so that the run's sinks receive every line.
#pragma once

#include <spdlog/logger.h>

#include <filesystem>
#include <memory>

namespace spoutdem {

/// The process logger (console sink on stderr at first).
spdlog::logger& log();

/// Adds a file sink (appending) for a run's log.txt; returns false with errno kept if it cannot
/// open.
void log_to_file(const std::filesystem::path& file);
/// Removes every file sink (the console sink stays).
void log_close_files();
/// Quiet console (tests); warnings and errors still print.
void log_set_console_level(spdlog::level::level_enum level);

}  // namespace spoutdem
