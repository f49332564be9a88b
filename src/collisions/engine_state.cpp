#include "engine_state.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "spoutdem/collisions/rules.hpp"
#include "spoutdem/core/error.hpp"

namespace spoutdem::collisions::detail {
namespace {

// A pair that has just collided with each other cannot meet again on straight lines before one
// of them has another collision (in the same periodic image). Right after the collision they
// touch to round-off (gap² ~ 1e-13 σ² for coordinates up to 10³ σ), and a grazing or e_n = 0
// contact may then look "approaching" by round-off: below this gap² / σ² such a pair is not
// re-predicted. Far above round-off, far below any genuine approach of another image.
constexpr double kJustCollided = 1e-10;

}  // namespace

EngineState::EngineState(const geometry::Vessel& vessel, const EngineParams& params)
    : FlightSet(vessel, params) {}

void EngineState::load(const particles::ParticleStore& p, double t0, double dt, bool predict_all) {
  const std::size_t n = p.size();
  double target = params_.cell_size_m > 0.0 ? params_.cell_size_m : auto_cell_size(p.diameter);
  if (!(target > 0.0)) target = vessel_.size.maxCoeff();
  // A sphere of exactly the reference diameter must be "small" with room for round-off.
  g_ = GridGeometry::make(vessel_, target * (1.0 + 1e-9), 32 * n + 65536);
  const double small_limit = g_.min_cell() * (1.0 - 1e-12);
  margin_ = 1e-9 * g_.min_cell();
  const std::vector<std::uint32_t> cell_of = load_spheres(p, t0, dt);

  bool any_large = false;
  for (double d : p.diameter) any_large = any_large || !(d <= small_limit);
  cross_.assign(n, kNever);
  ccode_.assign(n, 0);
  box_.resize(n);
  lin_.resize(n);
  seen_.assign(n, 0);
  stamp_ = 0;
  cells_.reset(g_.count(), n, any_large);
  for (std::uint32_t i = 0; i < n; ++i) {
    const std::uint32_t s = orig_[i];
    const Flight& f = flight_[i];
    if (p.diameter[s] <= small_limit) {
      for (int k = 0; k < 3; ++k) box_[i].lo[k] = box_[i].hi[k] = g_.coord(f.x[k], k);
      lin_[i] = cell_of[s];
      cells_.insert(i, lin_[i]);
    } else {
      flags_[i] = kLarge;
      set_box(i);
      // Cell neighbours must lie within half a box length (nearest image, see prediction.hpp):
      // the box grown by one cell on each side spans at most widest + 2 cells.
      for (int k = 0; k < 3; ++k) {
        const int widest = static_cast<int>(std::ceil(2.0 * (f.r + margin_) / g_.cell[k])) + 1;
        if (g_.periodic[k] && 2 * (widest + 2) > g_.n[k])
          throw InputError("vessel.periodic", std::to_string(p.diameter[s]) + " m",
                           "a periodic axis must be at least twice the largest diameter plus "
                           "six cells (" +
                               std::to_string(g_.cell[k]) + " m)");
      }
      for (int z = box_[i].lo[2]; z <= box_[i].hi[2]; ++z) register_layer(i, 2, z, true);
    }
  }
  if (predict_all)
    for (std::uint32_t i = 0; i < n; ++i) predict(i, 0.0);
}

void EngineState::set_box(std::uint32_t i) {
  const Flight& f = flight_[i];
  const double r = f.r + margin_;
  for (int k = 0; k < 3; ++k) {
    int lo = static_cast<int>(std::floor((f.x[k] - r) / g_.cell[k]));
    int hi = static_cast<int>(std::floor((f.x[k] + r) / g_.cell[k]));
    if (!g_.periodic[k]) {
      lo = std::clamp(lo, 0, g_.n[k] - 1);
      hi = std::clamp(hi, 0, g_.n[k] - 1);
    }
    box_[i].lo[k] = lo;
    box_[i].hi[k] = hi;
  }
}

void EngineState::register_layer(std::uint32_t i, int axis, int layer, bool add) {
  int lo[3], hi[3];
  for (int k = 0; k < 3; ++k) {
    lo[k] = box_[i].lo[k];
    hi[k] = box_[i].hi[k];
  }
  lo[axis] = hi[axis] = layer;
  for (int z = lo[2]; z <= hi[2]; ++z)
    for (int y = lo[1]; y <= hi[1]; ++y)
      for (int x = lo[0]; x <= hi[0]; ++x) {
        const int wx = g_.wrap(x, 0), wy = g_.wrap(y, 1), wz = g_.wrap(z, 2);
        if (wx < 0 || wy < 0 || wz < 0) continue;
        const std::uint32_t c = g_.linear(wx, wy, wz);
        if (add) {
          cells_.add_large(c, i);
        } else {
          cells_.remove_large(c, i);
        }
      }
}

template <bool Smalls, bool Larges, class F>
void EngineState::scan(std::uint32_t i, const int lo[3], const int hi[3], F&& f) {
  const bool larges = Larges && cells_.has_large();
  if (larges && ++stamp_ == 0) {
    std::fill(seen_.begin(), seen_.end(), 0);
    stamp_ = 1;
  }
  for (int z = lo[2]; z <= hi[2]; ++z) {
    const int wz = g_.wrap(z, 2);
    if (wz < 0) continue;
    for (int y = lo[1]; y <= hi[1]; ++y) {
      const int wy = g_.wrap(y, 1);
      if (wy < 0) continue;
      const std::uint32_t row = static_cast<std::uint32_t>((wz * g_.n[1] + wy) * g_.n[0]);
      for (int x = lo[0]; x <= hi[0]; ++x) {
        const int wx = g_.wrap(x, 0);
        if (wx < 0) continue;
        const std::uint32_t c = row + static_cast<std::uint32_t>(wx);
        if constexpr (Smalls) {
          for (std::uint32_t k = cells_.head(c); k != kNoParticle; k = cells_.next(k))
            if (k != i) f(k);
        }
        if constexpr (Larges) {
          if (larges)
            for (std::uint32_t k : cells_.large(c))
              if (k != i && seen_[k] != stamp_) {
                seen_[k] = stamp_;
                f(k);
              }
        }
      }
    }
  }
}

template <class F>
void EngineState::scan_all(std::uint32_t i, F&& f) {
  int lo[3], hi[3];
  for (int k = 0; k < 3; ++k) {
    lo[k] = box_[i].lo[k] - 1;
    hi[k] = box_[i].hi[k] + 1;
  }
  scan<true, true>(i, lo, hi, f);
}

inline void EngineState::consider(std::uint32_t i, std::uint32_t k, double now, Best& b) const {
  const Flight& a = flight_[i];
  const Flight& c = flight_[k];
  const PairPrediction pp = predict_pair(a, c, img_, now);
  double t = pp.t;
  if (!(t < tend_)) return;  // beyond the step, or never
  if (t < now) t = now;
  if (t > b.t || (t == b.t && k > b.partner)) return;
  if (last_[i] == k && last_[k] == i) {
    const double s = a.r + c.r;
    if (pp.gap2 < kJustCollided * s * s) return;
  }
  b = Best{t, k, ver_[k]};
}

void EngineState::consider_walls(std::uint32_t i, double now, Best& b) const {
  const Flight& f = flight_[i];
  for (int k = 0; k < 3; ++k) {
    if (g_.periodic[k]) continue;
    const WallPrediction w = predict_wall(f, k, g_.length[k]);
    if (!(w.t < tend_)) continue;
    const std::uint32_t partner = kWallBase + static_cast<std::uint32_t>(2 * k + w.side);
    if (last_[i] == partner) continue;  // cannot hit the same wall twice in a row
    const double t = w.t < now ? now : w.t;
    if (t < b.t || (t == b.t && partner < b.partner)) b = Best{t, partner, 0};
  }
}

void EngineState::predict_crossing(std::uint32_t i, double now) {
  const Flight& f = flight_[i];
  const Box& bx = box_[i];
  double best = kNever;
  std::uint8_t code = 0;
  auto candidate = [&](double t, int c) {
    if (t < best) {
      best = t;
      code = static_cast<std::uint8_t>(c);
    }
  };
  if (flags_[i] & kLarge) {
    const double r = f.r + margin_;
    for (int k = 0; k < 3; ++k) {
      const double s = g_.cell[k];
      if (f.v[k] > 0.0) {
        if (g_.periodic[k] || bx.hi[k] + 1 < g_.n[k])
          candidate(predict_face(f, k, r, (bx.hi[k] + 1) * s), 4 * k + 1);
        if (bx.lo[k] < bx.hi[k]) candidate(predict_face(f, k, -r, (bx.lo[k] + 1) * s), 4 * k + 3);
      } else if (f.v[k] < 0.0) {
        if (g_.periodic[k] || bx.lo[k] > 0) candidate(predict_face(f, k, -r, bx.lo[k] * s), 4 * k);
        if (bx.lo[k] < bx.hi[k]) candidate(predict_face(f, k, r, bx.hi[k] * s), 4 * k + 2);
      }
    }
  } else {
    for (int k = 0; k < 3; ++k) {
      const int c = bx.lo[k];
      if (f.v[k] > 0.0) {
        if (g_.periodic[k] || c + 1 < g_.n[k])
          candidate(predict_face(f, k, 0.0, (c + 1) * g_.cell[k]), 2 * k + 1);
      } else if (f.v[k] < 0.0) {
        if (g_.periodic[k] || c > 0) candidate(predict_face(f, k, 0.0, c * g_.cell[k]), 2 * k);
      }
    }
  }
  if (!(best < tend_)) {
    best = kNever;
  } else if (best < now) {
    best = now;
  }
  cross_[i] = best;
  ccode_[i] = code;
}

void EngineState::predict(std::uint32_t i, double now) {
  Best b{kNever, kNoParticle, 0};
  consider_walls(i, now, b);
  scan_all(i, [&](std::uint32_t k) { consider(i, k, now, b); });
  best_[i] = b;
  predict_crossing(i, now);
}

Rekeyed EngineState::execute(std::uint32_t i, double t) {
  if (cross_[i] < best_[i].t) {
    if (flags_[i] & kLarge) {
      do_crossing_large(i, t);
    } else {
      do_crossing_small(i, t);
    }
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

void EngineState::do_wall(std::uint32_t i, std::uint32_t code, double t) {
  place_on_wall(i, code, t);
  if (flags_[i] & kLarge) {
    const Box old = box_[i];
    set_box(i);
    const Box now = box_[i];
    bool same = true;
    for (int a = 0; a < 3; ++a) same = same && old.lo[a] == now.lo[a] && old.hi[a] == now.hi[a];
    if (!same) {
      box_[i] = old;
      for (int z = old.lo[2]; z <= old.hi[2]; ++z) register_layer(i, 2, z, false);
      box_[i] = now;
      for (int z = now.lo[2]; z <= now.hi[2]; ++z) register_layer(i, 2, z, true);
    }
  }
  wall_impulse(i, code, t);
}

void EngineState::do_crossing_small(std::uint32_t i, double t) {
  const int k = ccode_[i] >> 1;
  const int dir = (ccode_[i] & 1) ? 1 : -1;
  Box& bx = box_[i];
  cells_.remove(i, lin_[i]);
  const int c = bx.lo[k] + dir;  // unwrapped on a periodic axis
  bx.lo[k] = bx.hi[k] = c;
  lin_[i] = g_.linear(g_.wrap(bx.lo[0], 0), g_.wrap(bx.lo[1], 1), g_.wrap(bx.lo[2], 2));
  cells_.insert(i, lin_[i]);
  int lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = bx.lo[a] - 1;
    hi[a] = bx.lo[a] + 1;
  }
  lo[k] = hi[k] = c + dir;
  Best b = best_[i];
  scan<true, true>(i, lo, hi, [&](std::uint32_t m) { consider(i, m, t, b); });
  best_[i] = b;
  predict_crossing(i, t);
  ++stats_.cell_events;
}

void EngineState::do_crossing_large(std::uint32_t i, double t) {
  const int k = ccode_[i] >> 2;
  const bool up = ccode_[i] & 1;
  const bool lose = ccode_[i] & 2;
  Box& bx = box_[i];
  if (lose) {
    register_layer(i, k, up ? bx.lo[k] : bx.hi[k], false);
    if (up) {
      ++bx.lo[k];
    } else {
      --bx.hi[k];
    }
  } else {
    const int layer = up ? bx.hi[k] + 1 : bx.lo[k] - 1;
    if (up) {
      bx.hi[k] = layer;
    } else {
      bx.lo[k] = layer;
    }
    register_layer(i, k, layer, true);
    Best b = best_[i];
    auto f = [&](std::uint32_t m) { consider(i, m, t, b); };
    int lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      lo[a] = bx.lo[a] - 1;
      hi[a] = bx.hi[a] + 1;
    }
    lo[k] = hi[k] = layer + (up ? 1 : -1);  // small spheres now within one cell of the box
    scan<true, false>(i, lo, hi, f);
    for (int a = 0; a < 3; ++a) {
      lo[a] = bx.lo[a];
      hi[a] = bx.hi[a];
    }
    lo[k] = hi[k] = layer;  // large spheres now sharing a cell with the box
    scan<false, true>(i, lo, hi, f);
    best_[i] = b;
  }
  predict_crossing(i, t);
  ++stats_.cell_events;
}

std::uint64_t EngineState::count_overlaps() {
  std::uint64_t count = 0;
  const std::uint32_t n = size();
  for (std::uint32_t i = 0; i < n; ++i) {
    scan_all(i, [&](std::uint32_t k) {
      if (k > i && pair_overlaps(i, k)) ++count;
    });
    count += static_cast<std::uint64_t>(wall_overlaps(i));
  }
  return count;
}

StepStats EngineState::finish(particles::ParticleStore& p) {
  synchronise();
  if (params_.check_overlaps) stats_.overlaps = count_overlaps();
  return write_back(p);
}

}  // namespace spoutdem::collisions::detail
