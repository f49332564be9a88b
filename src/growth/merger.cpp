#include "spoutdem/growth/merger.hpp"

#include <cmath>
#include <numbers>

#include "spoutdem/core/error.hpp"

namespace spoutdem::growth {

Merger merge(particles::ParticleStore& p, std::size_t i, const Droplet& d, DiameterRule rule) {
  SPOUTDEM_ASSERT(i < p.size(), "merge: particle index out of range");
  SPOUTDEM_ASSERT(d.mass_kg > 0.0 && d.diameter_m > 0.0, "merge: droplet without mass");
  Merger m;
  m.diameter_before_m = p.diameter[i];
  m.mass_before_kg = p.mass[i];
  m.velocity_before_m_s = p.velocity[i];
  const double d0 = p.diameter[i];
  const double d03 = d0 * d0 * d0;
  const double dd3 = d.diameter_m * d.diameter_m * d.diameter_m;
  double d13 = 0.0;
  switch (rule) {
    case DiameterRule::constant_density: {
      const double rho_p = p.mass[i] / (std::numbers::pi / 6.0 * d03);
      d13 = d03 + (d.density_kg_m3 / rho_p) * dd3;
      break;
    }
    case DiameterRule::additive_volume:
      d13 = d03 + dd3;
      break;
  }
  const double m1 = p.mass[i] + d.mass_kg;
  const double d1 = std::cbrt(d13);
  p.velocity[i] = (p.mass[i] * p.velocity[i] + d.mass_kg * d.velocity_m_s) / m1;
  // Spin angular momentum I ω kept: I ∝ m d².
  p.angular_velocity[i] *= (p.mass[i] * d0 * d0) / (m1 * d1 * d1);
  p.mass[i] = m1;
  p.diameter[i] = d1;
  m.diameter_after_m = d1;
  m.mass_after_kg = m1;
  return m;
}

}  // namespace spoutdem::growth
