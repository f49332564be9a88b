// Momentum balance of the coupled step (issue 5): every step, the particles' momentum changes by
// exactly what gravity, the walls and (with gas) the exchange give them: pair collisions conserve
// momentum, so Σ m v(t1) − Σ m v(t0) = Σ m g dt + J_walls (+ exchange), to round-off.
#include <gtest/gtest.h>

#include <cmath>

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
