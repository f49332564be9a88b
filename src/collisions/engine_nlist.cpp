#include "engine_nlist.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "spoutdem/collisions/rules.hpp"
#include "spoutdem/core/error.hpp"

namespace spoutdem::collisions::detail {
namespace {

// Same reasoning as engine_state.cpp.
constexpr double kJustCollided = 1e-10;

}  // namespace

NlistState::NlistState(const geometry::Vessel& vessel, const EngineParams& params)
    : FlightSet(vessel, params) {
  if (!(params.skin_fraction > 0.0) || !(params.skin_fraction <= 2.0))
    throw InputError("collisions.skin_fraction", std::to_string(params.skin_fraction),
                     "must be in (0, 2]");
}

std::uint32_t NlistState::cell_of_centre(std::uint32_t i) const {
  int c[3];
  for (int k = 0; k < 3; ++k) {
    double x = centre_[i][k];
    if (g_.periodic[k]) x = wrap_coordinate(x, g_.length[k]);
    c[k] = g_.coord(x, k);
  }
  return g_.linear(c[0], c[1], c[2]);
}

bool NlistState::neighbourhoods_overlap(std::uint32_t i, std::uint32_t k) const {
  double d2 = 0.0;
  for (int a = 0; a < 3; ++a) {
    double dx = centre_[i][a] - centre_[k][a];
    if (g_.periodic[a]) dx = min_image(dx, g_.length[a]);
    d2 += dx * dx;
  }
  // The 1e-9 margin covers the round-off of exit times: a centre is never more than
  // skin/2 (1 + 1e-15) from its neighbourhood's centre.
  const double reach = flight_[i].r + flight_[k].r + skin_ * (1.0 + 1e-9);
  return d2 < reach * reach;
}

void NlistState::load(const particles::ParticleStore& p, double t0, double dt, bool predict_all) {
  const std::size_t n = p.size();
  double dmax = 0.0;
  for (double d : p.diameter) dmax = std::max(dmax, d);
  if (!(dmax > 0.0)) dmax = 1e-3 * vessel_.size.maxCoeff();
  skin_ = params_.skin_fraction * dmax;
  half2_ = 0.25 * skin_ * skin_;
  const double target = (dmax + skin_) * (1.0 + 1e-9);
  g_ = GridGeometry::make(vessel_, target, 32 * n + 65536);
  for (int k = 0; k < 3; ++k)
    if (g_.periodic[k] && g_.cell[k] < target)
      throw InputError("vessel.periodic", std::to_string(g_.length[k]) + " m",
                       "a periodic axis must be at least 4 × (largest diameter + skin) = " +
                           std::to_string(4.0 * target) + " m long");
  const std::vector<std::uint32_t> cell_of = load_spheres(p, t0, dt);

  exit_.assign(n, kNever);
  centre_.resize(n);
  cell_.resize(n);
  if (nbr_.size() < n) nbr_.resize(n);
  for (std::size_t i = 0; i < n; ++i) nbr_[i].clear();
  cells_.reset(g_.count(), n, false);
  for (std::uint32_t i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) centre_[i][k] = flight_[i].x[k];
    cell_[i] = cell_of[orig_[i]];
    cells_.insert(i, cell_[i]);
  }
  // Symmetric lists: each overlapping pair found once, from its lower index.
  for (std::uint32_t i = 0; i < n; ++i) link(i, true);
  if (predict_all)
    for (std::uint32_t i = 0; i < n; ++i) predict(i, 0.0);
}

void NlistState::link(std::uint32_t i, bool higher_only) {
  const std::uint32_t c = cell_[i];
  const int cz = static_cast<int>(c / (g_.n[0] * g_.n[1]));
  const int cy = static_cast<int>((c / g_.n[0]) % g_.n[1]);
  const int cx = static_cast<int>(c % g_.n[0]);
  for (int dz = -1; dz <= 1; ++dz) {
    const int wz = g_.wrap(cz + dz, 2);
    if (wz < 0) continue;
    for (int dy = -1; dy <= 1; ++dy) {
      const int wy = g_.wrap(cy + dy, 1);
      if (wy < 0) continue;
      for (int dx = -1; dx <= 1; ++dx) {
        const int wx = g_.wrap(cx + dx, 0);
        if (wx < 0) continue;
        for (std::uint32_t k = cells_.head(g_.linear(wx, wy, wz)); k != kNoParticle;
             k = cells_.next(k)) {
          if (k == i || (higher_only && k < i) || !neighbourhoods_overlap(i, k)) continue;
          nbr_[i].push_back(k);
          nbr_[k].push_back(i);
        }
      }
    }
  }
}

