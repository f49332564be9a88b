// Overlap-free insertion: particles are placed on a simple-cubic lattice of spacing
// s = (1 + gap) d_max filling the insertion region from the bottom up, each jittered inside its own
// lattice cell by at most (s - d_i)/2 per axis, so no two spheres can overlap whatever the sizes.
// Positions in m, velocities in m/s, masses in kg.
#pragma once

#include <cstdint>

#include "spoutdem/config/job_config.hpp"
#include "spoutdem/particles/particle_store.hpp"

namespace spoutdem::particles {

/// Lattice capacity of a region for spheres up to d_max (m) with the given gap fraction.
std::int64_t lattice_capacity(const config::Box& region, double d_max, double gap_fraction);

/// Creates the initial particle store of a job: sampled diameters, lattice positions with jitter,
/// initial velocities (mean + Gaussian spread), masses from the density, ids 0..N-1.
/// Throws InputError if the particles do not fit (config normally refuses that first).
ParticleStore insert_particles(const config::JobConfig& job);

}  // namespace spoutdem::particles
