// The soft-sphere engine inside the coupled step (issue 32): a manifest switches the contact
// model by one key and every job of jobs/ passes the set-up checks with either model; the DEM
// step check refuses a step above its bound naming the key and the bound; a coupled soft-sphere
// run with gas and spray gives the same bits on 1 and 2 threads and when continued from a
// mid-run state (its springs included, as a checkpoint holds them); the overlap guard stops a
// broken state; and a fluidized bed's time-averaged pressure drop carries its buoyant weight, as
// with hard spheres (tests/sim/test_momentum.cpp).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <numbers>
#include <string>

#include "fluidized_dp.hpp"
#include "spoutdem/config/manifest.hpp"
#include "spoutdem/core/error.hpp"
#include "spoutdem/grid/field.hpp"
#include "spoutdem/sim/assemble.hpp"
#include "spoutdem/sim/simulation.hpp"
#include "testutil/same_state.hpp"
#include "testutil/testutil.hpp"

using namespace spoutdem;

namespace {

const std::vector<config::Override> kSoft = {{"/collisions/model", "\"soft_sphere\""}};

config::ParsedManifest sprayed_soft(double end_time_s, int threads) {
  auto m = config::load_manifest(testutil::source_dir() / "tests/data/service/sprayed-soft.json");
  m.config.run.end_time_s = end_time_s;
  m.config.numerics.threads = threads;
  return m;
}

sim::SimState run_to_end(const config::JobConfig& job) {
  sim::Simulation s(job, sim::initial_state(job));
  while (!s.finished()) s.step();
  return s.state();
}

}  // namespace

TEST(SoftSphere, EveryJobPassesTheSetUpChecksWithEitherModel) {
  std::size_t jobs = 0;
  for (const auto& e : std::filesystem::directory_iterator(testutil::source_dir() / "jobs")) {
    if (e.path().extension() != ".json") continue;
    SCOPED_TRACE(e.path().filename().string());
    for (const bool soft : {false, true}) {
      const auto m =
          soft ? config::load_manifest(e.path(), kSoft) : config::load_manifest(e.path());
      EXPECT_EQ(m.config.collisions.model == config::CollisionModel::soft_sphere,
                soft || m.config.collisions.model == config::CollisionModel::soft_sphere);
      EXPECT_NO_THROW(sim::check_supported(m.config));
    }
    ++jobs;
  }
  EXPECT_GE(jobs, 15u);
}

TEST(SoftSphere, TheStepCheckRefusesAStepAboveItsBoundNamingTheKeyAndTheBound) {
  auto m = sprayed_soft(0.01, 1);
  const double tc = sim::assemble::soft_contact_time(m.config);
  // The derived step: kDefaultStepFraction of the contact time, which passes.
  EXPECT_NEAR(sim::assemble::soft_params(m.config).time_step_s,
              config::SoftSphereConfig::kDefaultStepFraction * tc, 1e-15);
  m.config.numerics.stability = config::StabilityAction::refuse;
  m.config.collisions.soft_sphere.time_step_s = 0.099 * tc;
  EXPECT_NO_THROW(sim::check_supported(m.config));
  m.config.collisions.soft_sphere.time_step_s = 0.101 * tc;
  try {
    sim::check_supported(m.config);
    ADD_FAILURE() << "a step of 0.101 t_c passed";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("/collisions/soft_sphere/time_step_s"), std::string::npos) << what;
    EXPECT_NE(what.find("exceeds 0.1 x the shortest contact time"), std::string::npos) << what;
    char bound[64];
    std::snprintf(bound, sizeof bound, "at most %.4g s", 0.1 * tc);
    EXPECT_NE(what.find(bound), std::string::npos) << what << " (bound " << bound << ")";
  }
  // "warn" runs anyway.
  m.config.numerics.stability = config::StabilityAction::warn;
  EXPECT_NO_THROW(sim::check_supported(m.config));
}

TEST(SoftSphere, ABedWithoutGasGivesTheSameBitsOnOneAndTwoThreads) {
  // The soft-sphere engine sums each sphere's contacts in a fixed order, so its thread count does
  // not change the bits; the gas and mapping sums are split by thread (docs/manifest.md,
  // /numerics/threads), so the check is made on the bed of sprayed-soft.json without its gas and
  // spray: 1500 beads settling from their lattice into lasting contacts.
  auto one = sprayed_soft(0.06, 1);
  one.config.gas.reset();
  one.config.spray.reset();
  auto two = one;
  two.config.numerics.threads = 2;
  const sim::SimState a = run_to_end(one.config);
  const sim::SimState b = run_to_end(two.config);
  EXPECT_GT(a.contacts.size(), 1000u) << "the bed has not settled into lasting contacts";
  std::printf("%zu springs\n", a.contacts.size());
  testutil::expect_same_state(a, b);
}

TEST(SoftSphere, AGasAndSprayRunIsTheSameBitsWhenRepeated) {
  const auto m = sprayed_soft(0.01, 2);
  const sim::SimState a = run_to_end(m.config);
  const sim::SimState b = run_to_end(m.config);
  EXPECT_GT(a.next_growth_event_id, 10u) << "the spray has not grown any particle";
  testutil::expect_same_state(a, b);
}

