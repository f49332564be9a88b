// Collision rules of the three-parameter hard-sphere model of Hoomans et al. (1996), as pure
// functions (docs/model.md §3.1): normal restitution e_n, tangential restitution beta_0 and Coulomb
// friction mu with the sticking/sliding switch. A wall is the same rule with m_b, R_b -> infinity.
// Units: velocities m/s, spins rad/s, masses kg, radii m, impulses N s.
#pragma once

#include "spoutdem/core/vec3.hpp"

namespace spoutdem::collisions {

/// The three parameters of the model (the manifest's /collisions/particle and /collisions/wall,
/// whose defaults are the manifest's: config/job_config.hpp).
struct ContactParams {
  double restitution{};             ///< e_n
  double tangential_restitution{};  ///< beta_0
  double friction{};                ///< mu
};

/// The kinematic state of one sphere that a collision changes.
struct Body {
  Vec3 v;         ///< velocity
  Vec3 omega;     ///< angular velocity
  double mass;    ///< m
  double radius;  ///< R
};

/// What a collision did (for tests and diagnostics).
struct Impulse {
  Vec3 j = Vec3::Zero();  ///< impulse on b (on the wall for a wall collision, i.e. -J on a)
  bool sticking = false;
  double vn0 = 0.0;  ///< n . v_ab before the collision (negative when approaching)
};

/// Pair collision of a and b with unit normal n = (r_a - r_b)/|r_a - r_b|; updates both bodies.
/// Treated as elastic and smooth (e_n = 1, beta_0 = -1, mu = 0) when `elastic` (TC model).
Impulse collide_pair(Body& a, Body& b, const Vec3& n, const ContactParams& p, bool elastic = false);

/// Wall collision of a with the wall whose unit normal n points from the wall into the domain
/// (so n . v_a < 0 when approaching); the wall has infinite mass and does not move.
Impulse collide_wall(Body& a, const Vec3& n, const ContactParams& p, bool elastic = false);

}  // namespace spoutdem::collisions
