#include "flight_set.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <iterator>
#include <string>
#include <utility>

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
    : vessel_(vessel),
      params_(params),
      window_particle_(window_contact(params.particle, params.tc_rule, false)),
      window_wall_(window_contact(params.wall, params.tc_rule, true)) {
  for (int k = 0; k < 3; ++k) img_.length[k] = vessel.periodic[k] ? vessel.size[k] : 0.0;
  if (params.max_events_per_particle_per_step < 1)
    // The manifest's /collisions/max_events_per_particle_per_step is refused by the reader first.
    throw InputError("collisions::EngineParams::max_events_per_particle_per_step",
                     std::to_string(params.max_events_per_particle_per_step), "must be >= 1");
}

namespace {

// The bits of a 21-bit integer spread three apart (bit b to bit 3 b).
std::uint64_t spread3(std::uint64_t x) {
  x &= 0x1fffffu;
  x = (x | x << 32) & 0x1f00000000ffffu;
  x = (x | x << 16) & 0x1f0000ff0000ffu;
  x = (x | x << 8) & 0x100f00f00f00f00fu;
  x = (x | x << 4) & 0x10c30c30c30c30c3u;
  x = (x | x << 2) & 0x1249249249249249u;
  return x;
}

}  // namespace

std::uint64_t morton_key(std::uint32_t cx, std::uint32_t cy, std::uint32_t cz) {
  return spread3(cx) | spread3(cy) << 1 | spread3(cz) << 2;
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
  // The occupied cells in Morton (Z) order of their coordinates: cells close in space are close
  // in the order along all three axes (in linear order a neighbour along z is a whole x–y plane
  // of cells away), so that the 27 cells of a neighbourhood, and their spheres' states, lie in
  // few stretches of memory. Each cell's spheres follow in store order (the bins are stable).
  const auto nx = static_cast<std::uint32_t>(g_.n[0]), ny = static_cast<std::uint32_t>(g_.n[1]);
  std::vector<std::pair<std::uint64_t, std::uint32_t>> cells;  // (Morton key, linear cell)
  const std::vector<std::uint32_t>& sorted = bins.order();
  const std::vector<std::uint32_t>& cell_of = bins.cell_of();
  for (std::size_t a = 0; a < n; ++a) {
    const std::uint32_t c = cell_of[sorted[a]];
    if (!cells.empty() && cells.back().second == c) continue;
    cells.emplace_back(morton_key(c % nx, (c / nx) % ny, c / (nx * ny)), c);
  }
  std::sort(cells.begin(), cells.end());
  orig_.clear();
  orig_.reserve(n);
  for (const auto& [key, c] : cells)
    for (const std::uint32_t s : bins.cell(c)) orig_.push_back(s);
  return cell_of;
}

void FlightSet::load_flights(const particles::ParticleStore& p, double t0, double dt) {
  SPOUTDEM_ASSERT(p.consistent(), "particle store fields differ in length");
  SPOUTDEM_ASSERT(dt >= 0.0, "negative step");
  SPOUTDEM_ASSERT(orig_.size() == p.size(), "internal order of another store");
  const std::size_t n = p.size();
  t0_ = t0;
  tend_ = dt;
  stats_ = StepStats{};
  stats1_ = StepStats{};
  stats_.step_s = dt;
  flight_.resize(n);
  book_.resize(n);  // each record is reset in the loop below
  omega_.resize(n);
  saved_v_.resize(n);
  const int nt = threads();
#pragma omp parallel for num_threads(nt) schedule(static) if (nt > 1)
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
    Book& b = book_[i];
    b = Book{};
    b.mass = p.mass[s];
    b.tlast = p.last_collision_time[s] - t0;
    b.rank = s;
  }
  // The bed surface of the region diagnostics (StepStats::bed_surface_m).
  surface_z_.clear();
  const double xc = 0.5 * (vessel_.spout_x_min_m + vessel_.spout_x_max_m);
  const double reach = 2.0 * (vessel_.spout_x_max_m - vessel_.spout_x_min_m);
  for (std::uint32_t i = 0; i < n; ++i)
    if (!vessel_.has_spout || std::abs(flight_[i].x[0] - xc) > reach)
      surface_z_.push_back(flight_[i].x[2]);
  if (surface_z_.empty())
    for (std::uint32_t i = 0; i < n; ++i) surface_z_.push_back(flight_[i].x[2]);
  if (!surface_z_.empty()) {
    const auto k = static_cast<std::ptrdiff_t>(0.95 * static_cast<double>(surface_z_.size() - 1));
    std::nth_element(surface_z_.begin(), surface_z_.begin() + k, surface_z_.end());
    stats_.bed_surface_m = surface_z_[static_cast<std::size_t>(k)];
  }
}

