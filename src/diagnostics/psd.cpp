#include "spoutdem/diagnostics/psd.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace spoutdem::diagnostics {

PsdStats psd_stats(const particles::ParticleStore& p) {
  PsdStats s;
  s.count = p.size();
  if (p.empty()) return s;
  // Two-pass mean and variance: stable and, summed in index order, deterministic.
  double sum = 0.0;
  for (double d : p.diameter) sum += d;
  s.mean_m = sum / static_cast<double>(s.count);
  double var = 0.0;
  for (double d : p.diameter) var += (d - s.mean_m) * (d - s.mean_m);
  s.sd_m = std::sqrt(var / static_cast<double>(s.count));
  for (double m : p.mass) s.total_mass_kg += m;
  std::vector<double> sorted = p.diameter;
  std::sort(sorted.begin(), sorted.end());
  auto rank = [&](double q) {
    const auto k = static_cast<std::size_t>(std::ceil(q * static_cast<double>(s.count)));
    return sorted[std::clamp<std::size_t>(k, 1, s.count) - 1];
  };
  s.d10_m = rank(0.1);
  s.d50_m = rank(0.5);
  s.d90_m = rank(0.9);
  return s;
}

}  // namespace spoutdem::diagnostics
