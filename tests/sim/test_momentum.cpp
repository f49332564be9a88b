// Momentum balance of the coupled step (issue 5): every step, the particles' momentum changes by
// exactly what gravity, the walls and (with gas) the exchange give them: pair collisions conserve
// momentum, so Σ m v(t1) − Σ m v(t0) = Σ m g dt + J_walls (+ exchange), to round-off.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "fluidized_dp.hpp"
#include "spoutdem/config/manifest.hpp"
#include "spoutdem/grid/field.hpp"
#include "spoutdem/sim/simulation.hpp"
#include "testutil/testutil.hpp"

using namespace spoutdem;

namespace {

Vec3 momentum(const particles::ParticleStore& p, double* scale) {
  Vec3 s = Vec3::Zero();
  *scale = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    s += p.mass[i] * p.velocity[i];
    *scale += p.mass[i] * p.velocity[i].norm();
  }
  return s;
}

}  // namespace

TEST(MomentumBalance, ParticlesPlusWallsCloseEveryStepToRoundOff) {
  // 800 spheres falling into a box (walls in y and z, periodic in x) with pair collisions: many
  // wall and pair events per step once they land. The balance uses the walls' impulse that the
  // engine accumulates event by event; the tolerance is a few ulps of the largest momentum sum
  // (Σ m |v|), i.e. summation round-off over ~10⁴ events.
  auto m = config::load_manifest(testutil::source_dir() / "tests/data/service/collide.json");
  double mass = 0.0;
  sim::Simulation sim(m.config, sim::initial_state(m.config));
  for (double x : sim.state().particles.mass) mass += x;
  std::uint64_t wall_events = 0, pair_events = 0;
  double worst = 0.0;
  while (!sim.finished()) {
    double s0 = 0.0, s1 = 0.0;
    const Vec3 p0 = momentum(sim.state().particles, &s0);
    const double t0 = sim.state().time_s;
    sim.step();
    const double dt = sim.state().time_s - t0;
    const Vec3 p1 = momentum(sim.state().particles, &s1);
    const auto& st = sim.last_step_stats();
    wall_events += st.wall_events;
    pair_events += st.pair_events;
    const Vec3 expected = mass * dt * m.config.gravity_m_s2 + st.wall_impulse_N_s;
    const double err = (p1 - p0 - expected).norm();
    const double scale = std::max(s0, s1) + st.wall_impulse_N_s.norm();
    worst = std::max(worst, err / scale);
    ASSERT_LT(err, 1e-13 * scale) << "step " << sim.state().step;
  }
  EXPECT_GT(wall_events, 10000u);
  EXPECT_GT(pair_events, 10000u);
  RecordProperty("worst_relative_residual", std::to_string(worst));
}

