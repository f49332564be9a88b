// Helpers of the config tests: paths of the test manifests, parsing that returns the issues
// instead of throwing, and editing manifests as JSON.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "spoutdem/config/manifest.hpp"
#include "testutil/testutil.hpp"

namespace spoutdem::config::test {

using Json = nlohmann::json;

inline std::filesystem::path manifests_dir() {
  return testutil::source_dir() / "tests" / "data" / "manifests";
}

inline std::string minimal_text() {
  return testutil::read_file(manifests_dir() / "minimal.json");
}
inline std::string full_text() {
  return testutil::read_file(manifests_dir() / "full.json");
}

/// The issues of a refused manifest; empty if it was accepted.
inline std::vector<ManifestIssue> issues_of(std::string_view text,
                                            const std::vector<Override>& overrides = {}) {
  try {
    parse_manifest(text, "test.json", overrides);
  } catch (const ManifestError& e) {
    return e.issues();
  }
  return {};
}

/// Whether an issue names exactly this pointer.
inline bool names(const std::vector<ManifestIssue>& issues, const std::string& pointer) {
  for (const auto& i : issues)
    if (i.pointer == pointer) return true;
  return false;
}

inline std::string describe(const std::vector<ManifestIssue>& issues) {
  std::string out;
  for (const auto& i : issues) out += "  " + i.pointer + ": " + i.value + ": " + i.rule + "\n";
  return out.empty() ? "  (accepted)\n" : out;
}

/// text with an edit applied to its JSON.
inline std::string edited(const std::string& text, const std::function<void(Json&)>& edit) {
  Json j = Json::parse(text);
  edit(j);
  return j.dump();
}

}  // namespace spoutdem::config::test
