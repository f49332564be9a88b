// The stiff and extreme suite (issue 13 item 2): each scene of tests/data/extreme/ run by the real
// executable at CI size either runs to its end cleanly or is refused at set-up naming the limit.
// "Cleanly": exit 0; a final state that is finite; no overlap left after any step and no sphere at
// the event cap in any step (the state's counters over the whole run); the particles' mass grown
// by exactly the liquid merged; every droplet injected accounted for (merged + airborne + lost).
// Scene-specific outcomes are checked beside these.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <numeric>

#include "spoutdem/catalog/catalog.hpp"
#include "spoutdem/catalog/query.hpp"
#include "spoutdem/checkpoint/checkpoint.hpp"
#include "testutil/testutil.hpp"

namespace fs = std::filesystem;
using namespace spoutdem;
using namespace spoutdem::testutil;

namespace {

fs::path scene_file(const std::string& name) {
  return source_dir() / "tests" / "data" / "extreme" / (name + ".json");
}

double number(const catalog::Value& v) {
  if (std::holds_alternative<double>(v)) return std::get<double>(v);
  if (std::holds_alternative<std::int64_t>(v))
    return static_cast<double>(std::get<std::int64_t>(v));
  return std::nan("");
}

struct Outcome {
  sim::SimState final_state;
  std::vector<double> initial_diameter;  ///< by particle index of the final state
  double initial_mass_kg = 0.0;
  double wall_s = 0.0;
};

/// Runs the scene in `root`; asserts the common checks; returns the final state.
Outcome run_clean(const std::string& name, const fs::path& root) {
  Outcome o;
  const auto t0 = std::chrono::steady_clock::now();
  const auto r = run_process(
      {spoutdem_binary().string(), "run", scene_file(name).string(), "--root", root.string()});
  o.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(r.exit_code, 0) << r.output;
  const auto cps = checkpoint::list_checkpoints(root / "runs" / name / "checkpoints");
  if (cps.empty()) {
    ADD_FAILURE() << "no final checkpoint";
    return o;
  }
  o.final_state = checkpoint::read_checkpoint(cps.back(), "");
  const sim::SimState& s = o.final_state;
  EXPECT_EQ(s.overlaps_detected, 0u) << "overlaps left after a step";
  EXPECT_EQ(s.event_cap_hits, 0u) << "spheres frozen at the event cap";
  const auto& p = s.particles;
  for (std::size_t i = 0; i < p.size(); ++i) {
    EXPECT_TRUE(p.position[i].allFinite() && p.velocity[i].allFinite() &&
                p.angular_velocity[i].allFinite() && std::isfinite(p.diameter[i]) &&
                std::isfinite(p.mass[i]))
        << "particle " << p.id[i];
  }
  const fs::path db = catalog::Catalog::default_path(root);
  const auto init = catalog::query_readonly(
      db,
      "SELECT particle_id, initial_diameter_m, initial_mass_kg FROM particles WHERE job_id = '" +
          name + "' ORDER BY particle_id");
  std::vector<double> d0_by_id, m0_by_id;
  for (const auto& row : init.rows) {
    const auto id = static_cast<std::size_t>(number(row[0]));
    if (d0_by_id.size() <= id) d0_by_id.resize(id + 1), m0_by_id.resize(id + 1);
    d0_by_id[id] = number(row[1]);
    m0_by_id[id] = number(row[2]);
  }
  EXPECT_EQ(init.rows.size(), p.size()) << "particles lost or added";
  double m0 = 0.0, m1 = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    o.initial_diameter.push_back(d0_by_id.at(p.id[i]));
    m0 += m0_by_id.at(p.id[i]);
    m1 += p.mass[i];
  }
  o.initial_mass_kg = m0;
  // The liquid balance of the last sample, per nozzle: every droplet accounted for, and the
  // particles heavier by exactly what merged (summation error of ~N roundings of m).
  const auto lb = catalog::query_readonly(
      db,
      "SELECT droplets_injected, droplets_merged, droplets_airborne, droplets_lost_outlet, "
      "droplets_lost_wall, merged_kg FROM liquid_balance WHERE job_id = '" +
          name + "' AND sample_index = (SELECT max(sample_index) FROM liquid_balance WHERE " +
          "job_id = '" + name + "')");
  double merged_kg = 0.0;
  for (const auto& row : lb.rows) {
    EXPECT_EQ(number(row[0]), number(row[1]) + number(row[2]) + number(row[3]) + number(row[4]));
    merged_kg += number(row[5]);
  }
  EXPECT_NEAR(m1 - m0, merged_kg, 1e-12 * m1) << "particle mass and merged liquid differ";
  std::printf("%s: %.1f s of wall time for %.3g s simulated (%.0f s per simulated second)\n",
              name.c_str(), o.wall_s, s.time_s, o.wall_s / s.time_s);
  return o;
}

