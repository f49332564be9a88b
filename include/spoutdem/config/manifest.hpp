// Manifest parsing: JSON text (schemas/job.schema.json) -> immutable JobConfig, with defaults
// filled in, --set overrides applied and semantic checks run. Every problem is reported with its
// JSON pointer, the offending value and the rule; nothing is written by this module.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "spoutdem/config/job_config.hpp"
#include "spoutdem/core/error.hpp"

namespace spoutdem::config {

/// One problem in a manifest.
struct ManifestIssue {
  std::string pointer;  ///< JSON pointer ("" for the whole document)
  std::string value;    ///< the offending value, abbreviated
  std::string rule;     ///< what it breaks
};

/// Thrown when a manifest is refused; what() lists every issue as "source: pointer: value: rule".
class ManifestError : public InputError {
 public:
  ManifestError(std::string source, std::vector<ManifestIssue> issues);
  const std::string& source() const { return source_; }
  const std::vector<ManifestIssue>& issues() const { return issues_; }

 private:
  std::string source_;
  std::vector<ManifestIssue> issues_;
};

/// Arrays and objects may nest at most this deep (a manifest needs 5 levels); deeper documents and
/// --set values are refused before they are read, so that no reader recurses without bound.
inline constexpr int kMaxNestingDepth = 64;

/// `--set POINTER=VALUE`; VALUE is JSON (a bare word that is not JSON is taken as a string).
struct Override {
  std::string pointer;
  std::string value;
};
/// Splits "POINTER=VALUE"; throws InputError if there is no '=' or the pointer is malformed.
Override parse_override(std::string_view text);

struct ParsedManifest {
  JobConfig config;
  std::string resolved_json;  ///< canonical resolved manifest (sorted keys, defaults filled)
  std::string sha256;         ///< SHA-256 of resolved_json: the manifest identity in checkpoints
  /// Valid but probably unintended (e.g. a nozzle that starts after the run ends): validate
  /// prints them, a run logs them.
  std::vector<ManifestIssue> warnings;
};

/// Parses manifest text. source names it in messages (usually the file path).
ParsedManifest parse_manifest(std::string_view text, std::string_view source,
                              const std::vector<Override>& overrides = {});
/// Reads and parses a manifest file (a missing or unreadable file is a ManifestError too).
ParsedManifest load_manifest(const std::filesystem::path& file,
                             const std::vector<Override>& overrides = {});

}  // namespace spoutdem::config