int FlightSet::region_of(const double x[3]) const {
  if (x[2] >= stats_.bed_surface_m) return static_cast<int>(BedRegion::freeboard);
  if (vessel_.has_spout && x[0] >= vessel_.spout_x_min_m && x[0] <= vessel_.spout_x_max_m &&
      x[1] >= vessel_.spout_y_min_m && x[1] <= vessel_.spout_y_max_m)
    return static_cast<int>(BedRegion::spout_column);
  return static_cast<int>(BedRegion::annulus);
}

void FlightSet::add_to_site(ContactSite& site, const Vec3& j, const Vec3& n, bool window,
                            bool wall) {
  const double jn = j.dot(n);
  const double jt = (j - jn * n).norm();
  ++site.collisions;
  site.normal_impulse_N_s.add(std::abs(jn));
  site.tangential_impulse_N_s.add(jt);
  if (window) {
    ++site.window_collisions;
    site.window_normal_impulse_N_s.add(std::abs(jn));
  }
  if (wall)
    for (int k = 0; k < 3; ++k) site.impulse_N_s[static_cast<std::size_t>(k)].add(j[k]);
}

void FlightSet::do_pair(std::uint32_t i, std::uint32_t j, double t) {
  if (book_[j].rank < book_[i].rank) std::swap(i, j);  // the same bits whichever sphere's event
  advance_to(i, t);
  advance_to(j, t);
  Flight& a = flight_[i];
  Flight& c = flight_[j];
  double r[3], dv[3];
  relative_state(a, c, img_, t, t, r, dv);
  const double dist = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
  const Vec3 n = dist > 0.0 ? Vec3(r[0] / dist, r[1] / dist, r[2] / dist) : Vec3::UnitZ();
  const bool frozen_a = book_[i].flags & kFrozen, frozen_c = book_[j].flags & kFrozen;
  const bool elastic = (t - book_[i].tlast < params_.tc_s) || (t - book_[j].tlast < params_.tc_s);
  if (elastic) ++st().elastic_events;
  Body ba{to_vec(a.v), omega_[i], book_[i].mass, a.r};
  Body bc{to_vec(c.v), omega_[j], book_[j].mass, c.r};
  const ContactParams& cp = elastic ? window_particle_ : params_.particle;
  Impulse imp;
  if (!frozen_a && !frozen_c) {
    imp = collide_pair(ba, bc, n, cp);
    st().collision_virial_J -= r[0] * imp.j.x() + r[1] * imp.j.y() + r[2] * imp.j.z();
  } else if (frozen_c) {
    imp = collide_wall(ba, n, cp);  // c is an immovable sphere
  } else {
    imp = collide_wall(bc, -n, cp);
  }
  {
    const double contact[3] = {a.x[0] - n.x() * a.r, a.x[1] - n.y() * a.r, a.x[2] - n.z() * a.r};
    add_to_site(st().regions[static_cast<std::size_t>(region_of(contact))], imp.j, n, elastic,
                false);
  }
  book_[i].last = j;
  book_[j].last = i;
  ++st().pair_events;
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
  const bool elastic = t - book_[i].tlast < params_.tc_s;
  if (elastic) ++st().elastic_events;
  Body b{to_vec(f.v), omega_[i], book_[i].mass, f.r};
  const Vec3 v_before = b.v;
  collide_wall(b, n, elastic ? window_wall_ : params_.wall);
  const Vec3 j_on_sphere = book_[i].mass * (b.v - v_before);
  st().wall_impulse_N_s += j_on_sphere;
  add_to_site(st().walls[code], j_on_sphere, n, elastic, true);
  from_vec(b.v, f.v);
  omega_[i] = b.omega;
  book_[i].last = kWallBase + code;
  ++st().wall_events;
  if (log_) log_->push_back({t0_ + t, orig_[i], code, EventKind::wall});
  after_collision(i, t, EventKind::wall, kWallBase + code);
}

void FlightSet::after_collision(std::uint32_t i, double t, EventKind kind, std::uint32_t partner) {
  ++book_[i].ver;
  book_[i].tlast = t;
  book_[i].touched = 1;
  const std::uint32_t events = ++book_[i].nev;
  StepStats& st = this->st();
  if (events > st.max_particle_events ||
      (events == st.max_particle_events && orig_[i] < st.busiest_particle)) {
    st.max_particle_events = events;
    st.busiest_particle = orig_[i];
  }
  if (events >= static_cast<std::uint32_t>(params_.max_events_per_particle_per_step))
    freeze(i, t, kind, partner);
}

