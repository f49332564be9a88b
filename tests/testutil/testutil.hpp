// Test helpers: scratch folders, running the CLI as a child process, reading files.
#pragma once

#include <sys/types.h>

#include <filesystem>
#include <string>
#include <vector>

namespace spoutdem::testutil {

/// A fresh folder under the system temp dir, removed on destruction.
class TempDir {
 public:
  explicit TempDir(const std::string& tag = "spoutdem");
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

struct ProcessResult {
  int exit_code = -1;  ///< exit status, or -1 if killed by a signal
  int signal = 0;      ///< the signal that killed it, or 0
  std::string output;  ///< stdout and stderr together
};

/// Runs argv (argv[0] a path) to completion, capturing output.
ProcessResult run_process(const std::vector<std::string>& argv,
                          const std::filesystem::path& cwd = {});

/// Starts argv in the background (output to log_file); returns the pid.
pid_t spawn_process(const std::vector<std::string>& argv, const std::filesystem::path& log_file);
/// Waits for pid; returns the same fields as run_process (output empty).
ProcessResult wait_process(pid_t pid);

/// Path of the spoutdem executable under test.
std::filesystem::path spoutdem_binary();
/// The repository root (for jobs/, schemas/).
std::filesystem::path source_dir();

std::string read_file(const std::filesystem::path& p);
void write_file(const std::filesystem::path& p, const std::string& text);

}  // namespace spoutdem::testutil
