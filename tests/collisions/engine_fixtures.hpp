// Test helpers for the event engine: scene builders (lattice placement + Gaussian velocities from
// Philox, so every seed is fixed), observables, and an O(N²) brute-force reference that finds the
// next event by searching every pair and wall, with the same prediction and rule functions and
// the same lazy per-sphere states as the engine, so both must execute the same events.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "spoutdem/collisions/event_engine.hpp"
#include "spoutdem/collisions/prediction.hpp"
#include "spoutdem/collisions/rules.hpp"
#include "spoutdem/core/rng.hpp"
#include "spoutdem/particles/particle_store.hpp"
#include "testutil/spheres.hpp"

namespace spoutdem::collisions::testing {

/// The engine's parameters the tests start from: the manifest's defaults of /collisions and
/// /numerics (config::JobConfig{}) written out as the engine's own type, so that the engine's
/// tests need neither the manifest layer nor the assembly, with the TC model off (tc_s = 0; the
/// default is 1e-5 s). That the rest still equals what the assembly makes of the defaults is tested
/// where the assembly is (tests/sim/test_fixture_defaults.cpp).
inline EngineParams engine_params() {
  EngineParams p;
  p.particle = {.restitution = 0.97, .tangential_restitution = 0.33, .friction = 0.10};
  p.wall = {.restitution = 0.97, .tangential_restitution = 0.33, .friction = 0.10};
  p.tc_s = 0.0;
  p.tc_rule = TcRule::smooth;
  p.max_events_per_particle_per_step = 1000;
  p.search = Search::automatic;
  p.skin_fraction = 0.25;
  p.threads = 1;
  p.lane_choice = LaneChoice::timed;
  return p;
}
/// engine_params() with `edit` applied.
template <class Edit>
EngineParams engine_params(Edit&& edit) {
  EngineParams p = engine_params();
  edit(p);
  return p;
}

using testutil::add_sphere;
using testutil::box;

/// n spheres of diameter d on a simple cubic lattice of spacing a filling the box from the
/// origin (site centres at (k + 1/2) a), Gaussian velocities of spread sd, zero total momentum.
inline particles::ParticleStore lattice_gas(const geometry::Vessel& v, std::size_t n, double d,
                                            double a, double sd, std::uint64_t seed) {
  particles::ParticleStore p;
  const int nx = static_cast<int>(v.size.x() / a), ny = static_cast<int>(v.size.y() / a);
  for (std::size_t s = 0; p.size() < n; ++s) {
    const int ix = static_cast<int>(s % nx), iy = static_cast<int>((s / nx) % ny),
              iz = static_cast<int>(s / (nx * ny));
    CounterRng rng(seed, RngStream::test, s);
    const Vec3 x((ix + 0.5) * a, (iy + 0.5) * a, (iz + 0.5) * a);
    add_sphere(p, x, sd * Vec3(rng.normal(), rng.normal(), rng.normal()), d);
  }
  Vec3 mom = Vec3::Zero();
  double m = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    mom += p.mass[i] * p.velocity[i];
    m += p.mass[i];
  }
  for (auto& u : p.velocity) u -= mom / m;
  return p;
}

inline double translational_energy(const particles::ParticleStore& p) {
  double e = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) e += 0.5 * p.mass[i] * p.velocity[i].squaredNorm();
  return e;
}
inline Vec3 momentum(const particles::ParticleStore& p) {
  Vec3 m = Vec3::Zero();
  for (std::size_t i = 0; i < p.size(); ++i) m += p.mass[i] * p.velocity[i];
  return m;
}

/// Brute-force reference: every event is the minimum over all pairs and walls, O(N²) per event.
class BruteForce {
 public:
  BruteForce(const geometry::Vessel& v, const EngineParams& params, particles::ParticleStore p)
      : v_(v), params_(params), p_(std::move(p)) {
    for (int k = 0; k < 3; ++k) img_.length[k] = v.periodic[k] ? v.size[k] : 0.0;
    f_.resize(p_.size());
    for (std::size_t i = 0; i < p_.size(); ++i) {
      for (int k = 0; k < 3; ++k) {
        f_[i].x[k] = p_.position[i][k];
        f_[i].v[k] = p_.velocity[i][k];
      }
      f_[i].t = 0.0;
      f_[i].r = 0.5 * p_.diameter[i];
    }
    last_.assign(p_.size(), kNone);
  }

