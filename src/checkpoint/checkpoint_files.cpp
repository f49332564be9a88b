// Checkpoint file names, listing, the CorruptCheckpoint error and falling back past corrupt files.
#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <system_error>

#include "spoutdem/checkpoint/checkpoint.hpp"
#include "spoutdem/core/logging.hpp"

namespace spoutdem::checkpoint {

namespace fs = std::filesystem;

CorruptCheckpoint::CorruptCheckpoint(const fs::path& file, const std::string& reason)
    : CorruptCheckpoint(file, reason, "checkpoint " + file.string() + " is corrupt: " + reason) {}

CorruptCheckpoint::CorruptCheckpoint(fs::path file, std::string reason, const std::string& message)
    : RuntimeError(message), file_(std::move(file)), reason_(std::move(reason)) {}

std::string checkpoint_file_name(std::uint64_t step) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "ckpt_%012" PRIu64 ".h5", step);
  return buf;
}

std::string failed_checkpoint_file_name(std::uint64_t step) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "failed_%012" PRIu64 ".h5", step);
  return buf;
}

namespace {
/// The step of a checkpoint file name, or nullopt for any other name (temporaries start with '.').
std::optional<std::uint64_t> step_of(const std::string& name) {
  constexpr std::string_view kPrefix = "ckpt_";
  constexpr std::string_view kSuffix = ".h5";
  if (name.size() < kPrefix.size() + 12 + kSuffix.size()) return std::nullopt;
  if (!name.starts_with(kPrefix) || !name.ends_with(kSuffix)) return std::nullopt;
  const std::string digits =
      name.substr(kPrefix.size(), name.size() - kPrefix.size() - kSuffix.size());
  if (digits.size() > 20 ||
      !std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return std::nullopt;
  try {
    return std::stoull(digits);
  } catch (const std::out_of_range&) {
    return std::nullopt;
  }
}
}  // namespace

std::vector<fs::path> list_checkpoints(const fs::path& dir) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) return {};
  std::vector<std::pair<std::uint64_t, fs::path>> found;
  fs::directory_iterator it(dir, ec);
  if (ec) throw RuntimeError("cannot list checkpoint folder " + dir.string() + ": " + ec.message());
  for (const fs::directory_entry& e : it) {
    const auto step = step_of(e.path().filename().string());
    if (step && e.is_regular_file(ec)) found.emplace_back(*step, e.path());
  }
  std::sort(found.begin(), found.end());
  std::vector<fs::path> out;
  out.reserve(found.size());
  for (auto& [step, p] : found) out.push_back(std::move(p));
  return out;
}

std::optional<Loaded> load_newest_valid(const fs::path& dir,
                                        const std::string& expected_manifest_sha256) {
  const std::vector<fs::path> files = list_checkpoints(dir);
  if (files.empty()) return std::nullopt;
  std::string reasons;
  for (std::size_t k = files.size(); k-- > 0;) {
    try {
      Loaded out;
      out.state = read_checkpoint(files[k], expected_manifest_sha256, &out.info);
      return out;
    } catch (const CorruptCheckpoint& e) {
      const std::string name = files[k].filename().string();
      reasons += (reasons.empty() ? "" : "; ") + name + ": " + e.reason();
      if (k > 0) {
        log().warn("checkpoint {} is corrupt ({}); falling back to {}", name, e.reason(),
                   files[k - 1].filename().string());
      } else {
        log().error("checkpoint {} is corrupt ({}); no older checkpoint to fall back to", name,
                    e.reason());
      }
    }
  }
  const std::string reason =
      "all " + std::to_string(files.size()) + " checkpoints are corrupt (" + reasons + ")";
  throw CorruptCheckpoint(dir, reason, "no valid checkpoint in " + dir.string() + ": " + reason);
}

}  // namespace spoutdem::checkpoint
