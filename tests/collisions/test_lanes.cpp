// The two-lane step (search_nlist.cpp): the neighbour lists run a flow step's events on two
// threads, with the bits of one. Each scene runs the same steps in two engines, threads = 1 and
// threads = 2, and compares every state field bit for bit and every counter exactly after each
// step (the two diagnostic sums of impulses to round-off: they are summed per lane); the
// two-lane engine must have run its events on two lanes, with some but not all of them at the
// cut. Scenes: a closed box falling into a bed under gravity (rough, inelastic, the TC model
// on), a periodic elastic gas at packing 0.3 (the EDMD comparison's case: two cuts, the plane
// and the seam), a size ratio of 5 with walls, and a split whose speed bound is broken at once
// (lane_speed_factor 1: the first collision that speeds a sphere up past the step's fastest
// start stops both lanes, and the step runs again on one).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "engine_fixtures.hpp"

using namespace spoutdem;
using namespace spoutdem::collisions;
using namespace spoutdem::collisions::testing;

namespace {

constexpr double kD = 2.5e-3;

EngineParams lane_params(int threads) {
  return engine_params([&](EngineParams& ep) {
    ep.search = Search::neighbour_lists;
    ep.particle = {.restitution = 0.9, .tangential_restitution = 0.3, .friction = 0.2};
    ep.wall = {.restitution = 0.8, .tangential_restitution = 0.2, .friction = 0.3};
    ep.tc_s = 1e-5;
    ep.threads = threads;
    ep.lane_choice = LaneChoice::two;  // whenever the bed splits (the timed choice: below)
  });
}

struct LaneRun {
  int two_lane_steps = 0;
  int redone_steps = 0;
  std::uint64_t events = 0, border = 0;
  double per_event_one = 0.0, per_event_two = 0.0;  // the timed choice's figures at the end
};

/// `steps` flow steps of dt from p0 with one and two threads (each step after a kick of g dt),
/// compared after every step.
void compare_lanes(const geometry::Vessel& v, const particles::ParticleStore& p0, EngineParams ep,
                   int steps, double dt, double g, LaneRun& run) {
  ep.threads = 1;
  EventEngine one(v, ep);
  ep.threads = 2;
  EventEngine two(v, ep);
  particles::ParticleStore a = p0, b = p0;
  for (int k = 0; k < steps; ++k) {
    for (auto& u : a.velocity) u.z() -= g * dt;
    for (auto& u : b.velocity) u.z() -= g * dt;
    const StepStats sa = one.advance(a, k * dt, dt);
    const StepStats sb = two.advance(b, k * dt, dt);
    EXPECT_EQ(sa.lanes, 1u);
    if (sb.lanes == 2) ++run.two_lane_steps;
    if (sb.lanes_redone) ++run.redone_steps;
    run.events += sb.pair_events + sb.wall_events + sb.cell_events + sb.stale_events;
    run.border += sb.border_events;
    run.per_event_one = sb.seconds_per_event_one_lane;
    run.per_event_two = sb.seconds_per_event_two_lanes;
    ASSERT_EQ(a.position, b.position) << "step " << k;
    ASSERT_EQ(a.velocity, b.velocity) << "step " << k;
    ASSERT_EQ(a.angular_velocity, b.angular_velocity) << "step " << k;
    ASSERT_EQ(a.last_collision_time, b.last_collision_time) << "step " << k;
    EXPECT_EQ(sa.pair_events, sb.pair_events) << "step " << k;
    EXPECT_EQ(sa.wall_events, sb.wall_events) << "step " << k;
    if (!sb.lanes_redone) {
      // A step run again starts from the structures the stopped lanes left (valid, but rebuilt
      // elsewhere): the same collisions, other rebuilds (and the stale events they cause).
      EXPECT_EQ(sa.cell_events, sb.cell_events) << "step " << k;
      EXPECT_EQ(sa.stale_events, sb.stale_events) << "step " << k;
    }
    EXPECT_EQ(sa.elastic_events, sb.elastic_events) << "step " << k;
    EXPECT_EQ(sa.cap_hits, sb.cap_hits) << "step " << k;
    EXPECT_EQ(sa.overlaps, sb.overlaps) << "step " << k;
    EXPECT_EQ(sa.max_particle_events, sb.max_particle_events) << "step " << k;
    EXPECT_EQ(sa.busiest_particle, sb.busiest_particle) << "step " << k;
    // Sums of ~1e4 terms per lane in another order: equal to a few ulps of the largest terms'
    // sum (|r · Δp| summed), far below any physical difference.
    EXPECT_NEAR(sa.collision_virial_J, sb.collision_virial_J,
                1e-12 * std::abs(sa.collision_virial_J) + 1e-300)
        << "step " << k;
    EXPECT_LE((sa.wall_impulse_N_s - sb.wall_impulse_N_s).norm(),
              1e-12 * sa.wall_impulse_N_s.norm() + 1e-300)
        << "step " << k;
  }
  std::printf(
      "%d steps: %d on two lanes, %d redone on one; %llu events, %.1f %% at the cut\n", steps,
      run.two_lane_steps, run.redone_steps, static_cast<unsigned long long>(run.events),
      run.events ? 100.0 * static_cast<double>(run.border) / static_cast<double>(run.events) : 0.0);
}

}  // namespace

