// Bad input found by trying the program as a new user would (issue 13 item 4): nesting without
// bound, a nozzle that starts after a shortened run ends, inflow velocities beyond the low-Mach
// gas model, and the siblings (outputs more often than steps, more steps than can be counted).
// Each is refused naming its JSON pointer and the limit, or (when valid) warned about.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "config_test_util.hpp"

namespace spoutdem::config::test {
namespace {

std::string nested_arrays(int levels) {
  return std::string(static_cast<std::size_t>(levels), '[') + "0" +
         std::string(static_cast<std::size_t>(levels), ']');
}

std::string nested_objects(int levels) {
  std::string out;
  for (int i = 0; i < levels; ++i) out += "{\"a\":";
  out += "0";
  out += std::string(static_cast<std::size_t>(levels), '}');
  return out;
}

/// The pointer "/<token>" repeated n times.
std::string repeated(const std::string& token, int n) {
  std::string out;
  for (int i = 0; i < n; ++i) out += "/" + token;
  return out;
}

/// The minimal manifest with its description replaced by raw JSON text.
std::string with_description(const std::string& raw_json) {
  std::string text = edited(minimal_text(), [](Json& j) { j["description"] = "@@"; });
  text.replace(text.find("\"@@\""), 4, raw_json);
  return text;
}

std::string sprayed_text() {
  return testutil::read_file(testutil::source_dir() / "tests/data/service/sprayed.json");
}

std::string format_double(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

/// The speed of sound of the gas model's check: sqrt(gamma R T / M), gamma 1.4.
double sound_m_s(double temperature_K, double molar_mass_kg_mol) {
  return std::sqrt(1.4 * 8.314462618 * temperature_K / molar_mass_kg_mol);
}

const ManifestIssue* issue_at(const std::vector<ManifestIssue>& issues, const std::string& ptr) {
  for (const auto& i : issues)
    if (i.pointer == ptr) return &i;
  return nullptr;
}

TEST(BadInput, DeepNestingIsRefusedAtTheLimitInsteadOfCrashing) {
  // 100000 levels overflowed the stack of a recursive reader (exit 139); now the parse stops at
  // the first container past kMaxNestingDepth, which the pointer names.
  for (const std::string& doc : {nested_arrays(100000), nested_objects(100000)}) {
    const auto issues = issues_of(doc);
    ASSERT_EQ(issues.size(), 1u) << describe(issues);
    EXPECT_EQ(issues[0].pointer.size(), 2u * kMaxNestingDepth) << issues[0].pointer;
    EXPECT_NE(issues[0].rule.find("more than 64 levels"), std::string::npos) << issues[0].rule;
  }
  EXPECT_TRUE(names(issues_of(nested_objects(100000)), repeated("a", kMaxNestingDepth)));
  // Inside a manifest: the root is level 1, so the 63rd array under /description is the 64th
  // level (read, refused as not a string) and the 64th is past the limit.
  const auto at_limit = issues_of(with_description(nested_arrays(kMaxNestingDepth - 1)));
  ASSERT_TRUE(names(at_limit, "/description")) << describe(at_limit);
  EXPECT_EQ(at_limit.size(), 1u) << describe(at_limit);
  const auto past = issues_of(with_description(nested_arrays(kMaxNestingDepth)));
  EXPECT_TRUE(names(past, "/description" + repeated("0", kMaxNestingDepth - 1))) << describe(past);
  try {
    parse_manifest(with_description(nested_arrays(100000)), "deep.json");
    FAIL() << "accepted";
  } catch (const ManifestError& e) {
    EXPECT_NE(std::string(e.what()).find("deep.json: /description/0/0"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("the limit is 64"), std::string::npos) << e.what();
  }
}

TEST(BadInput, DeepSetValuesAreRefusedWithTheirPointer) {
  // The value lands at the pointer's depth: /description is level 2, so the value may bring 63.
  const auto ok = issues_of(minimal_text(), {parse_override("/description=" + nested_arrays(10))});
  EXPECT_TRUE(names(ok, "/description")) << describe(ok);  // not a string, but read
  const auto deep =
      issues_of(minimal_text(), {parse_override("/description=" + nested_arrays(100000))});
  ASSERT_EQ(deep.size(), 1u) << describe(deep);
  EXPECT_EQ(deep[0].pointer, "/description" + repeated("0", kMaxNestingDepth - 1));
  EXPECT_NE(deep[0].rule.find("--set"), std::string::npos) << deep[0].rule;
  EXPECT_NE(deep[0].rule.find("the limit is 64"), std::string::npos) << deep[0].rule;
  // Duplicate keys inside a --set value are named like those of the file.
  const auto dup =
      issues_of(minimal_text(), {parse_override(R"(/run={"end_time_s": 1, "end_time_s": 2})")});
  EXPECT_TRUE(names(dup, "/run/end_time_s")) << describe(dup);
}

TEST(BadInput, AShortenedRunLeavesALateNozzleInactiveWithAWarning) {
  // demo.json sprays from 0.15 s; a run shortened to 0.1 s is valid and its nozzle never sprays.
  const std::string demo = testutil::read_file(testutil::source_dir() / "jobs/demo.json");
  const ParsedManifest m =
      parse_manifest(demo, "demo.json", {parse_override("/run/end_time_s=0.1")});
  ASSERT_TRUE(m.config.spray);
  const NozzleConfig& n = m.config.spray->nozzles.at(0);
  EXPECT_EQ(n.start_time_s, 0.15);
  EXPECT_EQ(n.stop_time_s, n.start_time_s);  // an empty window: nothing is injected
  const ManifestIssue* w = issue_at(m.warnings, "/spray/nozzles/0/start_time_s");
  ASSERT_NE(w, nullptr);
  EXPECT_NE(w->rule.find("inactive"), std::string::npos) << w->rule;
  // The resolved manifest (what a run folder keeps and resume reads) leaves the derived stop
  // time out, so it reads back to the same scene and the same identity.
  const Json resolved = Json::parse(m.resolved_json);
  EXPECT_FALSE(resolved.at("spray").at("nozzles").at(0).contains("stop_time_s"));
  const ParsedManifest again = parse_manifest(m.resolved_json, "manifest.json");
  EXPECT_EQ(again.sha256, m.sha256);
  EXPECT_EQ(again.warnings.size(), m.warnings.size());
  // The full-length run still defaults the stop time to the run's end, without a warning.
  const ParsedManifest full = parse_manifest(demo, "demo.json");
  EXPECT_EQ(full.config.spray->nozzles.at(0).stop_time_s, full.config.run.end_time_s);
  EXPECT_EQ(issue_at(full.warnings, "/spray/nozzles/0/start_time_s"), nullptr);
}

TEST(BadInput, AStopTimeTheUserSetMustFollowTheStart) {
  const std::string text = sprayed_text();
  for (const char* stop : {"0.05", "0.02"}) {  // equal to the start, and before it
    SCOPED_TRACE(stop);
    const auto issues = issues_of(text, {parse_override("/spray/nozzles/0/start_time_s=0.05"),
                                         parse_override(std::string("/spray/nozzles/0/"
                                                                    "stop_time_s=") +
                                                        stop)});
    EXPECT_TRUE(names(issues, "/spray/nozzles/0/stop_time_s")) << describe(issues);
  }
  // Also when both lie past the run's end: set by the user, the window must make sense.
  const auto late = issues_of(text, {parse_override("/spray/nozzles/0/start_time_s=0.5"),
                                     parse_override("/spray/nozzles/0/stop_time_s=0.4")});
  EXPECT_TRUE(names(late, "/spray/nozzles/0/stop_time_s")) << describe(late);
  // A consistent window after the end is valid, with the warning.
  const ParsedManifest m = parse_manifest(text, "sprayed.json",
                                          {parse_override("/spray/nozzles/0/start_time_s=0.5"),
                                           parse_override("/spray/nozzles/0/stop_time_s=0.8")});
  EXPECT_NE(issue_at(m.warnings, "/spray/nozzles/0/start_time_s"), nullptr);
}

TEST(BadInput, InflowAboveMachZeroPointThreeIsRefusedNamingTheLimit) {
  const std::string text = sprayed_text();  // gas at the default 293.15 K, air
  const double c = sound_m_s(293.15, 0.028964);
  for (const char* key : {"background_velocity_m_s", "spout_velocity_m_s"}) {
    SCOPED_TRACE(key);
    const std::string ptr = std::string("/gas/") + key;
    std::vector<Override> spout;
    if (std::string(key) == "spout_velocity_m_s")
      spout.push_back(parse_override(R"(/vessel/spout={"width_m": 0.01, "depth_m": 0.02})"));
    auto with = [&](double u) {
      auto o = spout;
      o.push_back(parse_override(ptr + "=" + format_double(u)));
      return o;
    };
    EXPECT_TRUE(issues_of(text, with(0.29 * c)).empty())
        << describe(issues_of(text, with(0.29 * c)));
    const auto fast = issues_of(text, with(0.31 * c));
    const ManifestIssue* i = issue_at(fast, ptr);
    ASSERT_NE(i, nullptr) << describe(fast);
    EXPECT_NE(i->rule.find("Mach 0.31"), std::string::npos) << i->rule;
    EXPECT_NE(i->rule.find("exceeds 0.3"), std::string::npos) << i->rule;
  }
  // The speed of sound follows the manifest's gas: 0.31 c(air, 293 K) is fine in air at 600 K.
  const auto hot =
      issues_of(text, {parse_override("/gas/temperature_K=600"),
                       parse_override("/gas/background_velocity_m_s=" + format_double(0.31 * c))});
  EXPECT_TRUE(hot.empty()) << describe(hot);
}

TEST(BadInput, OutputsMoreOftenThanOneFlowStepAreRefused) {
  const std::string text = sprayed_text();  // flow_dt_s 1e-4, fixed steps
  for (const char* key :
       {"checkpoint_interval_s", "snapshot_interval_s", "psd_sample_interval_s"}) {
    SCOPED_TRACE(key);
    const std::string ptr = std::string("/output/") + key;
    const auto issues = issues_of(text, {parse_override(ptr + "=1e-300")});
    EXPECT_TRUE(names(issues, ptr)) << describe(issues);
    EXPECT_TRUE(issues_of(text, {parse_override(ptr + "=1e-4")}).empty());  // every step
    EXPECT_TRUE(issues_of(text, {parse_override(ptr + "=0")}).empty());     // none
  }
}

TEST(BadInput, MoreFlowStepsThanCanBeCountedAreRefused) {
  const auto issues = issues_of(sprayed_text(), {parse_override("/run/end_time_s=1e300")});
  const ManifestIssue* i = issue_at(issues, "/run/end_time_s");
  ASSERT_NE(i, nullptr) << describe(issues);
  EXPECT_NE(i->rule.find("1e+12"), std::string::npos) << i->rule;
}

TEST(BadInput, ASpoutVelocityWithoutASpoutIsWarnedAbout) {
  const ParsedManifest m = parse_manifest(sprayed_text(), "sprayed.json",
                                          {parse_override("/gas/spout_velocity_m_s=20")});
  EXPECT_NE(issue_at(m.warnings, "/gas/spout_velocity_m_s"), nullptr);
}

}  // namespace
}  // namespace spoutdem::config::test
