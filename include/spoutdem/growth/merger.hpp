// Droplet–particle merger (docs/model.md §8): the droplet's mass and linear momentum go to the
// particle at once, and its diameter follows the scene's rule:
//   constant particle density (default): d' = (d³ + (ρ_d/ρ_p) d_d³)^(1/3), ρ_p = m/(π d³/6);
//   additive volume:                     d' = (d³ + d_d³)^(1/3), the density becoming m'/(π d'³/6);
// m' = m + m_d, v' = (m v + m_d v_d)/m'. The droplet has no spin: the particle keeps its spin
// angular momentum, ω' = ω I/I' (I = m d²/10). The collision side (overlaps the larger diameter
// creates, re-predicted events) is the engine's: collisions::EventEngine::set_diameters.
// Units SI: kg, m, m/s, rad/s, s.
#pragma once

#include <cstddef>
#include <cstdint>

#include "spoutdem/core/vec3.hpp"
#include "spoutdem/particles/particle_store.hpp"

namespace spoutdem::growth {

/// How a merger changes the diameter (the manifest's /spray/diameter_rule).
enum class DiameterRule { constant_density, additive_volume };

struct Droplet {
  double mass_kg = 0.0;
  double diameter_m = 0.0;
  double density_kg_m3 = 0.0;
  Vec3 velocity_m_s = Vec3::Zero();
};

/// What one merger did to the particle.
struct Merger {
  double diameter_before_m = 0.0, diameter_after_m = 0.0;
  double mass_before_kg = 0.0, mass_after_kg = 0.0;
  Vec3 velocity_before_m_s = Vec3::Zero();
};

/// Merges droplet d into particle i of p (mass, velocity, spin, diameter).
Merger merge(particles::ParticleStore& p, std::size_t i, const Droplet& d, DiameterRule rule);

/// One growth event: the catalogue's growth_events row (docs/service.md) of a merger. position and
/// velocity are the particle's at time_s, before the merger.
struct GrowthEvent {
  std::uint64_t event_id = 0;
  double time_s = 0.0;
  std::uint64_t particle_id = 0;
  std::size_t particle_index = 0;  ///< store index at the event (not catalogued)
  double droplet_mass_kg = 0.0;
  double diameter_before_m = 0.0, diameter_after_m = 0.0;
  Vec3 position_m = Vec3::Zero();
  Vec3 velocity_m_s = Vec3::Zero();
  std::int32_t nozzle = 0;
  std::uint64_t droplet_id = 0;
};

}  // namespace spoutdem::growth