void NlistState::rebuild(std::uint32_t i, double t) {
  // The flight state is not advanced (a rebuild changes no trajectory): predictions stay the
  // bit-identical functions of the lazy states that a brute-force search computes.
  for (std::uint32_t k : nbr_[i]) {
    auto& l = nbr_[k];
    auto it = std::find(l.begin(), l.end(), i);
    SPOUTDEM_ASSERT(it != l.end(), "neighbour lists not symmetric");
    *it = l.back();
    l.pop_back();
  }
  nbr_[i].clear();
  const Flight& f = flight_[i];
  for (int k = 0; k < 3; ++k) centre_[i][k] = position_at(f, k, t);
  const std::uint32_t c = cell_of_centre(i);
  if (c != cell_[i]) {
    cells_.remove(i, cell_[i]);
    cells_.insert(i, c);
    cell_[i] = c;
  }
  link(i, false);
  ++stats_.cell_events;
}

void NlistState::predict_exit(std::uint32_t i, double now) {
  const Flight& f = flight_[i];
  double d[3];
  double a = 0.0, b = 0.0, c = -half2_;
  for (int k = 0; k < 3; ++k) {
    d[k] = position_at(f, k, now) - centre_[i][k];
    a += f.v[k] * f.v[k];
    b += d[k] * f.v[k];
    c += d[k] * d[k];
  }
  double t = kNever;
  if (a > 0.0) {
    // Root of a s² + 2 b s + c = 0 with s ≥ 0 (c ≤ 0 inside): s = (−b + sqrt(b² − a c)) / a,
    // evaluated as −c / (b + sqrt(...)) when b > 0 to avoid cancellation.
    // At or beyond the edge (c ≥ 0, round-off right at an exit): rebuild at once.
    const double disc = std::sqrt(std::max(0.0, b * b - a * c));
    const double s = c >= 0.0 ? 0.0 : (b > 0.0 ? -c / (b + disc) : (disc - b) / a);
    t = now + s;
  }
  if (!(t < tend_)) {
    t = kNever;
  } else if (t < now) {
    t = now;
  }
  exit_[i] = t;
}

void NlistState::predict(std::uint32_t i, double now) {
  Best b{kNever, kNoParticle, 0};
  const Flight& a = flight_[i];
  for (int k = 0; k < 3; ++k) {
    if (g_.periodic[k]) continue;
    const WallPrediction w = predict_wall(a, k, g_.length[k]);
    if (!(w.t < tend_)) continue;
    const std::uint32_t partner = kWallBase + static_cast<std::uint32_t>(2 * k + w.side);
    if (last_[i] == partner) continue;
    const double t = w.t < now ? now : w.t;
    if (t < b.t || (t == b.t && partner < b.partner)) b = Best{t, partner, 0};
  }
  for (std::uint32_t k : nbr_[i]) {
    const Flight& c = flight_[k];
    const PairPrediction pp = predict_pair(a, c, img_, now);
    double t = pp.t;
    if (!(t < tend_)) continue;
    if (t < now) t = now;
    if (t > b.t || (t == b.t && k > b.partner)) continue;
    if (last_[i] == k && last_[k] == i) {
      const double s = a.r + c.r;
      if (pp.gap2 < kJustCollided * s * s) continue;
    }
    b = Best{t, k, ver_[k]};
  }
  best_[i] = b;
  predict_exit(i, now);
}

Rekeyed NlistState::execute(std::uint32_t i, double t) {
  if (exit_[i] < best_[i].t) {
    rebuild(i, t);
    predict(i, t);
    return {i};
  }
  const Best e = best_[i];
  if (e.partner < kWallBase) {
    const std::uint32_t j = e.partner;
    if (ver_[j] != e.aux) {
      ++stats_.stale_events;
      predict(i, t);
      return {i};
    }
    do_pair(i, j, t);
    predict(i, t);
    predict(j, t);
    return {i, j};
  }
  do_wall(i, e.partner - kWallBase, t);
  predict(i, t);
  return {i};
}

void NlistState::do_wall(std::uint32_t i, std::uint32_t code, double t) {
  place_on_wall(i, code, t);
  wall_impulse(i, code, t);
}

std::uint64_t NlistState::count_overlaps() {
  // Two spheres overlap only if their neighbourhoods do (each centre is inside its own), so the
  // lists hold every candidate pair.
  std::uint64_t count = 0;
  const std::uint32_t n = size();
  for (std::uint32_t i = 0; i < n; ++i) {
    for (std::uint32_t k : nbr_[i])
      if (k > i && pair_overlaps(i, k)) ++count;
    count += static_cast<std::uint64_t>(wall_overlaps(i));
  }
  return count;
}

StepStats NlistState::finish(particles::ParticleStore& p) {
  synchronise();
  if (params_.check_overlaps) stats_.overlaps = count_overlaps();
  return write_back(p);
}

}  // namespace spoutdem::collisions::detail