  struct Next {
    double t = kNever;
    std::uint32_t i = 0, j = 0;  // j: partner, or kWall + code
  };
  static constexpr std::uint32_t kWall = 0xfffffff0u, kNone = 0xffffffffu;

  Next next() const {
    Next best;
    const auto n = static_cast<std::uint32_t>(f_.size());
    for (std::uint32_t i = 0; i < n; ++i) {
      for (std::uint32_t j = i + 1; j < n; ++j) {
        const PairPrediction pp = predict_pair(f_[i], f_[j], img_, now_);
        const double t = std::max(pp.t, now_);
        const double s = f_[i].r + f_[j].r;
        if (last_[i] == j && last_[j] == i && pp.gap2 < 1e-10 * s * s) continue;
        if (t < best.t) best = {t, i, j};
      }
      for (int k = 0; k < 3; ++k) {
        if (v_.periodic[k]) continue;
        const WallPrediction w = predict_wall(f_[i], k, v_.size[k]);
        const std::uint32_t code = kWall + static_cast<std::uint32_t>(2 * k + w.side);
        if (last_[i] == code) continue;
        const double t = std::max(w.t, now_);
        if (t < best.t) best = {t, i, code};
      }
    }
    return best;
  }

  void execute(const Next& e) {
    now_ = e.t;
    advance(e.i, e.t);
    Flight& a = f_[e.i];
    const std::size_t i = e.i;
    if (e.j >= kWall) {
      const int k = static_cast<int>((e.j - kWall) >> 1);
      const bool high = (e.j - kWall) & 1;
      a.x[k] = high ? v_.size[k] - a.r : a.r;
      Vec3 n = Vec3::Zero();
      n[k] = high ? -1.0 : 1.0;
      const bool elastic = e.t - p_.last_collision_time[i] < params_.tc_s;
      Body b{Vec3(a.v[0], a.v[1], a.v[2]), p_.angular_velocity[i], p_.mass[i], a.r};
      collide_wall(b, n,
                   elastic ? window_contact(params_.wall, params_.tc_rule, true) : params_.wall);
      store(i, b);
      last_[i] = e.j;
      log.push_back({e.t, e.i, e.j - kWall, EventKind::wall});
      return;
    }
    const std::size_t j = e.j;
    advance(e.j, e.t);
    Flight& c = f_[e.j];
    double r[3], dv[3];
    relative_state(a, c, img_, e.t, e.t, r, dv);
    const double dist = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
    const Vec3 n(r[0] / dist, r[1] / dist, r[2] / dist);
    const bool elastic = (e.t - p_.last_collision_time[i] < params_.tc_s) ||
                         (e.t - p_.last_collision_time[j] < params_.tc_s);
    Body ba{Vec3(a.v[0], a.v[1], a.v[2]), p_.angular_velocity[i], p_.mass[i], a.r};
    Body bc{Vec3(c.v[0], c.v[1], c.v[2]), p_.angular_velocity[j], p_.mass[j], c.r};
    collide_pair(
        ba, bc, n,
        elastic ? window_contact(params_.particle, params_.tc_rule, false) : params_.particle);
    store(i, ba);
    store(j, bc);
    last_[i] = e.j;
    last_[j] = e.i;
    log.push_back({e.t, e.i, e.j, EventKind::pair});
  }

  /// Synchronises every sphere at t and returns the store (positions not wrapped).
  particles::ParticleStore state_at(double t) {
    for (std::size_t i = 0; i < f_.size(); ++i) {
      advance(i, t);
      p_.position[i] = Vec3(f_[i].x[0], f_[i].x[1], f_[i].x[2]);
      p_.velocity[i] = Vec3(f_[i].v[0], f_[i].v[1], f_[i].v[2]);
    }
    return p_;
  }

  std::vector<EventRecord> log;

 private:
  void advance(std::size_t i, double t) {
    const double dt = t - f_[i].t;
    for (int k = 0; k < 3; ++k) f_[i].x[k] += f_[i].v[k] * dt;
    f_[i].t = t;
  }
  void store(std::size_t i, const Body& b) {
    for (int k = 0; k < 3; ++k) f_[i].v[k] = b.v[k];
    p_.angular_velocity[i] = b.omega;
    p_.last_collision_time[i] = now_;
  }
  geometry::Vessel v_;
  EngineParams params_;
  particles::ParticleStore p_;
  Images img_;
  std::vector<Flight> f_;
  std::vector<std::uint32_t> last_;
  double now_ = 0.0;
};

}  // namespace spoutdem::collisions::testing
