#include "spoutdem/particles/particle_store.hpp"

#include <numbers>

namespace spoutdem::particles {

void ParticleStore::resize(std::size_t n) {
  resize_fields(*this, n);
}

bool ParticleStore::consistent() const {
  return fields_consistent(*this);
}

double ParticleStore::kinetic_energy() const {
  double e = 0.0;
  for (std::size_t i = 0; i < size(); ++i) {
    const double r = 0.5 * diameter[i];
    e += 0.5 * mass[i] * velocity[i].squaredNorm() +
         0.5 * (0.4 * mass[i] * r * r) * angular_velocity[i].squaredNorm();
  }
  return e;
}

double sphere_mass(double diameter_m, double density_kg_m3) {
  return density_kg_m3 * std::numbers::pi / 6.0 * diameter_m * diameter_m * diameter_m;
}

}  // namespace spoutdem::particles
