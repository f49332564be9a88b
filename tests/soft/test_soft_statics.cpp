// Granular statics of the soft-sphere engine (issue 32, item 4, beside the hard-sphere rules'
// tests/collisions/test_statics.cpp): a sphere on an incline rolls at (5/7) g sin θ where
// μ ≥ (2/7) tan θ and slides at g (sin θ − μ cos θ) otherwise; with the gravity as the engine's
// constant acceleration over its sub-steps (SoftEngine::advance's accel, as in the coupled step).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "soft_fixtures.hpp"

using namespace spoutdem;
using namespace spoutdem::soft;
using namespace spoutdem::soft::testing;

namespace {

constexpr double kG = 9.81;

/// A 2.5 mm glass bead placed touching the floor of a box periodic in x, under gravity tilted
/// by θ about y (the incline's slope along +x); Lethe's Hertz parameters (E 1e7 Pa, ν 0.25,
/// e 0.9) with friction μ on the floor, DEM step 5e-6 s in calls of one flow step of 1e-4 s.
/// Returns the mean acceleration along the slope between t = 0.02 s (the normal oscillation of
/// the landing decayed: e^(−ζ ω t) ~ 0.2 % there) and t = 0.12 s, and the sliding speed of the
/// contact point at the end (v_x − R ω_y).
struct InclineResult {
  double acceleration = 0.0;
  double slip_m_s = 0.0;
};

InclineResult incline(double theta, double mu) {
  const double d = 2.5e-3, rho = 2500.0, dt = 1e-4;
  SoftParams sp = hertz(1e7, 0.25, 0.9, mu, 5e-6);
  geometry::Vessel v = box(20 * d, 10 * d, 10 * d, false);
  v.periodic = {true, false, false};
  particles::ParticleStore p;
  add_sphere(p, Vec3(10 * d, 5 * d, 0.5 * d), Vec3::Zero(), d, rho);
  SoftEngine eng(v, sp);
  const std::vector<Vec3> g = {Vec3(kG * std::sin(theta), 0.0, -kG * std::cos(theta))};
  double v0 = 0.0;
  for (int k = 0; k < 1200; ++k) {
    if (k == 200) v0 = p.velocity[0].x();
    const SoftStats s = eng.advance(p, k * dt, dt, g);
    EXPECT_TRUE(s.ok());
  }
  return {(p.velocity[0].x() - v0) / (1000 * dt),
          p.velocity[0].x() - 0.5 * d * p.angular_velocity[0].y()};
}

}  // namespace

TEST(SoftStatics, ASphereOnAnInclineRollsOrSlidesAsCoulombSays) {
  // θ 10° with μ 0.1 ((2/7) tan θ = 0.050: rolls); 30° with μ 0.1 (0.165: slides) and with μ 0.3
  // (rolls). Rolling: the contact point sticks (its slip, v_x − R ω_y, stays at the tangential
  // spring's oscillation, below 1e-4 of the speed). Tolerance 0.5 %: the spring's stick–slip
  // excursion and the landing's decayed oscillation (measured deviations below 1e-4).
  struct Case {
    double theta_deg, mu;
  };
  for (const Case c : {Case{10.0, 0.1}, Case{30.0, 0.1}, Case{30.0, 0.3}}) {
    const double th = c.theta_deg * std::numbers::pi / 180.0;
    const bool rolls = c.mu >= (2.0 / 7.0) * std::tan(th);
    const double expected =
        rolls ? (5.0 / 7.0) * kG * std::sin(th) : kG * (std::sin(th) - c.mu * std::cos(th));
    const InclineResult r = incline(th, c.mu);
    const double speed = r.acceleration * 0.12;
    std::printf("soft incline %2.0f deg, mu %.1f: a = %.5f m/s2 (expected %.5f, %s), slip %.3g m/s "
                "at %.3g m/s\n",
                c.theta_deg, c.mu, r.acceleration, expected, rolls ? "rolling" : "sliding",
                r.slip_m_s, speed);
    EXPECT_NEAR(r.acceleration, expected, 0.005 * expected);
    if (rolls)
      EXPECT_LT(std::abs(r.slip_m_s), 1e-4 * speed);
    else
      EXPECT_GT(r.slip_m_s, 0.1 * speed);  // sliding: the contact point runs down the slope
  }
}