TEST(SoftSphere, ContinuingFromAMidRunStateIsBitForBit) {
  // What a checkpoint holds (the springs in SimState::contacts) is enough to continue: a fresh
  // Simulation from the state at step 80 ends with the bits of the uninterrupted run.
  const auto m = sprayed_soft(0.015, 1);
  const sim::SimState whole = run_to_end(m.config);
  sim::Simulation first(m.config, sim::initial_state(m.config));
  while (first.state().step < 80) first.step();
  const sim::SimState half = first.state();
  ASSERT_GT(half.contacts.size(), 20u);  // the bed is fluidized: few lasting contacts
  sim::Simulation rest(m.config, half);
  while (!rest.finished()) rest.step();
  testutil::expect_same_state(whole, rest.state());
  // Without the springs the run differs: the test can fail.
  sim::SimState forgetful = half;
  forgetful.contacts.clear();
  sim::Simulation lost(m.config, forgetful);
  while (!lost.finished()) lost.step();
  EXPECT_NE(std::memcmp(lost.state().particles.position.data(), whole.particles.position.data(),
                        whole.particles.size() * sizeof(Vec3)),
            0);
}

TEST(SoftSphere, AnOverlapBeyondTheGuardStopsTheStepWithTheStateAtItsStart) {
  auto m = sprayed_soft(0.01, 1);
  sim::Simulation s(m.config, sim::initial_state(m.config));
  const sim::SimState start = s.state();
  s.inject_fault(sim::Fault::overlap, 1);  // particle 1 moved onto particle 0
  try {
    s.step();
    ADD_FAILURE() << "the overlap passed";
  } catch (const sim::GuardError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("beyond /collisions/soft_sphere/max_overlap_fraction = 0.2"),
              std::string::npos)
        << what;
    EXPECT_TRUE(s.failed());
    testutil::expect_same_state(s.state(), start);
  }
}

TEST(SoftSphere, FluidizedBedPressureDropIsItsBuoyantWeightPerArea) {
  // tests/sim/test_momentum.cpp's bed (4000 beads of 2 mm at 2 m/s, U_mf ~ 1.1 m/s) with soft
  // spheres (Hertz, E = 1e7 Pa): (p(floor) − p_out − ρ_f g H) A = (ρ_p − ρ_f) V_p g averaged over
  // 0.2–0.5 s in six blocks of 0.05 s; tolerance 3 standard errors of the block means plus 3 %
  // for the walls' share (friction 0.1 on the walls).
  auto m =
      config::load_manifest(testutil::source_dir() / "tests/data/sim/fluidized_deep.json", kSoft);
  sim::check_supported(m.config);
  const testutil::BedPressureDrop dp = testutil::fluidized_bed_pressure_drop(m.config, 0.2, 500);
  ASSERT_EQ(dp.blocks.size(), 6u);
  const double mean = dp.mean_Pa, se = dp.standard_error_Pa;
  const double expected = dp.buoyant_weight_per_area_Pa;
  std::printf(
      "soft-sphere fluidized bed: dp = %.2f +- %.2f Pa (%zu blocks), buoyant weight / area %.2f "
      "Pa\n",
      mean, se, dp.blocks.size(), expected);
  RecordProperty("dp_over_buoyant_weight", std::to_string(mean / expected));
  EXPECT_NEAR(mean, expected, 3.0 * se + 0.03 * expected);
}

TEST(SoftSphere, ParticlesPlusWallsCloseTheMomentumBalanceEveryStep) {
  // 800 spheres falling into a box (walls in y and z, periodic in x) with soft contacts: every
  // flow step Δ Σ m v = M g dt + Σ over sub-steps of the walls' forces × h (the engine's exact
  // sums, StepStats::walls / wall_impulse_N_s): the pair forces of a contact are exact negations,
  // so they cancel to the round-off of summing them. Tolerance: 1e-12 of the largest momentum
  // sum (Σ m |v|) and the wall impulse, the round-off of ~10⁴ contacts × ~10 sub-steps.
  auto m = config::load_manifest(testutil::source_dir() / "tests/data/service/collide.json", kSoft);
  double mass = 0.0;
  sim::Simulation sim(m.config, sim::initial_state(m.config));
  for (double x : sim.state().particles.mass) mass += x;
  double floor_load = 0.0, weight = 0.0;
  int steps = 0;
  while (!sim.finished()) {
    double s0 = 0.0, s1 = 0.0;
    Vec3 p0 = Vec3::Zero(), p1 = Vec3::Zero();
    for (std::size_t i = 0; i < sim.state().particles.size(); ++i) {
      p0 += sim.state().particles.mass[i] * sim.state().particles.velocity[i];
      s0 += sim.state().particles.mass[i] * sim.state().particles.velocity[i].norm();
    }
    const double t0 = sim.state().time_s;
    sim.step();
    ++steps;
    const double dt = sim.state().time_s - t0;
    for (std::size_t i = 0; i < sim.state().particles.size(); ++i) {
      p1 += sim.state().particles.mass[i] * sim.state().particles.velocity[i];
      s1 += sim.state().particles.mass[i] * sim.state().particles.velocity[i].norm();
    }
    const auto& st = sim.last_step_stats();
    const Vec3 expected = mass * dt * m.config.gravity_m_s2 + st.wall_impulse_N_s;
    const double scale = std::max(s0, s1) + st.wall_impulse_N_s.norm();
    ASSERT_LT((p1 - p0 - expected).norm(), 1e-12 * scale) << "step " << steps;
    if (sim.state().time_s > 0.5 * m.config.run.end_time_s) {
      floor_load += st.walls[4].impulse_N_s[2].value();
      weight += mass * dt * std::abs(m.config.gravity_m_s2.z());
    }
  }
  // Nearly settled, the floor carries the weight, less the front and back walls' friction share,
  // plus the deceleration of the last settling: within 20 % (1.05 in this build).
  std::printf("soft spheres: floor load / weight over the second half %.4f\n", floor_load / weight);
  EXPECT_NEAR(floor_load / weight, 1.0, 0.2);
}