class Extreme : public ::testing::TestWithParam<const char*> {};

TEST_P(Extreme, RunsToItsEndCleanly) {
  TempDir root(std::string("spoutdem-extreme-") + GetParam());
  (void)run_clean(GetParam(), root.path());
}

INSTANTIATE_TEST_SUITE_P(Scenes, Extreme,
                         ::testing::Values("particles-100um", "particles-10mm",
                                           "random-close-packing", "restitution-0p3",
                                           "restitution-1", "size-ratio-10", "nearly-empty",
                                           "single-particle"),
                         [](const auto& scene) {
                           std::string n = scene.param;
                           for (char& c : n)
                             if (c == '-') c = '_';
                           return n;
                         });

TEST(ExtremeScene, ABedWithoutGasSettlesAndComesToRest) {
  TempDir root("spoutdem-extreme-settle");
  const Outcome o = run_clean("no-gas-settle", root.path());
  const auto& p = o.final_state.particles;
  ASSERT_GT(p.size(), 0u);
  double sum = 0.0, vmax = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    sum += p.velocity[i].norm();
    vmax = std::max(vmax, p.velocity[i].norm());
  }
  // At rest a sphere keeps about one flow step's kick of gravity, g dt = 0.98 mm/s (started
  // with 0.3 m/s of random velocity): the mean within 5 kicks, every sphere within 20.
  const double kick = 9.81 * 1e-4;
  EXPECT_LT(sum / static_cast<double>(p.size()), 5.0 * kick);
  EXPECT_LT(vmax, 20.0 * kick);
}

TEST(ExtremeScene, SprayedBeadsGrowPastOneAndAHalfTimesTheirDiameter) {
  TempDir root("spoutdem-extreme-growth");
  const Outcome o = run_clean("growth-1p5x", root.path());
  const auto& p = o.final_state.particles;
  double ratio = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i)
    ratio = std::max(ratio, p.diameter[i] / o.initial_diameter[i]);
  EXPECT_GE(ratio, 1.5);
}

TEST(ExtremeScene, AHundredMetrePerSecondSpoutRunsOnTheAdaptiveStep) {
  TempDir root("spoutdem-extreme-spout");
  const Outcome o = run_clean("spout-100", root.path());
  // The adaptive step follows CFL 0.5 at 100 m/s on 10 mm cells (5e-5 s) below the manifest's
  // 1e-4 s: more steps than end_time / flow_dt.
  EXPECT_GT(o.final_state.step, 1000u);
}

TEST(ExtremeScene, AHundredTimesTheDropletRateRunsWithEveryDropletAccountedFor) {
  // 0.1 kg/s of 235 um droplets (1.5e7 per second, 100 x the default 1 g/s) from the spout mouth.
  TempDir root("spoutdem-extreme-droplets");
  const Outcome o = run_clean("droplets-100x", root.path());
  std::uint64_t injected = 0, merged = 0;
  for (std::size_t k = 0; k < o.final_state.nozzles.injected.size(); ++k) {
    injected += o.final_state.nozzles.injected[k];
    merged += o.final_state.nozzles.merged[k];
  }
  EXPECT_GT(injected, 250000u);  // 0.02 s at 1.47e7 per second
  EXPECT_GT(merged, 0u);
}

TEST(ExtremeScene, ADropletCloudSweptUpByOneParticleStopsTheRunNamingTheCause) {
  // Each capture re-tests the droplets near its particle; a cloud of ~1.8e5 droplets swept up by
  // one particle would take ~1e10 tests (it exhausted the memory before the budget existed).
  TempDir root("spoutdem-extreme-cloud");
  const auto r =
      run_process({spoutdem_binary().string(), "run", scene_file("droplet-cloud").string(),
                   "--root", root.path().string()});
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("re-tested more than"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("/spray/nozzles/*/mass_rate_kg_s"), std::string::npos) << r.output;
  bool failed_file = false;
  for (const auto& e :
       fs::directory_iterator(root.path() / "runs" / "droplet-cloud" / "checkpoints"))
    failed_file = failed_file || e.path().filename().string().rfind("failed_", 0) == 0;
  EXPECT_TRUE(failed_file) << "no checkpoint of the last good state";
}

TEST(ExtremeScene, ADenseInelasticBedWithTheTcModelOffIsRefusedNamingTheLimit) {
  TempDir root("spoutdem-extreme-notc");
  const auto r =
      run_process({spoutdem_binary().string(), "run", scene_file("dense-inelastic-no-tc").string(),
                   "--root", root.path().string()});
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("/collisions/tc_s"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("collapse inelastically"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("set tc_s > 0"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(root.path() / "runs" / "dense-inelastic-no-tc"))
      << "refused, yet written";
}

}  // namespace