TEST(TwoLanes, ClosedBoxFallingBedEqualsOneLaneBitForBit) {
  // 6000 spheres on a lattice of 1.3 d in a closed box 64 × 24 × 30 d, falling under gravity
  // into a bed: walls, inelastic rough collisions, the TC model, rebuilds at every step. The cut
  // is across x: a border of about 2 × 7 d of the 64.
  const geometry::Vessel v = box(64 * kD, 24 * kD, 30 * kD, false);
  const particles::ParticleStore p0 = lattice_gas(v, 6000, kD, 1.3 * kD, 1.0, 71);
  LaneRun r;
  compare_lanes(v, p0, lane_params(2), 20, 1e-4, 9.81, r);
  if (HasFatalFailure()) return;
  EXPECT_EQ(r.two_lane_steps, 20);
  EXPECT_GT(r.border, 0u);
  EXPECT_LT(r.border, r.events / 2);
}

TEST(TwoLanes, TheTimedChoiceRunsBothKindsAndEqualsOneLaneBitForBit) {
  // The falling bed of the first test (every one of its 20 steps splits) with the default
  // choice, on wall time: its first step runs two lanes and its second one (so that both have a
  // figure), the rest whichever measured faster. Whatever the clock said, every step equals the
  // one-lane engine's to the bit.
  const geometry::Vessel v = box(64 * kD, 24 * kD, 30 * kD, false);
  const particles::ParticleStore p0 = lattice_gas(v, 6000, kD, 1.3 * kD, 1.0, 71);
  EngineParams ep = lane_params(2);
  ep.lane_choice = LaneChoice::timed;
  LaneRun r;
  compare_lanes(v, p0, ep, 20, 1e-4, 9.81, r);
  if (HasFatalFailure()) return;
  EXPECT_GE(r.two_lane_steps, 1);
  EXPECT_LE(r.two_lane_steps, 19);
  EXPECT_GT(r.per_event_one, 0.0);
  EXPECT_GT(r.per_event_two, 0.0);
}

