// Particle size distribution statistics for the psd_samples rows: number-weighted mean and
// standard deviation of the diameter, the number-based percentiles d10, d50, d90 (nearest rank on
// the sorted diameters), particle count and total mass. Diameters in m, mass in kg.
#pragma once

#include <cstdint>

#include "spoutdem/particles/particle_store.hpp"

namespace spoutdem::diagnostics {

struct PsdStats {
  std::uint64_t count = 0;
  double mean_m = 0.0;
  double sd_m = 0.0;  ///< population standard deviation
  double d10_m = 0.0;
  double d50_m = 0.0;
  double d90_m = 0.0;
  double total_mass_kg = 0.0;
};

PsdStats psd_stats(const particles::ParticleStore& p);

}  // namespace spoutdem::diagnostics
