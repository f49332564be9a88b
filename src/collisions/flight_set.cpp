#include "flight_set.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "spoutdem/collisions/rules.hpp"
#include "spoutdem/core/error.hpp"

namespace spoutdem::collisions::detail {
namespace {

// Overlap diagnostic: depth beyond 1e-9 of the contact distance (round-off is ~1e-13).
constexpr double kOverlapDepth = 1e-9;

Vec3 to_vec(const double v[3]) {
  return Vec3(v[0], v[1], v[2]);
}
void from_vec(const Vec3& a, double v[3]) {
  v[0] = a.x();
  v[1] = a.y();
  v[2] = a.z();
}

}  // namespace

double wrap_coordinate(double x, double length) {
  if (x >= 0.0 && x < length) return x;
  x -= length * std::floor(x / length);
  if (x >= length) x -= length;
  if (x < 0.0) x = 0.0;
  return x;
}

FlightSet::FlightSet(const geometry::Vessel& vessel, const EngineParams& params)
    : vessel_(vessel), params_(params) {
  for (int k = 0; k < 3; ++k) img_.length[k] = vessel.periodic[k] ? vessel.size[k] : 0.0;
  if (params.max_events_per_particle_per_step < 1)
    throw InputError("/collisions/max_events_per_particle_per_step",
                     std::to_string(params.max_events_per_particle_per_step), "must be >= 1");
}

std::vector<std::uint32_t> FlightSet::order_by_cell(const particles::ParticleStore& p) {
  const std::size_t n = p.size();
  if (n >= kWallBase) throw RuntimeError("event engine: too many particles for 32-bit indices");
  CellBins bins;
  bins.build(g_, n, [&](std::size_t s) {
    std::array<double, 3> x;
    for (int k = 0; k < 3; ++k) {
      x[k] = p.position[s][k];
      if (g_.periodic[k]) x[k] = wrap_coordinate(x[k], g_.length[k]);
    }
    return x;
  });
  orig_ = bins.order();
  return bins.cell_of();
}

void FlightSet::load_flights(const particles::ParticleStore& p, double t0, double dt) {
  SPOUTDEM_ASSERT(p.consistent(), "particle store fields differ in length");
  SPOUTDEM_ASSERT(dt >= 0.0, "negative step");
  SPOUTDEM_ASSERT(orig_.size() == p.size(), "internal order of another store");
  const std::size_t n = p.size();
  t0_ = t0;
  tend_ = dt;
  stats_ = StepStats{};
  flight_.resize(n);
  best_.assign(n, Best{kNever, kNoParticle, 0});
  ver_.assign(n, 0);
  last_.assign(n, kNoParticle);
  nev_.assign(n, 0);
  flags_.assign(n, 0);
  omega_.resize(n);
  saved_v_.resize(n);
  mass_.resize(n);
  tlast_.resize(n);
  touched_.assign(n, 0);
  for (std::uint32_t i = 0; i < n; ++i) {
    const std::uint32_t s = orig_[i];
    Flight& f = flight_[i];
    for (int k = 0; k < 3; ++k) {
      double x = p.position[s][k];
      if (g_.periodic[k]) x = wrap_coordinate(x, g_.length[k]);
      f.x[k] = x;
      f.v[k] = p.velocity[s][k];
    }
    f.t = 0.0;
    f.r = 0.5 * p.diameter[s];
    omega_[i] = p.angular_velocity[s];
    mass_[i] = p.mass[s];
    tlast_[i] = p.last_collision_time[s] - t0;
  }
}

void FlightSet::do_pair(std::uint32_t i, std::uint32_t j, double t) {
  if (orig_[j] < orig_[i]) std::swap(i, j);  // the same bits whichever sphere's event it was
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
    collide_wall(ba, n, params_.particle, elastic);  // c is an immovable sphere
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

void FlightSet::place_on_wall(std::uint32_t i, std::uint32_t code, double t) {
  advance_to(i, t);
  Flight& f = flight_[i];
  const int k = static_cast<int>(code >> 1);
  f.x[k] = (code & 1) ? g_.length[k] - f.r : f.r;  // exactly in contact: no drift into the wall
}

void FlightSet::wall_impulse(std::uint32_t i, std::uint32_t code, double t) {
  Flight& f = flight_[i];
  const int k = static_cast<int>(code >> 1);
  Vec3 n = Vec3::Zero();
  n[k] = (code & 1) ? -1.0 : 1.0;
  const bool elastic = t - tlast_[i] < params_.tc_s;
  if (elastic) ++stats_.elastic_events;
  Body b{to_vec(f.v), omega_[i], mass_[i], f.r};
  const Vec3 v_before = b.v;
  collide_wall(b, n, params_.wall, elastic);
  stats_.wall_impulse_N_s += mass_[i] * (b.v - v_before);
  from_vec(b.v, f.v);
  omega_[i] = b.omega;
  last_[i] = kWallBase + code;
  ++stats_.wall_events;
  if (log_) log_->push_back({t0_ + t, orig_[i], code, EventKind::wall});
  after_collision(i, t, EventKind::wall, kWallBase + code);
}

void FlightSet::after_collision(std::uint32_t i, double t, EventKind kind, std::uint32_t partner) {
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

void FlightSet::freeze(std::uint32_t i, double t, EventKind kind, std::uint32_t partner) {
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

bool FlightSet::pair_overlaps(std::uint32_t i, std::uint32_t k) {
  const Flight& a = flight_[i];
  const Flight& c = flight_[k];
  double r[3], dv[3];
  const double t = std::max(a.t, c.t);
  relative_state(a, c, img_, t, t, r, dv);
  const double s = a.r + c.r;
  const double keep = (1.0 - kOverlapDepth) * (1.0 - kOverlapDepth);
  const double r2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
  if (!(r2 < keep * s * s)) return false;
  // Rare (an overlap must never happen): its depth for the report.
  const std::uint32_t lo = orig_[i] < orig_[k] ? i : k;
  note_overlap(lo, lo == i ? k : i, s - std::sqrt(r2), 2.0 * std::min(a.r, c.r));
  return true;
}

int FlightSet::wall_overlaps(std::uint32_t i) {
  const Flight& a = flight_[i];
  int count = 0;
  for (int k = 0; k < 3; ++k) {
    if (g_.periodic[k]) continue;
    const double x = position_at(a, k, a.t);
    const double low = a.r - x, high = x + a.r - g_.length[k];  // depth into each wall
    const double tol = kOverlapDepth * a.r;
    if (low > tol) note_overlap(i, kWallBase + static_cast<std::uint32_t>(2 * k), low, 2.0 * a.r);
    if (high > tol)
      note_overlap(i, kWallBase + static_cast<std::uint32_t>(2 * k + 1), high, 2.0 * a.r);
    if (low > tol || high > tol) ++count;
  }
  return count;
}

void FlightSet::note_overlap(std::uint32_t i, std::uint32_t partner, double depth,
                             double diameter) {
  const double relative = depth / diameter;
  OverlapReport& d = stats_.deepest_overlap;
  if (!(relative > d.relative)) return;
  d.depth_m = depth;
  d.relative = relative;
  d.index = orig_[i];
  d.partner = partner < kWallBase ? static_cast<std::int64_t>(orig_[partner])
                                  : -1 - static_cast<std::int64_t>(partner - kWallBase);
}

void FlightSet::synchronise() {
  const std::uint32_t n = size();
  for (std::uint32_t i = 0; i < n; ++i) {
    advance_to(i, tend_);
    if (flags_[i] & kFrozen) from_vec(saved_v_[i], flight_[i].v);
  }
}

StepStats FlightSet::write_back(particles::ParticleStore& p) {
  const std::uint32_t n = size();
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
  OverlapReport& d = stats_.deepest_overlap;
  if (d.relative > 0.0) {
    d.id = p.id[d.index];
    if (d.partner >= 0) d.partner_id = p.id[static_cast<std::size_t>(d.partner)];
  }
  return stats_;
}

}  // namespace spoutdem::collisions::detail