TEST(TwoLanes, TheChooserTakesTheFasterKindAndProbesTheOther) {
  // Synthetic timings (seconds, events): one lane 1 µs per event, two lanes 0.6 µs.
  LaneChooser c;
  EXPECT_TRUE(c.two_lanes()) << "the first step measures two lanes";
  c.record(true, 0.6, 1000000);
  EXPECT_FALSE(c.two_lanes()) << "the second measures one";
  c.record(false, 1.0, 1000000);
  // Two lanes from then on, one lane on every kFirstProbe-th step (a probe that loses: the
  // interval doubles, up to kLastProbe).
  std::uint32_t every = LaneChooser::kFirstProbe;
  for (int probe = 0; probe < 8; ++probe) {
    for (std::uint32_t k = 1; k < every; ++k) {
      ASSERT_TRUE(c.two_lanes()) << "probe " << probe << " step " << k;
      c.record(true, 0.6, 1000000);
    }
    ASSERT_FALSE(c.two_lanes()) << "probe " << probe;
    c.record(false, 1.0, 1000000);
    every = std::min(2 * every, LaneChooser::kLastProbe);
    EXPECT_EQ(c.probe_interval(), every);
  }
  EXPECT_DOUBLE_EQ(c.cost(true), 0.6e-6);
  EXPECT_DOUBLE_EQ(c.cost(false), 1.0e-6);
  // One two-lane step slowed by the machine (5 µs per event) switches nothing: the figure is
  // the median of the last three.
  EXPECT_TRUE(c.two_lanes());
  c.record(true, 5.0, 1000000);
  EXPECT_DOUBLE_EQ(c.cost(true), 0.6e-6);
  for (int k = 0; k < 2; ++k) {  // two normal steps: the slow one leaves the last three
    EXPECT_TRUE(c.two_lanes());
    c.record(true, 0.6, 1000000);
  }
  // The machine gets loaded: two-lane steps take 10 µs per event. The second of them makes the
  // median 10 µs and one lane is taken; the switch brings the probe interval back to
  // kFirstProbe.
  EXPECT_TRUE(c.two_lanes());
  c.record(true, 10.0, 1000000);
  EXPECT_TRUE(c.two_lanes());
  c.record(true, 10.0, 1000000);
  EXPECT_FALSE(c.two_lanes());
  c.record(false, 1.0, 1000000);
  EXPECT_EQ(c.probe_interval(), LaneChooser::kFirstProbe);
  // While it stays loaded two lanes are tried at the growing interval only (16, then 32, then
  // 64 steps); once a probe wins again (the load gone) two lanes are taken back and the
  // interval starts again.
  int probes = 0, steps = 0;
  for (; steps < 2000 && probes < 3; ++steps) {
    const bool two = c.two_lanes();
    if (two) ++probes;
    c.record(two, two ? (probes < 3 ? 10.0 : 0.6) : 1.0, 1000000);
  }
  EXPECT_EQ(probes, 3);
  EXPECT_EQ(steps, 16 + 32 + 64 - 1);  // the first interval began with the step above
  EXPECT_EQ(c.probe_interval(), LaneChooser::kFirstProbe);
  EXPECT_TRUE(c.two_lanes());
  // A step with no event teaches nothing.
  c.record(true, 5.0, 0);
  EXPECT_DOUBLE_EQ(c.cost(true), 0.6e-6);
  EXPECT_GT(c.steps(false), 100u);
}

TEST(TwoLanes, PeriodicElasticGasAtPacking03EqualsOneLaneBitForBit) {
  // Elastic smooth spheres in a periodic box 112 × 14 × 14 d at packing 0.3 (the EDMD
  // comparison's case): the lanes meet at the cut and at the periodic seam.
  const geometry::Vessel v = box(112 * kD, 14 * kD, 14 * kD, true);
  const auto n = static_cast<std::size_t>(0.3 * 112 * 14 * 14 / (M_PI / 6.0));
  const particles::ParticleStore p0 = lattice_gas(v, n, kD, 1.15 * kD, 0.5, 72);
  EngineParams ep = engine_params([](EngineParams& e) {
    e.search = Search::neighbour_lists;
    e.particle = {.restitution = 1.0, .tangential_restitution = 0.0, .friction = 0.0};
    e.wall = e.particle;
    e.lane_choice = LaneChoice::two;
  });
  LaneRun r;
  compare_lanes(v, p0, ep, 6, 1e-4, 0.0, r);
  if (HasFatalFailure()) return;
  EXPECT_GE(r.two_lane_steps, 5);
  EXPECT_GT(r.border, 0u);
  EXPECT_LT(r.border, r.events / 2);
}

