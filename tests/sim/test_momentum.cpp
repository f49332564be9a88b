// Momentum balance of the coupled step (issue 5): every step, the particles' momentum changes by
// exactly what gravity, the walls and (with gas) the exchange give them: pair collisions conserve
// momentum, so Σ m v(t1) − Σ m v(t0) = Σ m g dt + J_walls (+ exchange), to round-off.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "spoutdem/config/manifest.hpp"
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

TEST(MomentumBalance, GasPlusParticlesPlusWallsCloseEveryStepExceptTheInterphasePressureTerm) {
  // The fluidized bed of the service tests (1500 beads, constant-density air at 2 m/s, walls,
  // floor inflow, top outlet), the gas's momentum budget on. Every step:
  //  (a) particles: Δ Σ m v = M g dt + J_walls + drag + pressure impulse, to round-off;
  //  (b) gas: its change equals its budget's forces to round-off (gas::GasMomentumBudget);
  //  (c) drag: what the particles received is what the gas lost, to round-off;
  //  (d) total: Δ(gas + particles) = gravity (both) + the gas's boundary impulses + J_walls
  //      + (pressure_solids + particles' pressure impulse), to round-off. The last bracket is the
  //      interphase pressure force, −ε_f ∇p^{n+1} face-averaged on the gas side and −V_p ∇p^n
  //      gathered with the kernel on the particle side: it does not cancel exactly (reported).
  auto m = config::load_manifest(testutil::source_dir() / "tests/data/service/fluidized.json");
  m.config.run.end_time_s = 0.03;
  sim::Simulation sim(m.config, sim::initial_state(m.config));
  sim.set_gas_momentum_budget(true);
  double mass = 0.0;
  for (double x : sim.state().particles.mass) mass += x;
  double worst_mismatch = 0.0, late_mismatch = 0.0;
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
    // (d)
    const Vec3 total_change = (p1 - p0) + b.change;
    const Vec3 external = g_p + b.gravity + b.pressure_boundary() + b.stress_boundary() +
                          b.convection_boundary() + st.wall_impulse_N_s;
    const Vec3 pressure_pair = b.pressure_solids + x.pressure_N_s;
    ASSERT_LT((total_change - external - pressure_pair).norm(), 1e-12 * (scale_p + b.scale.norm()))
        << "step " << steps;
    worst_mismatch = std::max(worst_mismatch, pressure_pair.norm() / g_p.norm());
    if (steps > 200) late_mismatch += pressure_pair.norm() / g_p.norm();
  }
  EXPECT_GT(steps, 100);
  RecordProperty("interphase_pressure_mismatch_relative", std::to_string(worst_mismatch));
  std::printf(
      "interphase pressure mismatch |pressure_solids + particles' pressure impulse| / "
      "|bed weight impulse|: worst %.3g over %d steps, mean %.3g over steps 201-%d\n",
      worst_mismatch, steps, late_mismatch / (steps - 200), steps);
}
