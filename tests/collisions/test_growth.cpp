// Growth between flow steps (EventEngine::set_diameter, growth.cpp): a grown sphere that now
// overlaps neighbours or walls is moved clear, or pushes a caged neighbourhood apart, or is capped
// at the room there is; the engine then runs on without overlaps. Lengths are compared to
// round-off of the placement rule (σ (1 + 1e-11)) and the 1e-9 overlap diagnostic.
#include <gtest/gtest.h>

#include "engine_fixtures.hpp"

using namespace spoutdem;
using namespace spoutdem::collisions;
using namespace spoutdem::collisions::testing;

namespace {
constexpr double kD = 2.5e-3;
double cube(double x) {
  return x * x * x;
}
}  // namespace

TEST(Growth, FreeSphereGrowsInPlace) {
  const geometry::Vessel v = box(0.05, 0.05, 0.05, false);
  particles::ParticleStore p;
  add_sphere(p, Vec3(0.025, 0.025, 0.025), Vec3::Zero(), kD);
  add_sphere(p, Vec3(0.035, 0.025, 0.025), Vec3::Zero(), kD);
  EventEngine engine(v, engine_params());
  const double m = p.mass[0] * cube(1.5);
  const GrowthResult g = engine.set_diameter(p, 0, 1.5 * kD, m);
  EXPECT_EQ(g.passes, 0);
  EXPECT_EQ(g.displacement_m, 0.0);
  EXPECT_FALSE(g.shrunk);
  EXPECT_EQ(p.diameter[0], 1.5 * kD);
  EXPECT_EQ(p.mass[0], m);
  EXPECT_EQ(p.position[0], Vec3(0.025, 0.025, 0.025));
}

TEST(Growth, OneContactIsClearedByMovingTheGrownSphereAlongTheNormal) {
  // Gap 0.1 d; growth by 0.5 d in diameter overlaps by 0.25 d − 0.1 d = 0.15 d: one pass moves
  // the grown sphere exactly that far along the normal, the neighbour stays.
  const geometry::Vessel v = box(0.05, 0.05, 0.05, false);
  particles::ParticleStore p;
  add_sphere(p, Vec3(0.025, 0.025, 0.025), Vec3::Zero(), kD);
  add_sphere(p, Vec3(0.025 + 1.1 * kD, 0.025, 0.025), Vec3::Zero(), kD);
  EventEngine engine(v, engine_params());
  const GrowthResult g = engine.set_diameter(p, 0, 1.5 * kD, p.mass[0] * cube(1.5));
  EXPECT_EQ(g.passes, 1);
  EXPECT_FALSE(g.shrunk);
  EXPECT_NEAR(g.displacement_m, 0.15 * kD, 1e-10 * kD);
  EXPECT_NEAR(p.position[0].x(), 0.025 - 0.15 * kD, 1e-10 * kD);
  EXPECT_EQ(p.position[1], Vec3(0.025 + 1.1 * kD, 0.025, 0.025));
  EXPECT_EQ(engine.count_overlaps(p), 0u);
}

TEST(Growth, WallContactIsCleared) {
  const geometry::Vessel v = box(0.05, 0.05, 0.05, false);
  particles::ParticleStore p;
  add_sphere(p, Vec3(0.6 * kD, 0.025, 0.025), Vec3(-0.1, 0, 0), kD);
  EventEngine engine(v, engine_params());
  const GrowthResult g = engine.set_diameter(p, 0, 1.5 * kD, p.mass[0] * cube(1.5));
  EXPECT_EQ(g.passes, 1);
  EXPECT_NEAR(p.position[0].x(), 0.75 * kD, 1e-10 * kD);
  EXPECT_EQ(engine.count_overlaps(p), 0u);
  // The engine then rebounds it from the wall it touches, without overlap.
  const StepStats s = engine.advance(p, 0.0, 1e-3);
  EXPECT_EQ(s.wall_events, 1u);
  EXPECT_EQ(s.overlaps, 0u);
  EXPECT_GT(p.velocity[0].x(), 0.0);
}

TEST(Growth, CagedSphereMovesAtMostItsGrowthAndRunsClean) {
  // The centre sphere of a simple cubic block (spacing 1.1 d, 9³ spheres, in a box with room
  // around it) grows by 50 %: it overlaps its 6 face neighbours by 0.15 d each, symmetrically,
  // and its 12 edge neighbours not at all; so it is caged, and the neighbours are pushed. The
  // grown sphere must not be moved farther than its growth in radius (a regression: the
  // overlap-weighted sum of many normals once threw a grown sphere across the box).
  const double a = 1.1 * kD;
  const geometry::Vessel v = box(20 * a, 20 * a, 20 * a, false);
  particles::ParticleStore p;
  std::size_t centre = 0;
  for (int z = 0; z < 9; ++z)
    for (int y = 0; y < 9; ++y)
      for (int x = 0; x < 9; ++x) {
        if (x == 4 && y == 4 && z == 4) centre = p.size();
        CounterRng rng(3, RngStream::test, p.size());
        // A slight jitter breaks the symmetry as a real bed would (1e-3 d).
        const Vec3 jitter = 1e-3 * kD * Vec3(rng.normal(), rng.normal(), rng.normal());
        add_sphere(p, Vec3(x + 5.5, y + 5.5, z + 5.5) * a + jitter, Vec3::Zero(), kD);
      }
  EventEngine engine(v, engine_params([&](EngineParams& ep_) { ep_.tc_s = 1e-5; }));
  ASSERT_EQ(engine.count_overlaps(p), 0u);
  const Vec3 x0 = p.position[centre];
  const GrowthResult g = engine.set_diameter(p, centre, 1.5 * kD, p.mass[centre] * cube(1.5));
  EXPECT_FALSE(g.shrunk);
  EXPECT_EQ(g.diameter_m, 1.5 * kD);
  EXPECT_LE((p.position[centre] - x0).norm(), 0.25 * kD);
  EXPECT_EQ(engine.count_overlaps(p), 0u);
  // Then the block, given random velocities, runs clean.
  for (std::size_t i = 0; i < p.size(); ++i) {
    CounterRng rng(4, RngStream::test, i);
    p.velocity[i] = Vec3(rng.normal(), rng.normal(), rng.normal());
  }
  for (int k = 0; k < 20; ++k) {
    const StepStats s = engine.advance(p, k * 1e-4, 1e-4);
    ASSERT_EQ(s.overlaps, 0u) << "step " << k;
  }
}

TEST(Growth, NoRoomCapsTheDiameter) {
  // A sphere between two walls 1.2 d apart cannot grow to 1.5 d: capped at the gap (to 1e-9),
  // mass kept.
  const geometry::Vessel v = box(1.2 * kD, 0.05, 0.05, false);
  particles::ParticleStore p;
  add_sphere(p, Vec3(0.6 * kD, 0.025, 0.025), Vec3::Zero(), kD);
  EventEngine engine(v, engine_params());
  const double m = p.mass[0] * cube(1.5);
  const GrowthResult g = engine.set_diameter(p, 0, 1.5 * kD, m);
  EXPECT_TRUE(g.shrunk);
  EXPECT_NEAR(g.diameter_m, 1.2 * kD, 1e-8 * kD);
  EXPECT_LE(g.diameter_m, 1.2 * kD);
  EXPECT_EQ(p.diameter[0], g.diameter_m);
  EXPECT_EQ(p.mass[0], m);
  EXPECT_EQ(engine.count_overlaps(p), 0u);
}
