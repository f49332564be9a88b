#include "engine_nlist.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "spoutdem/collisions/rules.hpp"
#include "spoutdem/core/error.hpp"

namespace spoutdem::collisions::detail {
namespace {

// Same constants and reasoning as engine_state.cpp.
constexpr double kJustCollided = 1e-10;
constexpr double kOverlapDepth = 1e-9;

double wrap_coordinate(double x, double length) {
  if (x >= 0.0 && x < length) return x;
  x -= length * std::floor(x / length);
  if (x >= length) x -= length;
  if (x < 0.0) x = 0.0;
  return x;
}

Vec3 to_vec(const double v[3]) {
  return Vec3(v[0], v[1], v[2]);
}
void from_vec(const Vec3& a, double v[3]) {
  v[0] = a.x();
  v[1] = a.y();
  v[2] = a.z();
}

}  // namespace

NlistState::NlistState(const geometry::Vessel& vessel, const EngineParams& params)
    : vessel_(vessel), params_(params) {
  for (int k = 0; k < 3; ++k) img_.length[k] = vessel.periodic[k] ? vessel.size[k] : 0.0;
  if (params.max_events_per_particle_per_step < 1)
    throw InputError("collisions.max_events_per_particle_per_step",
                     std::to_string(params.max_events_per_particle_per_step), "must be >= 1");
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
  SPOUTDEM_ASSERT(p.consistent(), "particle store fields differ in length");
  SPOUTDEM_ASSERT(dt >= 0.0, "negative step");
  const std::size_t n = p.size();
  if (n >= kWallBase) throw RuntimeError("event engine: too many particles for 32-bit indices");
  t0_ = t0;
  tend_ = dt;
  stats_ = StepStats{};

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

  // Internal order: by centre cell, store order within a cell (counting sort, stable), so that
  // neighbours are close in memory.
  std::vector<std::uint32_t> cell_of(n);
  std::vector<std::uint32_t> start(g_.count() + 1, 0);
  std::vector<Vec3> pos(n);
  for (std::size_t s = 0; s < n; ++s) {
    Vec3 x = p.position[s];
    for (int k = 0; k < 3; ++k)
      if (g_.periodic[k]) x[k] = wrap_coordinate(x[k], g_.length[k]);
    pos[s] = x;
    cell_of[s] = g_.linear(g_.coord(x[0], 0), g_.coord(x[1], 1), g_.coord(x[2], 2));
    ++start[cell_of[s] + 1];
  }
  for (std::size_t c = 0; c < g_.count(); ++c) start[c + 1] += start[c];
  orig_.resize(n);
  for (std::size_t s = 0; s < n; ++s) orig_[start[cell_of[s]]++] = static_cast<std::uint32_t>(s);

  flight_.resize(n);
  best_.assign(n, Best{kNever, kNoParticle, 0});
  exit_.assign(n, kNever);
  centre_.resize(n);
  cell_.resize(n);
  if (nbr_.size() < n) nbr_.resize(n);
  for (std::size_t i = 0; i < n; ++i) nbr_[i].clear();
  ver_.assign(n, 0);
  last_.assign(n, kNoParticle);
  nev_.assign(n, 0);
  flags_.assign(n, 0);
  touched_.assign(n, 0);
  omega_.resize(n);
  saved_v_.resize(n);
  mass_.resize(n);
  tlast_.resize(n);
  cells_.reset(g_.count(), n, false);
  for (std::uint32_t i = 0; i < n; ++i) {
    const std::uint32_t s = orig_[i];
    Flight& f = flight_[i];
    for (int k = 0; k < 3; ++k) {
      f.x[k] = pos[s][k];
      f.v[k] = p.velocity[s][k];
      centre_[i][k] = pos[s][k];
    }
    f.t = 0.0;
    f.r = 0.5 * p.diameter[s];
    omega_[i] = p.angular_velocity[s];
    mass_[i] = p.mass[s];
    tlast_[i] = p.last_collision_time[s] - t0;
    cell_[i] = cell_of[s];
    cells_.insert(i, cell_[i]);
  }
  // Symmetric lists: each overlapping pair found once from its lower index.
  for (std::uint32_t i = 0; i < n; ++i) {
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
            if (k <= i || !neighbourhoods_overlap(i, k)) continue;
            nbr_[i].push_back(k);
            nbr_[k].push_back(i);
          }
        }
      }
    }
  }
  if (predict_all)
    for (std::uint32_t i = 0; i < n; ++i) predict(i, 0.0);
}