TEST(MomentumBalance, GasPlusParticlesPlusWallsCloseEveryStepWithTheInterphasePressurePair) {
  // The fluidized bed of the service tests (1500 beads, constant-density air at 2 m/s, walls,
  // floor inflow, top outlet), the gas's momentum budget on. Every step:
  //  (a) particles: Δ Σ m v = M g dt + J_walls + drag + pressure impulse, to round-off;
  //  (b) gas: its change equals its budget's forces to round-off (gas::GasMomentumBudget);
  //  (c) drag: what the particles received is what the gas lost, to round-off;
  //  (e) the interphase pressure pair: the gas's solids share (1 − ε_f) ∇p^{n+1} of −ε_f ∇p
  //      (pressure_solids) and the particles' −V_p ∇p impulse cancel to round-off
  //      (Exchange::pressure_kick gathers the same pressure with the weights of ε_p);
  //  (d) total: Δ(gas + particles) = gravity (both) + the gas's boundary impulses + J_walls, to
  //      round-off: nothing else is exchanged.
  // The pair is bounded by 1e-12 of its two members' size (a sum over ~1500 particles and
  // ~1800 faces; before the consistent kick it missed by 5.6 % of the bed weight per step).
  auto m = config::load_manifest(testutil::source_dir() / "tests/data/service/fluidized.json");
  m.config.run.end_time_s = 0.03;
  sim::Simulation sim(m.config, sim::initial_state(m.config));
  sim.set_gas_momentum_budget(true);
  double mass = 0.0;
  for (double x : sim.state().particles.mass) mass += x;
  double worst_mismatch = 0.0, late_mismatch = 0.0, late_share = 0.0;
  int steps = 0;
  while (!sim.finished()) {
    double s0 = 0.0, s1 = 0.0;
    const Vec3 p0 = momentum(sim.state().particles, &s0);
    const double t0 = sim.state().time_s;
    sim.step();
    ++steps;
    const double dt = sim.state().time_s - t0;
    const Vec3 p1 = momentum(sim.state().particles, &s1);
    const auto& st = sim.last_step_stats();
    const auto& b = *sim.last_gas_stats()->momentum;
    const auto& x = *sim.last_coupling_impulses();
    const Vec3 g_p = mass * dt * m.config.gravity_m_s2;
    const double scale_p = std::max(s0, s1) + st.wall_impulse_N_s.norm() + x.drag_N_s.norm() +
                           x.pressure_N_s.norm() + g_p.norm();
    // (a)
    ASSERT_LT((p1 - p0 - (g_p + st.wall_impulse_N_s + x.drag_N_s + x.pressure_N_s)).norm(),
              1e-12 * scale_p)
        << "step " << steps;
    // (b)
    ASSERT_LT(b.unexplained().norm(), 1e-13 * b.scale.norm()) << "step " << steps;
    ASSERT_EQ(b.continuity_defect.norm(), 0.0);
    // (c)
    ASSERT_LT((x.drag_N_s + b.drag).norm(), 1e-12 * (x.drag_N_s.norm() + 1e-30))
        << "step " << steps;
    // (e)
    const Vec3 pressure_pair = b.pressure_solids + x.pressure_N_s;
    ASSERT_LT(pressure_pair.norm(), 1e-12 * (b.pressure_solids.norm() + x.pressure_N_s.norm()))
        << "step " << steps;
    // (d)
    const Vec3 total_change = (p1 - p0) + b.change;
    const Vec3 external = g_p + b.gravity + b.pressure_boundary() + b.stress_boundary() +
                          b.convection_boundary() + st.wall_impulse_N_s;
    ASSERT_LT((total_change - external).norm(), 1e-12 * (scale_p + b.scale.norm()))
        << "step " << steps;
    worst_mismatch = std::max(worst_mismatch, pressure_pair.norm() / g_p.norm());
    if (steps > 200) {
      late_mismatch += pressure_pair.norm() / g_p.norm();
      late_share += x.pressure_N_s.norm() / g_p.norm();
    }
  }
  EXPECT_GT(steps, 250);
  // The pair is not vacuous: over steps 201-300 (0.02-0.03 s, the gas still building up through
  // the bed) the pressure impulse on the particles is some 7 % of their weight's.
  EXPECT_GT(late_share / (steps - 200), 0.02);
  RecordProperty("interphase_pressure_mismatch_relative", std::to_string(worst_mismatch));
  std::printf(
      "interphase pressure mismatch |pressure_solids + particles' pressure impulse| / "
      "|bed weight impulse|: worst %.3g over %d steps, mean %.3g over steps 201-%d; particles' "
      "pressure impulse / bed weight impulse: mean %.3g\n",
      worst_mismatch, steps, late_mismatch / (steps - 200), steps, late_share / (steps - 200));
}

TEST(MomentumBalance, FluidizedBedPressureDropIsItsBuoyantWeightPerArea) {
  // With the interphase pressure pair closed, a fluidized bed's time-averaged pressure drop
  // carries its buoyant weight: (p(floor) − p_out − ρ_f g H) A = (ρ_p − ρ_f) V_p g, up to the
  // walls' share (particle–wall friction; the gas walls are free-slip) and the bed's
  // fluctuations. 4000 beads of 2 mm, seven cells deep, at 2 m/s (U_mf ≈ 1.1 m/s): a slugging
  // bed whose drop swings by ±50 % from step to step; averaged over 0.2–0.5 s in six blocks of
  // 0.05 s. Tolerance: 3 standard errors of the block means plus 3 % for the walls' share.
  auto m = config::load_manifest(testutil::source_dir() / "tests/data/sim/fluidized_deep.json");
  const testutil::BedPressureDrop dp = testutil::fluidized_bed_pressure_drop(m.config, 0.2, 500);
  ASSERT_EQ(dp.blocks.size(), 6u);
  const double mean = dp.mean_Pa, se = dp.standard_error_Pa;
  const double expected = dp.buoyant_weight_per_area_Pa;
  std::printf("fluidized bed: dp = %.2f +- %.2f Pa (%zu blocks), buoyant weight / area %.2f Pa\n",
              mean, se, dp.blocks.size(), expected);
  RecordProperty("dp_over_buoyant_weight", std::to_string(mean / expected));
  EXPECT_NEAR(mean, expected, 3.0 * se + 0.03 * expected);
}
