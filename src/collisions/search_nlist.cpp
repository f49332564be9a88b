#include "search_nlist.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "spoutdem/core/error.hpp"

namespace spoutdem::collisions::detail {
namespace {

// Growth headroom: the grid is sized for spheres up to this factor above the largest diameter at
// the build, so that a growing bed is not rebuilt whenever its largest sphere takes a droplet.
constexpr double kHeadroom = 1.05;
// Slots per list at the first build (grown by doubling when a list fills): ~12 neighbours in a
// packed monodisperse bed with the default skin.
constexpr std::uint32_t kFirstCapacity = 24;

}  // namespace

NeighbourLists::NeighbourLists(const geometry::Vessel& vessel, const EngineParams& params)
    : EventCore(vessel, params) {
  if (!(params.skin_fraction > 0.0) || !(params.skin_fraction <= 2.0))
    throw InputError("/collisions/skin_fraction", std::to_string(params.skin_fraction),
                     "must be in (0, 2]");
}

std::uint32_t NeighbourLists::cell_of_centre(std::uint32_t i) const {
  int c[3];
  for (int k = 0; k < 3; ++k) {
    double x = centre_[i][k];
    if (g_.periodic[k]) x = wrap_coordinate(x, g_.length[k]);
    c[k] = g_.coord(x, k);
  }
  return g_.linear(c[0], c[1], c[2]);
}

bool NeighbourLists::can_keep(const particles::ParticleStore& p, double dmax) const {
  const std::size_t n = p.size();
  if (!kept_ || ids_.size() != n || orig_.size() != n || !(dmax <= dcap_)) return false;
  if (8 * moved_ > n) return false;  // the order has decayed: sort again
  for (std::size_t i = 0; i < n; ++i)
    if (p.id[orig_[i]] != ids_[i]) return false;  // another store, or reordered
  return true;
}

void NeighbourLists::build_all(const particles::ParticleStore& p, double t0, double dt,
                               double dmax) {
  const std::size_t n = p.size();
  skin_ = params_.skin_fraction * dmax;
  half2_ = 0.25 * skin_ * skin_;
  const double target = (kHeadroom * dmax + skin_) * (1.0 + 1e-9);
  g_ = GridGeometry::make(vessel_, target, 32 * n + 65536);
  const double need = (dmax + skin_) * (1.0 + 1e-9);  // a short periodic axis: less headroom
  for (int k = 0; k < 3; ++k)
    if (g_.periodic[k] && g_.cell[k] < need)
      throw InputError("/vessel/periodic/" + std::string(1, "xyz"[k]),
                       std::to_string(g_.length[k]) + " m",
                       "a periodic axis must be at least 4 × (largest diameter + skin) = " +
                           std::to_string(4.0 * need) + " m long");
  // Along an axis of one cell with walls every sphere is a candidate anyway.
  double cell = kNever;
  for (int k = 0; k < 3; ++k)
    if (g_.n[k] > 1 || g_.periodic[k]) cell = std::min(cell, g_.cell[k]);
  dcap_ = cell / (1.0 + 1e-9) - skin_;

  const std::vector<std::uint32_t> cell_of = order_by_cell(p);
  load_flights(p, t0, dt);
  ids_.resize(n);
  centre_.resize(n);
  cell_.resize(n);
  cap_ = kFirstCapacity;
  nbr_.assign(n * cap_, 0);
  nn_.assign(n, 0);
  cells_.reset(g_.count(), n, false);
  for (std::uint32_t i = 0; i < n; ++i) {
    ids_[i] = p.id[orig_[i]];
    for (int k = 0; k < 3; ++k) centre_[i][k] = flight_[i].x[k];
    centre_[i][3] = flight_[i].r;
    cell_[i] = cell_of[orig_[i]];  // the cell of the (wrapped) position: the centre's
    cells_.insert(i, cell_[i]);
  }
  // Symmetric lists: each overlapping pair found once, from its lower index.
  for (std::uint32_t i = 0; i < n; ++i) link(i, true);
  moved_ = 0;
  moved_flag_.assign(n, 0);
  kept_ = true;
}

void NeighbourLists::reload(const particles::ParticleStore& p, double t0, double dt) {
  load_flights(p, t0, dt);
  // Between steps only growth moves a sphere or changes its radius: those are rebuilt (in
  // internal order; each rebuild leaves the lists symmetric and valid for the spheres already
  // done). Periodic axes: the centre is taken to the image nearest the wrapped position.
  const std::uint32_t n = size();
  for (std::uint32_t i = 0; i < n; ++i) {
    const Flight& f = flight_[i];
    double d2 = 0.0;
    for (int k = 0; k < 3; ++k) {
      if (g_.periodic[k]) {
        const double l = g_.length[k];
        const double off = f.x[k] - centre_[i][k];
        if (off > 0.5 * l || off < -0.5 * l) centre_[i][k] += l * std::nearbyint(off / l);
      }
      const double dx = f.x[k] - centre_[i][k];
      d2 += dx * dx;
    }
    if (f.r != centre_[i][3] || !(d2 < half2_ * (1.0 - 1e-9))) rebuild(i, 0.0);
  }
}

void NeighbourLists::load(const particles::ParticleStore& p, double t0, double dt,
                          bool predict_all) {
  double dmax = 0.0;
  for (double d : p.diameter) dmax = std::max(dmax, d);
  if (!(dmax > 0.0)) dmax = 1e-3 * vessel_.size.maxCoeff();
  if (can_keep(p, dmax)) {
    reload(p, t0, dt);
  } else {
    build_all(p, t0, dt, dmax);
  }
  if (predict_all) predict_all_once(0.0);  // the lists are symmetric
}

StepStats NeighbourLists::advance(particles::ParticleStore& p, double t0, double dt, Queues& q) {
  return advance_with(*this, q, p, t0, dt);
}

void NeighbourLists::grow_lists() {
  const std::size_t n = nn_.size();
  const std::uint32_t cap = 2 * cap_;
  std::vector<std::uint32_t> wider(n * cap, 0);
  for (std::size_t i = 0; i < n; ++i)
    std::copy_n(nbr_.begin() + static_cast<std::ptrdiff_t>(i * cap_), nn_[i],
                wider.begin() + static_cast<std::ptrdiff_t>(i * cap));
  nbr_.swap(wider);
  cap_ = cap;
}

void NeighbourLists::link(std::uint32_t i, bool higher_only) {
  const std::uint32_t c = cell_[i];
  const auto nx = static_cast<std::uint32_t>(g_.n[0]), ny = static_cast<std::uint32_t>(g_.n[1]);
  const auto cx = static_cast<int>(c % nx), cy = static_cast<int>((c / nx) % ny),
             cz = static_cast<int>(c / (nx * ny));
  // Gather the candidates of the 27 cells first and ask for their centres, so that the cache
  // misses of a scattered neighbourhood overlap instead of queueing one after another.
  scratch_.clear();
  for_each_neighbour_cell(g_, cx, cy, cz, [&](std::uint32_t cell) {
    for (const std::uint32_t k : cells_.members(cell)) scratch_.push_back(k);
  });
  for (const std::uint32_t k : scratch_) __builtin_prefetch(&centre_[k]);
  // Neighbourhoods overlap when |c_i − c_k| < R_i + R_k + skin; the 1e-9 margin covers the
  // round-off of exit times (a centre is never more than skin/2 (1 + 1e-15) from its
  // neighbourhood's centre). Centre and radius of a candidate are one 32-byte load; the
  // distances are tested several at a time (within_reach), the kept in scratch order.
  const std::array<double, 4> ci = centre_[i];
  const double reach_i = ci[3] + skin_ * (1.0 + 1e-9);
  const auto m = static_cast<std::uint32_t>(scratch_.size());
  near_.resize(m);
  const std::uint32_t kept =
      within_reach(centre_.data(), scratch_.data(), m, ci.data(), reach_i, img_, near_.data());
  for (std::uint32_t a = 0; a < kept; ++a) {
    const std::uint32_t k = near_[a];
    if (k == i || (higher_only && k < i)) continue;
    push(i, k);
    push(k, i);
  }
}

void NeighbourLists::unlink(std::uint32_t i) {
  const std::uint32_t* li = nbr_.data() + static_cast<std::size_t>(i) * cap_;
  for (std::uint32_t a = 0; a < nn_[i]; ++a) {
    const std::uint32_t k = li[a];
    std::uint32_t* lk = nbr_.data() + static_cast<std::size_t>(k) * cap_;
    std::uint32_t* end = lk + nn_[k];
    std::uint32_t* it = std::find(lk, end, i);
    SPOUTDEM_ASSERT(it != end, "neighbour lists not symmetric");
    *it = *(end - 1);
    --nn_[k];
  }
  nn_[i] = 0;
}

void NeighbourLists::rebuild(std::uint32_t i, double t) {
  // The flight state is not advanced (a rebuild changes no trajectory): predictions stay the
  // bit-identical functions of the lazy states that a brute-force search computes.
  unlink(i);
  const Flight& f = flight_[i];
  for (int k = 0; k < 3; ++k) centre_[i][k] = position_at(f, k, t);
  centre_[i][3] = f.r;
  const std::uint32_t c = cell_of_centre(i);
  if (c != cell_[i]) {
    cells_.remove(i, cell_[i]);
    cells_.insert(i, c);
    cell_[i] = c;
    if (!moved_flag_[i]) {
      moved_flag_[i] = 1;
      ++moved_;
    }
  }
  link(i, false);
}

void NeighbourLists::predict_exit(std::uint32_t i, double now) {
  const Flight& f = flight_[i];
  double d[3];
  double a = 0.0, b = 0.0, c = -half2_;
  for (int k = 0; k < 3; ++k) {
    d[k] = position_at(f, k, now) - centre_[i][k];
    a += f.v[k] * f.v[k];
    b += d[k] * f.v[k];
    c += d[k] * d[k];
  }
  // No exit before the step's end when even the straight line's farthest reach stays inside:
  // (|d| + |v| Δτ)² ≤ 2 (|d|² + |v|² Δτ²) < (skin/2)², a factor-2 margin far above round-off,
  // decided without the square root (a resting bed's spheres almost never leave in a step).
  const double left = tend_ - now;
  if (2.0 * (c + half2_ + a * left * left) < half2_) {
    book_[i].exit = kNever;
    return;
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
  book_[i].exit = t;
}

template class EventCore<NeighbourLists>;

}  // namespace spoutdem::collisions::detail
