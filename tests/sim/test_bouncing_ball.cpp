// Verification: a ball bouncing on the floor under gravity, frictionless wall with restitution e_w,
// reaches apex heights h_k = e_w^(2k) h_0 (docs/verification.md §1). The flow step applies gravity
// as a kick and the wall event is exact, so the only error is the kick-drift splitting: the apex of
// a rebound at speed u is off by O(g dt / u) relatively; with dt = 1e-5 s and u >= 0.5 m/s that is
// below 2e-4 per bounce, and 1e-3 bounds the accumulation over the first six bounces.
#include <gtest/gtest.h>

#include <cmath>

#include "spoutdem/sim/simulation.hpp"

using namespace spoutdem;

TEST(BouncingBall, ApexHeightsFollowRestitutionSquared) {
  config::JobConfig job;
  job.id = "ball";
  job.run.end_time_s = 1.5;
  job.vessel.width_m = 0.05;
  job.vessel.depth_m = 0.05;
  job.vessel.height_m = 0.5;
  job.collisions.particle_particle = false;
  job.collisions.wall = {.restitution = 0.9, .tangential_restitution = 0.33, .friction = 0.0};
  job.numerics.flow_dt_s = 1e-5;
  const double d = 2.5e-3, r = 0.5 * d, h0 = 0.1;
  job.particles.count = 1;
  job.particles.size = config::ListPsd{{d}};

  sim::SimState s;
  s.particles.resize(1);
  s.particles.position[0] = Vec3(0.025, 0.025, r + h0);
  s.particles.diameter[0] = d;
  s.particles.mass[0] = 2500 * M_PI / 6 * d * d * d;
  s.particles.last_collision_time[0] = -INFINITY;
  sim::Simulation sim(job, s);

  std::vector<double> apex = {h0};
  double zmax = 0.0;
  std::uint64_t bounces = 0;
  while (!sim.finished() && apex.size() < 7) {
    sim.step();
    const double z = sim.state().particles.position[0].z() - r;
    ASSERT_GE(z, -1e-15) << "the ball entered the floor";
    if (sim.state().wall_collisions > bounces) {
      if (bounces > 0) apex.push_back(zmax);
      bounces = sim.state().wall_collisions;
      zmax = 0.0;
    }
    zmax = std::max(zmax, z);
  }
  ASSERT_GE(apex.size(), 7u);
  for (std::size_t k = 1; k < apex.size(); ++k)
    EXPECT_NEAR(apex[k] / (std::pow(0.9, 2.0 * k) * h0), 1.0, 1e-3) << "bounce " << k;
}