void FlightSet::freeze(std::uint32_t i, double t, EventKind kind, std::uint32_t partner) {
  Flight& f = flight_[i];
  saved_v_[i] = to_vec(f.v);
  f.v[0] = f.v[1] = f.v[2] = 0.0;
  book_[i].flags |= kFrozen;
  ++book_[i].ver;
  book_[i].last = kNoParticle;
  ++st().cap_hits;
  if (st().cap_reports.size() < StepStats::kMaxCapReports) {
    CapHit h;
    h.index = orig_[i];
    h.kind = kind;
    h.partner = partner < kWallBase ? static_cast<std::int64_t>(orig_[partner])
                                    : -1 - static_cast<std::int64_t>(partner - kWallBase);
    h.time_s = t0_ + t;
    st().cap_reports.push_back(h);
  }
}

void FlightSet::fold_lane_stats() {
  StepStats& a = stats_;
  StepStats& b = stats1_;
  a.pair_events += b.pair_events;
  a.wall_events += b.wall_events;
  a.cell_events += b.cell_events;
  a.cap_hits += b.cap_hits;
  a.stale_events += b.stale_events;
  a.elastic_events += b.elastic_events;
  a.border_events += b.border_events;
  if (b.max_particle_events > a.max_particle_events ||
      (b.max_particle_events == a.max_particle_events && b.max_particle_events > 0 &&
       b.busiest_particle < a.busiest_particle)) {
    a.max_particle_events = b.max_particle_events;
    a.busiest_particle = b.busiest_particle;
  }
  a.collision_virial_J += b.collision_virial_J;
  a.wall_impulse_N_s += b.wall_impulse_N_s;
  for (std::size_t k = 0; k < a.regions.size(); ++k) a.regions[k] += b.regions[k];
  for (std::size_t k = 0; k < a.walls.size(); ++k) a.walls[k] += b.walls[k];
  // Each lane's reports are its first, in time order: the first of both are among them.
  std::vector<CapHit> merged;
  std::merge(a.cap_reports.begin(), a.cap_reports.end(), b.cap_reports.begin(), b.cap_reports.end(),
             std::back_inserter(merged), [](const CapHit& x, const CapHit& y) {
               return x.time_s < y.time_s || (x.time_s == y.time_s && x.index < y.index);
             });
  if (merged.size() > StepStats::kMaxCapReports) merged.resize(StepStats::kMaxCapReports);
  a.cap_reports = std::move(merged);
  b = StepStats{};
}

bool FlightSet::pair_overlaps(std::uint32_t i, std::uint32_t k, bool note) {
  const Flight& a = flight_[i];
  const Flight& c = flight_[k];
  double r[3], dv[3];
  const double t = std::max(a.t, c.t);
  relative_state(a, c, img_, t, t, r, dv);
  const double s = a.r + c.r;
  const double keep = (1.0 - kOverlapDepth) * (1.0 - kOverlapDepth);
  const double r2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
  if (!(r2 < keep * s * s)) return false;
  if (!note) return true;
  // Rare (an overlap must never happen): its depth for the report.
  const std::uint32_t lo = orig_[i] < orig_[k] ? i : k;
  note_overlap(lo, lo == i ? k : i, s - std::sqrt(r2), 2.0 * std::min(a.r, c.r));
  return true;
}

int FlightSet::wall_overlaps(std::uint32_t i, bool note) {
  const Flight& a = flight_[i];
  int count = 0;
  for (int k = 0; k < 3; ++k) {
    if (g_.periodic[k]) continue;
    const double x = position_at(a, k, a.t);
    const double low = a.r - x, high = x + a.r - g_.length[k];  // depth into each wall
    const double tol = kOverlapDepth * a.r;
    if (!note) {
      if (low > tol || high > tol) ++count;
      continue;
    }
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
  const int nt = threads();
#pragma omp parallel for num_threads(nt) schedule(static) if (nt > 1)
  for (std::uint32_t i = 0; i < n; ++i) {
    advance_to(i, tend_);
    if (book_[i].flags & kFrozen) from_vec(saved_v_[i], flight_[i].v);
  }
}

StepStats FlightSet::write_back(particles::ParticleStore& p) {
  const std::uint32_t n = size();
  const int nt = threads();
#pragma omp parallel for num_threads(nt) schedule(static) if (nt > 1)
  for (std::uint32_t i = 0; i < n; ++i) {
    const std::uint32_t s = orig_[i];
    const Flight& f = flight_[i];
    Vec3 x(f.x[0], f.x[1], f.x[2]);
    for (int k = 0; k < 3; ++k)
      if (g_.periodic[k]) x[k] = wrap_coordinate(x[k], g_.length[k]);
    p.position[s] = x;
    p.velocity[s] = to_vec(f.v);
    p.angular_velocity[s] = omega_[i];
    if (book_[i].touched) p.last_collision_time[s] = t0_ + book_[i].tlast;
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