TEST(TwoLanes, SizeRatio3WithWallsEqualsOneLaneBitForBit) {
  // 6000 small spheres under 30 of 3 d in a closed box 160 × 20 × 20 d: the lists of a large
  // sphere and the width of the border are set by the largest diameter.
  const geometry::Vessel v = box(160 * kD, 20 * kD, 20 * kD, false);
  particles::ParticleStore p = lattice_gas(v, 6000, kD, 1.6 * kD, 0.5, 73);
  for (int k = 0; k < 30; ++k)
    add_sphere(p, Vec3((3.0 + 5.2 * k) * kD, (5.0 + 10.0 * (k % 2)) * kD, 14.0 * kD),
               Vec3(0.1 * (k % 3 - 1), 0.1 * (k % 5 - 2), -0.3), 3.0 * kD);
  LaneRun r;
  compare_lanes(v, p, lane_params(2), 10, 2e-4, 9.81, r);
  if (HasFatalFailure()) return;
  EXPECT_GE(r.two_lane_steps, 8);
  EXPECT_GT(r.border, 0u);
}

TEST(TwoLanes, ABrokenSpeedBoundRunsTheStepAgainOnOneLane) {
  // lane_speed_factor 0.5: the split holds only while no sphere moves faster than half the
  // fastest at the step's start, which the first collision of a fast sphere breaks: the step
  // runs again on one lane, with the same bits.
  const geometry::Vessel v = box(64 * kD, 24 * kD, 30 * kD, false);
  const particles::ParticleStore p0 = lattice_gas(v, 6000, kD, 1.3 * kD, 1.0, 74);
  EngineParams ep = lane_params(2);
  ep.lane_speed_factor = 0.5;
  LaneRun r;
  compare_lanes(v, p0, ep, 4, 1e-4, 9.81, r);
  if (HasFatalFailure()) return;
  EXPECT_GE(r.redone_steps, 1);
}

TEST(TwoLanes, TheCellCrossingsOnTwoThreadsChangeNoBit) {
  // threads = 2 with the cell crossings: no lanes, but the load, the overlap count, the
  // synchronisation and the write-back run on both threads (the count on one: the scan of large
  // spheres shares a stamp). Size ratio 5 (large spheres registered in several cells) in a closed
  // box under gravity: every step equal to one thread's.
  const geometry::Vessel v = box(30 * kD, 30 * kD, 30 * kD, false);
  particles::ParticleStore p = lattice_gas(v, 4000, kD, 1.6 * kD, 0.5, 75);
  for (int k = 0; k < 8; ++k)
    add_sphere(
        p, Vec3((5.0 + 6.5 * (k % 4)) * kD, (8.0 + 14.0 * (k >= 4 ? 1.0 : 0.0)) * kD, 24.0 * kD),
        Vec3(0.1 * (k % 3 - 1), 0.0, -0.3), 5.0 * kD);
  EngineParams ep = lane_params(1);
  ep.search = Search::cell_crossings;
  EventEngine one(v, ep);
  ep.threads = 2;
  EventEngine two(v, ep);
  particles::ParticleStore a = p, b = p;
  const double dt = 2e-4;
  std::uint64_t collisions = 0;
  for (int k = 0; k < 10; ++k) {
    for (auto& u : a.velocity) u.z() -= 9.81 * dt;
    for (auto& u : b.velocity) u.z() -= 9.81 * dt;
    const StepStats sa = one.advance(a, k * dt, dt);
    const StepStats sb = two.advance(b, k * dt, dt);
    collisions += sa.collisions();
    EXPECT_EQ(sb.lanes, 1u);
    ASSERT_EQ(a.position, b.position) << "step " << k;
    ASSERT_EQ(a.velocity, b.velocity) << "step " << k;
    ASSERT_EQ(a.angular_velocity, b.angular_velocity) << "step " << k;
    EXPECT_EQ(sa.pair_events, sb.pair_events) << "step " << k;
    EXPECT_EQ(sa.overlaps, sb.overlaps) << "step " << k;
  }
  EXPECT_GT(collisions, 1000u);
  EXPECT_FALSE(one.used_neighbour_lists());
}
