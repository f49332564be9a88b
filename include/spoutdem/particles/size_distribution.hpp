// Initial particle size distributions (docs/model.md §9, §11): monodisperse, normal cut at +/- k sd
// (rejection sampling), discrete mixture by mass or by number (exact counts by largest remainder,
// spatially shuffled), explicit list. Draws come from the counter-based stream RngStream::psd keyed
// by particle index, so the diameters depend only on (seed, index). Diameters in m.
#pragma once

#include <cstdint>
#include <vector>

#include "spoutdem/config/job_config.hpp"

namespace spoutdem::particles {

/// Diameters of `count` particles.
std::vector<double> sample_diameters(const config::SizeDistribution& psd, std::int64_t count,
                                     std::uint64_t seed);

/// Largest diameter the distribution can produce (m).
double max_diameter(const config::SizeDistribution& psd);

/// Number counts per mixture component for `count` particles (largest remainder, sums to count).
std::vector<std::int64_t> mixture_counts(const config::MixturePsd& mix, std::int64_t count);

}  // namespace spoutdem::particles
