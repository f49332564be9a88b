#include "spoutdem/coupling/exchange.hpp"

#include <cmath>
#include <limits>
#include <numbers>

#include "spoutdem/closures/drag.hpp"
#include "spoutdem/core/error.hpp"
#include "spoutdem/core/parallel.hpp"

namespace spoutdem::coupling {
namespace {

/// The faces of family d that carry an unknown, as (i, j, k) ranges.
template <class F>
void for_each_unknown_face(const grid::StaggeredGrid& g, int d, F&& f) {
  if (g.collapsed(d)) return;
  const auto e = g.face_extent(d);
  std::array<int, 3> lo = {0, 0, 0}, hi = {e[0], e[1], e[2]};
  if (g.periodic(d)) {
    hi[d] = g.n(d);  // face n duplicates face 0
  } else {
    lo[d] = 1;
    hi[d] = g.n(d);  // faces 1..n−1
  }
  for (int k = lo[2]; k < hi[2]; ++k)
    for (int j = lo[1]; j < hi[1]; ++j)
      for (int i = lo[0]; i < hi[0]; ++i) f(i, j, k);
}

}  // namespace

Exchange::Exchange(const grid::StaggeredGrid& grid, const Mapper& mapper, GasProperties gas)
    : grid_(grid), mapper_(mapper), gas_(gas) {}

ExchangePlan Exchange::prepare(const particles::ParticleStore& p, const grid::Field& eps_f,
                               const grid::FaceFields& u, const std::vector<Vec3>& accel, double dt,
                               grid::FaceFields& beta, grid::FaceFields& particle_velocity) const {
  std::vector<ParticleStencils> st;
  mapper_.stencils(p, st);
  return prepare(p, st, eps_f, u, accel, dt, beta, particle_velocity);
}

Vec3 Exchange::apply(particles::ParticleStore& p, const ExchangePlan& plan,
                     const grid::FaceFields& u) const {
  std::vector<ParticleStencils> st;
  mapper_.stencils(p, st);
  return apply(p, st, plan, u);
}

ExchangePlan Exchange::prepare(const particles::ParticleStore& p,
                               const std::vector<ParticleStencils>& st, const grid::Field& eps_f,
                               const grid::FaceFields& u, const std::vector<Vec3>& accel, double dt,
                               grid::FaceFields& beta, grid::FaceFields& particle_velocity) const {
  SPOUTDEM_ASSERT(st.size() == p.size(), "one set of stencils per particle");
  SPOUTDEM_ASSERT(accel.size() == p.size(), "one acceleration per particle");
  if (!(dt > 0.0)) throw InputError("exchange", std::to_string(dt), "flow step must be positive");
  ExchangePlan plan;
  plan.dt_s = dt;
  plan.tau_s.resize(p.size());
  plan.one_minus_e.resize(p.size());
  plan.accel_m_s2 = accel;
  grid::FaceFields momentum;
  for (int d = 0; d < 3; ++d) {
    beta[d] = grid_.make_face_field(d);
    momentum[d] = grid_.make_face_field(d);
    particle_velocity[d] = grid_.make_face_field(d);
  }
  const double inv_cell = 1.0 / grid_.cell_volume();
  // Per particle: the relaxation factors, and k_eff and the momentum k_eff v − m c a spread onto
  // the faces (into per-thread partial fields with several threads, summed in thread order).
  auto particles_in = [&](parallel::Range r, grid::FaceFields& b, grid::FaceFields& mo) {
    for (std::size_t i = r.begin; i < r.end; ++i) {
      const double d_p = p.diameter[i];
      const double ef = Mapper::gather(st[i][0], eps_f);
      const Vec3 slip = Mapper::velocity(st[i], u) - p.velocity[i];
      const closures::DragState s{.eps_f = ef,
                                  .d_p = d_p,
                                  .slip = slip.norm(),
                                  .rho_f = gas_.density_kg_m3,
                                  .mu_f = gas_.viscosity_Pa_s};
      const double k = closures::particle_drag_coefficient(gas_.drag, s);
      const double m = p.mass[i];
      const double tau = k > 0.0 ? m / k : std::numeric_limits<double>::infinity();
      const double x_rel = dt / tau;
      const double ome = -std::expm1(-x_rel);  // 1 − E, accurate for small Δt/τ
      plan.tau_s[i] = tau;
      plan.one_minus_e[i] = ome;
      const double k_eff = m * ome / dt;
      // m a (τ (1 − E) − Δt) / Δt = m a (ome / x − 1), finite as τ → ∞ (→ 0) and τ → 0 (→ −m a).
      const double c = x_rel > 0.0 ? ome / x_rel - 1.0 : 0.0;
      const Vec3 extra = m * c * accel[i];
      for (int d = 0; d < 3; ++d) {
        const double mom = k_eff * p.velocity[i][d] - extra[d];
        mapper_.spread(d, st[i][static_cast<std::size_t>(d + 1)], k_eff * inv_cell, b[d]);
        mapper_.spread(d, st[i][static_cast<std::size_t>(d + 1)], mom * inv_cell, mo[d]);
      }
    }
  };
  const int threads = mapper_.threads();
  if (threads == 1) {
    particles_in({0, p.size()}, beta, momentum);
  } else {
    const auto nt = static_cast<std::size_t>(threads);
    partial_beta_.resize(nt);
    partial_momentum_.resize(nt);
    parallel::for_chunks(threads, [&](int c) {
      const auto t = static_cast<std::size_t>(c);
      for (int d = 0; d < 3; ++d) {
        auto& b = partial_beta_[t][d];
        auto& mo = partial_momentum_[t][d];
        if (b.data().size() != beta[d].data().size()) {
          b = beta[d];
          mo = beta[d];
        }
        b.fill(0.0);
        mo.fill(0.0);
      }
      particles_in(parallel::chunk(p.size(), c, threads), partial_beta_[t], partial_momentum_[t]);
    });
    std::vector<const grid::Field*> part(nt);
    for (int d = 0; d < 3; ++d) {
      for (std::size_t t = 0; t < nt; ++t) part[t] = &partial_beta_[t][d];
      add_partials(part, beta[d], threads);
      for (std::size_t t = 0; t < nt; ++t) part[t] = &partial_momentum_[t][d];
      add_partials(part, momentum[d], threads);
    }
  }
  for (int d = 0; d < 3; ++d) {
    auto& b = beta[d].data();
    auto& mo = momentum[d].data();
    auto& v = particle_velocity[d].data();
    for (std::size_t f = 0; f < b.size(); ++f) v[f] = b[f] > 0.0 ? mo[f] / b[f] : 0.0;
  }
  return plan;
}

Vec3 Exchange::apply(particles::ParticleStore& p, const std::vector<ParticleStencils>& st,
                     const ExchangePlan& plan, const grid::FaceFields& u) const {
  SPOUTDEM_ASSERT(plan.tau_s.size() == p.size(), "exchange plan of another particle set");
  SPOUTDEM_ASSERT(st.size() == p.size(), "one set of stencils per particle");
  const double dt = plan.dt_s;
  const int threads = mapper_.threads();
  std::vector<Vec3> partial(static_cast<std::size_t>(threads), Vec3::Zero());
  parallel::for_chunks(threads, [&](int c) {
    const parallel::Range r = parallel::chunk(p.size(), c, threads);
    Vec3 sum = Vec3::Zero();
    for (std::size_t i = r.begin; i < r.end; ++i) {
      const Vec3& a = plan.accel_m_s2[i];
      const Vec3 v0 = p.velocity[i];
      const double ome = plan.one_minus_e[i];
      const double tau = plan.tau_s[i];
      Vec3 v1;
      if (std::isinf(tau)) {
        v1 = v0 + dt * a;  // no drag
      } else {
        const Vec3 uf = Mapper::velocity(st[i], u);
        // v∞ + (v0 − v∞) E = v0 + (1 − E)(v∞ − v0), v∞ = u + a τ.
        v1 = v0 + ome * (uf + tau * a - v0);
      }
      p.velocity[i] = v1;
      sum += p.mass[i] * (v1 - v0) - p.mass[i] * dt * a;
    }
    partial[static_cast<std::size_t>(c)] = sum;
  });
  Vec3 total = Vec3::Zero();
  for (const Vec3& x : partial) total += x;
  return total;
}

Vec3 Exchange::gas_impulse(const grid::FaceFields& beta, const grid::FaceFields& vp,
                           const grid::FaceFields& u, double dt) const {
  Vec3 total = Vec3::Zero();
  const double vol = grid_.cell_volume();
  for (int d = 0; d < 3; ++d)
    for_each_unknown_face(grid_, d, [&](int i, int j, int k) {
      total[d] += beta[d](i, j, k) * (u[d](i, j, k) - vp[d](i, j, k)) * vol * dt;
    });
  return total;
}

grid::FaceFields pressure_gradient(const grid::StaggeredGrid& g, const grid::Field& p) {
  grid::FaceFields out = g.make_face_fields();
  for (int d = 0; d < 3; ++d)
    for_each_unknown_face(g, d, [&](int i, int j, int k) {
      std::array<int, 3> lo = {i, j, k};
      lo[d] -= 1;
      if (lo[d] < 0) lo[d] += g.n(d);  // periodic: face 0 between cells n−1 and 0
      out[d](i, j, k) = (p(i, j, k) - p(lo[0], lo[1], lo[2])) / g.h(d);
      if (g.periodic(d)) {
        std::array<int, 3> dup = {i, j, k};
        if (dup[d] == 0) {
          dup[d] = g.n(d);
          out[d](dup[0], dup[1], dup[2]) = out[d](i, j, k);
        }
      }
    });
  return out;
}

}  // namespace spoutdem::coupling