void NlistState::build_list(std::uint32_t i) {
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
          if (k == i || !neighbourhoods_overlap(i, k)) continue;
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
  build_list(i);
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

void NlistState::advance_to(std::uint32_t i, double t) {
  Flight& f = flight_[i];
  const double dt = t - f.t;
  for (int k = 0; k < 3; ++k) f.x[k] += f.v[k] * dt;
  f.t = t;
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

void NlistState::do_pair(std::uint32_t i, std::uint32_t j, double t) {
  advance_to(i, t);
  advance_to(j, t);
  Flight& a = flight_[i];
  Flight& c = flight_[j];
  double r[3], dv[3];
  relative_state(a, c, img_, t, t, r, dv);
  const double dist = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
  const Vec3 n = dist > 0.0 ? Vec3(r[0] / dist, r[1] / dist, r[2] / dist) : Vec3::UnitZ();
  const bool frozen_a = flags_[i] & kFrozen, frozen_c = flags_[j] & kFrozen;
  const bool elastic = (t - tlast_[i] < params_.tc_s) || (t - tlast_[j] < params_.tc_s);
  if (elastic) ++stats_.elastic_events;
  Body ba{to_vec(a.v), omega_[i], mass_[i], a.r};
  Body bc{to_vec(c.v), omega_[j], mass_[j], c.r};
  if (!frozen_a && !frozen_c) {
    const Impulse imp = collide_pair(ba, bc, n, params_.particle, elastic);
    stats_.collision_virial_J -= r[0] * imp.j.x() + r[1] * imp.j.y() + r[2] * imp.j.z();
  } else if (frozen_c) {
    collide_wall(ba, n, params_.particle, elastic);
  } else {
    collide_wall(bc, -n, params_.particle, elastic);
  }
  last_[i] = j;
  last_[j] = i;
  ++stats_.pair_events;
  if (log_) log_->push_back({t0_ + t, orig_[i], orig_[j], EventKind::pair});
  if (!frozen_a) {
    from_vec(ba.v, a.v);
    omega_[i] = ba.omega;
    after_collision(i, t, EventKind::pair, j);
  }
  if (!frozen_c) {
    from_vec(bc.v, c.v);
    omega_[j] = bc.omega;
    after_collision(j, t, EventKind::pair, i);
  }
}

void NlistState::do_wall(std::uint32_t i, std::uint32_t code, double t) {
  advance_to(i, t);
  Flight& f = flight_[i];
  const int k = static_cast<int>(code >> 1);
  const bool high = code & 1;
  f.x[k] = high ? g_.length[k] - f.r : f.r;  // exactly in contact: no drift into the wall
  Vec3 n = Vec3::Zero();
  n[k] = high ? -1.0 : 1.0;
  const bool elastic = t - tlast_[i] < params_.tc_s;
  if (elastic) ++stats_.elastic_events;
  Body b{to_vec(f.v), omega_[i], mass_[i], f.r};
  collide_wall(b, n, params_.wall, elastic);
  from_vec(b.v, f.v);
  omega_[i] = b.omega;
  last_[i] = kWallBase + code;
  ++stats_.wall_events;
  if (log_) log_->push_back({t0_ + t, orig_[i], code, EventKind::wall});
  after_collision(i, t, EventKind::wall, kWallBase + code);
}

void NlistState::after_collision(std::uint32_t i, double t, EventKind kind, std::uint32_t partner) {
  ++ver_[i];
  tlast_[i] = t;
  touched_[i] = 1;
  const std::uint32_t events = ++nev_[i];
  if (events > stats_.max_particle_events) {
    stats_.max_particle_events = events;
    stats_.busiest_particle = orig_[i];
  }
  if (events >= static_cast<std::uint32_t>(params_.max_events_per_particle_per_step))
    freeze(i, t, kind, partner);
}

void NlistState::freeze(std::uint32_t i, double t, EventKind kind, std::uint32_t partner) {
  Flight& f = flight_[i];
  saved_v_[i] = to_vec(f.v);
  f.v[0] = f.v[1] = f.v[2] = 0.0;
  flags_[i] |= kFrozen;
  ++ver_[i];
  last_[i] = kNoParticle;
  ++stats_.cap_hits;
  if (stats_.cap_reports.size() < StepStats::kMaxCapReports) {
    CapHit h;
    h.index = orig_[i];
    h.kind = kind;
    h.partner = partner < kWallBase ? static_cast<std::int64_t>(orig_[partner])
                                    : -1 - static_cast<std::int64_t>(partner - kWallBase);
    h.time_s = t0_ + t;
    stats_.cap_reports.push_back(h);
  }
}

std::uint64_t NlistState::count_overlaps() {
  // Two spheres overlap only if their neighbourhoods do (each centre is inside its own), so the
  // lists hold every candidate pair.
  std::uint64_t count = 0;
  const std::uint32_t n = size();
  const double keep = (1.0 - kOverlapDepth) * (1.0 - kOverlapDepth);
  for (std::uint32_t i = 0; i < n; ++i) {
    const Flight& a = flight_[i];
    for (std::uint32_t k : nbr_[i]) {
      if (k < i) continue;
      const Flight& c = flight_[k];
      double r[3], dv[3];
      const double t = std::max(a.t, c.t);
      relative_state(a, c, img_, t, t, r, dv);
      const double s = a.r + c.r;
      if (r[0] * r[0] + r[1] * r[1] + r[2] * r[2] < keep * s * s) ++count;
    }
    for (int k = 0; k < 3; ++k) {
      if (g_.periodic[k]) continue;
      const double x = position_at(a, k, a.t);
      if (x - a.r < -kOverlapDepth * a.r || x + a.r - g_.length[k] > kOverlapDepth * a.r) ++count;
    }
  }
  return count;
}

StepStats NlistState::finish(particles::ParticleStore& p) {
  const std::uint32_t n = size();
  for (std::uint32_t i = 0; i < n; ++i) {
    advance_to(i, tend_);
    Flight& f = flight_[i];
    if (flags_[i] & kFrozen) from_vec(saved_v_[i], f.v);
  }
  if (params_.check_overlaps) stats_.overlaps = count_overlaps();
  for (std::uint32_t i = 0; i < n; ++i) {
    const std::uint32_t s = orig_[i];
    const Flight& f = flight_[i];
    Vec3 x(f.x[0], f.x[1], f.x[2]);
    for (int k = 0; k < 3; ++k)
      if (g_.periodic[k]) x[k] = wrap_coordinate(x[k], g_.length[k]);
    p.position[s] = x;
    p.velocity[s] = to_vec(f.v);
    p.angular_velocity[s] = omega_[i];
    if (touched_[i]) p.last_collision_time[s] = t0_ + tlast_[i];
  }
  for (CapHit& h : stats_.cap_reports) h.id = p.id[h.index];
  return stats_;
}

}  // namespace spoutdem::collisions::detail
