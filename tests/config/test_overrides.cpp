// --set POINTER=VALUE: parsing, application to the raw manifest before validation, and its effect
// on the resolved manifest and its SHA-256.
#include <gtest/gtest.h>

#include "config_test_util.hpp"

namespace spoutdem::config::test {
namespace {

/// A scene without gas or spray (the overrides below create those sections).
std::string demo_text() {
  return testutil::read_file(testutil::source_dir() / "jobs/bouncing-ball.json");
}

TEST(Overrides, ParseSplitsAtTheFirstEquals) {
  const Override o = parse_override("/description=a=b");
  EXPECT_EQ(o.pointer, "/description");
  EXPECT_EQ(o.value, "a=b");
  const Override e = parse_override("/id=");
  EXPECT_EQ(e.pointer, "/id");
  EXPECT_EQ(e.value, "");
  EXPECT_EQ(parse_override("/a~1b/c~0d=1").pointer, "/a~1b/c~0d");
}

TEST(Overrides, ParseRefusesMalformedText) {
  EXPECT_THROW(parse_override("/numerics/flow_dt_s"), InputError);  // no '='
  try {
    parse_override("numerics/flow_dt_s=5e-5");
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("numerics/flow_dt_s"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("must start with '/'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parse_override("/a~2b=1"), InputError);  // only ~0 and ~1 are escapes
  EXPECT_THROW(parse_override("=1"), InputError);
}

TEST(Overrides, SetChangesTheValueTheResolvedEchoAndTheSha) {
  const ParsedManifest base = parse_manifest(demo_text(), "bouncing-ball.json");
  const ParsedManifest set = parse_manifest(demo_text(), "bouncing-ball.json",
                                            {parse_override("/numerics/flow_dt_s=5e-5")});
  EXPECT_EQ(set.config.numerics.flow_dt_s, 5e-5);
  EXPECT_EQ(Json::parse(set.resolved_json).at("/numerics/flow_dt_s"_json_pointer), 5e-5);
  EXPECT_NE(set.sha256, base.sha256);
  // The resolved echo is self-contained: re-read without the override, it is the same manifest.
  EXPECT_EQ(parse_manifest(set.resolved_json, "resolved").sha256, set.sha256);
  // Setting a value to what it already is changes nothing.
  EXPECT_EQ(
      parse_manifest(demo_text(), "bouncing-ball.json", {parse_override("/run/end_time_s=1.0")})
          .sha256,
      base.sha256);
}

TEST(Overrides, ValuesThatAreNotJsonAreStrings) {
  const ParsedManifest m = parse_manifest(
      demo_text(), "bouncing-ball.json",
      {parse_override("/numerics/stability_checks=refuse"), parse_override("/description=a b"),
       parse_override("/collisions/particle_particle=true")});
  EXPECT_EQ(m.config.numerics.stability, StabilityAction::refuse);
  EXPECT_EQ(m.config.description, "a b");
  EXPECT_TRUE(m.config.collisions.particle_particle);
  // "NaN" is not JSON, so it is the string "NaN", which is not a number.
  const auto issues = issues_of(demo_text(), {parse_override("/run/end_time_s=NaN")});
  ASSERT_EQ(issues.size(), 1u) << describe(issues);
  EXPECT_EQ(issues[0].pointer, "/run/end_time_s");
  EXPECT_EQ(issues[0].rule, "must be a number");
}

TEST(Overrides, CreateKeysInExistingObjectsAndReplaceArrayElements) {
  const ParsedManifest m = parse_manifest(
      demo_text(), "bouncing-ball.json",
      {parse_override("/run/wall_time_limit_s=60"), parse_override("/gravity_m_s2=[0,0,-1.62]"),
       parse_override("/particles/insertion/region/max_m/2=0.6")});
  EXPECT_EQ(m.config.run.wall_time_limit_s, 60.0);
  EXPECT_EQ(m.config.gravity_m_s2, Vec3(0.0, 0.0, -1.62));
  EXPECT_EQ(m.config.particles.insertion.region.max_m.z(), 0.6);
  // Later overrides see earlier ones: the second creates a key inside the object the first made.
  const ParsedManifest two =
      parse_manifest(demo_text(), "bouncing-ball.json",
                     {parse_override(R"(/gas={"grid": {"nx": 2, "ny": 1, "nz": 10}})"),
                      parse_override("/gas/spout_velocity_m_s=40")});
  ASSERT_TRUE(two.config.gas);
  EXPECT_EQ(two.config.gas->spout_velocity_m_s, 40.0);
}

TEST(Overrides, BadOverridesAreRefusedNamingThePointer) {
  const struct {
    const char* text;
    const char* pointer;
  } cases[] = {
      {"/gas/spout_velocity_m_s=40", "/gas/spout_velocity_m_s"},  // no gas object to put it in
      {"/id/x=1", "/id/x"},                                       // parent is a string
      {"/gravity_m_s2/3=1", "/gravity_m_s2/3"},                   // past the end of the array
      {"/run/end_time_s=-1", "/run/end_time_s"},                  // violates the rule
      {"/numerics/flow_dt=1e-5", "/numerics/flow_dt"},            // unknown key
      {"/particles/count=1e999", "/particles/count"},             // infinity
      {"/numerics/flow_dt_s=2.0", "/numerics/flow_dt_s"},         // semantic: above end_time_s
  };
  for (const auto& tc : cases) {
    SCOPED_TRACE(tc.text);
    const auto issues = issues_of(demo_text(), {parse_override(tc.text)});
    EXPECT_TRUE(names(issues, tc.pointer)) << describe(issues);
  }
  // Pointers built without parse_override are checked too.
  EXPECT_TRUE(names(issues_of(demo_text(), {Override{"run/seed", "1"}}), "run/seed"));
}

}  // namespace
}  // namespace spoutdem::config::test
