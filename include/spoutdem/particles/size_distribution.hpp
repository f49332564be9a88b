// Initial particle size distributions (docs/model.md §9, §11): monodisperse, normal cut at +/- k sd
// (rejection sampling), discrete mixture by mass or by number (exact counts by largest remainder,
// spatially shuffled), explicit list. Draws come from the counter-based stream RngStream::psd keyed
// by particle index, so the diameters depend only on (seed, index). Diameters in m.
#pragma once

#include <cstdint>
#include <variant>
#include <vector>

namespace spoutdem::particles {

// The distributions (the manifest's /particles/size_distribution; its defaults, such as cut_sd,
// are the manifest's: config/job_config.hpp, assembled in sim/assemble.hpp).

/// Monodisperse: every particle has diameter_m.
struct MonoPsd {
  double diameter_m{};
};
/// Normal distribution cut at +/- cut_sd standard deviations (rejection sampling).
struct NormalPsd {
  double mean_m{};
  double sd_m{};
  double cut_sd{};
};
enum class MixtureBasis { mass, number };
struct MixtureComponent {
  double diameter_m{};
  double fraction{};  ///< by mass or by number (basis); fractions are normalised
};
struct MixturePsd {
  MixtureBasis basis{};
  std::vector<MixtureComponent> components;
};
/// Explicit list of diameters, one per particle.
struct ListPsd {
  std::vector<double> diameters_m;
};
using SizeDistribution = std::variant<MonoPsd, NormalPsd, MixturePsd, ListPsd>;

/// Diameters of `count` particles.
std::vector<double> sample_diameters(const SizeDistribution& psd, std::int64_t count,
                                     std::uint64_t seed);

/// Largest diameter the distribution can produce (m).
double max_diameter(const SizeDistribution& psd);

/// Number counts per mixture component for `count` particles (largest remainder, sums to count).
std::vector<std::int64_t> mixture_counts(const MixturePsd& mix, std::int64_t count);

}  // namespace spoutdem::particles
