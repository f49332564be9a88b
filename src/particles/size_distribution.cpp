#include "spoutdem/particles/size_distribution.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "spoutdem/core/error.hpp"
#include "spoutdem/core/rng.hpp"

namespace spoutdem::particles {
namespace {

template <class... Ts>
struct Overloaded : Ts... {
  using Ts::operator()...;
};
template <class... Ts>
Overloaded(Ts...) -> Overloaded<Ts...>;

double sample_normal_cut(const NormalPsd& n, std::uint64_t seed, std::uint64_t index) {
  if (n.sd_m == 0.0) return n.mean_m;
  CounterRng rng(seed, RngStream::psd, index);
  // Rejection: the acceptance probability is erf(k/sqrt 2) (0.9973 at k = 3), so the loop ends;
  // the cap only guards against a degenerate k.
  for (int attempt = 0; attempt < 100000; ++attempt) {
    const double z = rng.normal();
    if (std::abs(z) <= n.cut_sd) return n.mean_m + n.sd_m * z;
  }
  throw RuntimeError("normal size distribution: rejection sampling did not converge");
}

}  // namespace

std::vector<std::int64_t> mixture_counts(const MixturePsd& mix, std::int64_t count) {
  const std::size_t k = mix.components.size();
  std::vector<double> weight(k);
  for (std::size_t i = 0; i < k; ++i) {
    const auto& c = mix.components[i];
    // By mass: the number fraction is proportional to w_i / d_i^3 (equal density).
    weight[i] = mix.basis == MixtureBasis::mass
                    ? c.fraction / (c.diameter_m * c.diameter_m * c.diameter_m)
                    : c.fraction;
  }
  const double total = std::accumulate(weight.begin(), weight.end(), 0.0);
  std::vector<std::int64_t> n(k);
  std::vector<std::pair<double, std::size_t>> remainder(k);
  std::int64_t assigned = 0;
  for (std::size_t i = 0; i < k; ++i) {
    const double exact = static_cast<double>(count) * weight[i] / total;
    n[i] = static_cast<std::int64_t>(std::floor(exact));
    assigned += n[i];
    remainder[i] = {exact - static_cast<double>(n[i]), i};
  }
  // Largest remainder; ties go to the lower index so the result is deterministic.
  std::stable_sort(remainder.begin(), remainder.end(),
                   [](const auto& a, const auto& b) { return a.first > b.first; });
  for (std::size_t j = 0; assigned < count; ++j, ++assigned) ++n[remainder[j % k].second];
  return n;
}

std::vector<double> sample_diameters(const SizeDistribution& psd, std::int64_t count,
                                     std::uint64_t seed) {
  const auto n = static_cast<std::size_t>(count);
  std::vector<double> d(n);
  std::visit(
      Overloaded{
          [&](const MonoPsd& m) { std::fill(d.begin(), d.end(), m.diameter_m); },
          [&](const NormalPsd& g) {
            for (std::size_t i = 0; i < n; ++i) d[i] = sample_normal_cut(g, seed, i);
          },
          [&](const MixturePsd& mix) {
            const auto counts = mixture_counts(mix, count);
            std::size_t at = 0;
            for (std::size_t c = 0; c < counts.size(); ++c)
              for (std::int64_t j = 0; j < counts[c]; ++j) d[at++] = mix.components[c].diameter_m;
            // Fisher–Yates with one counter-based draw per swap: components mix in space.
            for (std::size_t i = n; i > 1; --i) {
              CounterRng rng(seed, RngStream::mixture, i);
              const auto j = static_cast<std::size_t>(rng.uniform() * static_cast<double>(i));
              std::swap(d[i - 1], d[std::min(j, i - 1)]);
            }
          },
          [&](const ListPsd& l) {
            SPOUTDEM_ASSERT(l.diameters_m.size() == n, "list length checked by the manifest");
            std::copy(l.diameters_m.begin(), l.diameters_m.end(), d.begin());
          },
      },
      psd);
  return d;
}

double max_diameter(const SizeDistribution& psd) {
  return std::visit(Overloaded{
                        [](const MonoPsd& m) { return m.diameter_m; },
                        [](const NormalPsd& g) { return g.mean_m + g.cut_sd * g.sd_m; },
                        [](const MixturePsd& mix) {
                          double m = 0.0;
                          for (const auto& c : mix.components) m = std::max(m, c.diameter_m);
                          return m;
                        },
                        [](const ListPsd& l) {
                          return l.diameters_m.empty() ? 0.0
                                                       : *std::max_element(l.diameters_m.begin(),
                                                                           l.diameters_m.end());
                        },
                    },
                    psd);
}

}  // namespace spoutdem::particles
