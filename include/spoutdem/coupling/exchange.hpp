// Gas–particle momentum exchange over one flow step (DESIGN.md §1.5, §2), exact and stable for
// any particle response time τ_p = m / K (K = V_p β / ε_p, closures::particle_drag_coefficient).
//
// On the particle side, with the gas velocity u at the particle (the end-of-step field, gathered
// with the mapping kernel) and the other accelerations a (gravity, −V_p ∇p / m) held over the
// step, dv/dt = (u − v)/τ + a is integrated exactly:
//     v(Δt) = v∞ + (v0 − v∞) E,   v∞ = u + a τ,   E = exp(−Δt/τ),
// so a particle far stiffer than the step (τ/Δt → 0) lands on its slip velocity without
// oscillation. Its drag impulse J = m Δv − m a Δt = Δt K' (u − v0) + m a (τ (1 − E) − Δt) with
// K' = m (1 − E) / Δt is linear in u. On the gas side the implicit drag term β (u − v_p) of every
// face uses
//     β_f V_cell = Σ_i K'_i w_if,    β_f v_pf V_cell = Σ_i w_if [K'_i v0_i − m_i a_i (τ_i (1 − E_i)
//     − Δt)/Δt],
// (w_if the kernel weights of particle i on face f), so the momentum the gas loses in the step,
// Σ_f β_f (u_f − v_pf) V_cell Δt, equals Σ_i J_i to round-off for whatever u the gas solve
// produces. Units SI.
#pragma once

#include <vector>

#include "spoutdem/config/job_config.hpp"
#include "spoutdem/coupling/mapping.hpp"

namespace spoutdem::coupling {

struct GasProperties {
  double density_kg_m3 = 1.2;
  double viscosity_Pa_s = 1.8e-5;
  config::DragModel drag = config::DragModel::koch_hill;
};

/// What one step's exchange computed before the gas solve, per particle (store order).
struct ExchangePlan {
  std::vector<double> tau_s;        ///< response time m / K (s); +inf without drag
  std::vector<double> one_minus_e;  ///< 1 − exp(−Δt/τ)
  std::vector<Vec3> accel_m_s2;     ///< a held over the step
  double dt_s = 0.0;
};

class Exchange {
 public:
  Exchange(const grid::StaggeredGrid& grid, const Mapper& mapper, GasProperties gas);

  /// Before the gas solve: the drag coefficient of every particle from ε_f (cell centres) and
  /// the slip against u (the start-of-step gas velocity), and the face fields β and v_p that make
  /// the gas side's implicit drag the exact counterpart of the particles' impulses. accel holds
  /// a per particle. beta and particle_velocity are overwritten.
  ExchangePlan prepare(const particles::ParticleStore& p, const grid::Field& eps_f,
                       const grid::FaceFields& u, const std::vector<Vec3>& accel, double dt,
                       grid::FaceFields& beta, grid::FaceFields& particle_velocity) const;

  /// After the gas solve: every particle's velocity relaxed exactly over the step against the
  /// new gas velocity u. Returns Σ_i J_i, the drag impulse the particles received (N s).
  Vec3 apply(particles::ParticleStore& p, const ExchangePlan& plan,
             const grid::FaceFields& u) const;

  /// The same two with the particles' stencils precomputed (Mapper::stencils), for the step.
  ExchangePlan prepare(const particles::ParticleStore& p, const std::vector<ParticleStencils>& st,
                       const grid::Field& eps_f, const grid::FaceFields& u,
                       const std::vector<Vec3>& accel, double dt, grid::FaceFields& beta,
                       grid::FaceFields& particle_velocity) const;
  Vec3 apply(particles::ParticleStore& p, const std::vector<ParticleStencils>& st,
             const ExchangePlan& plan, const grid::FaceFields& u) const;

  /// Σ_f β_f (u_f − v_pf) V_cell Δt over the faces with unknowns: the drag impulse the gas gave.
  Vec3 gas_impulse(const grid::FaceFields& beta, const grid::FaceFields& particle_velocity,
                   const grid::FaceFields& u, double dt) const;

 private:
  const grid::StaggeredGrid& grid_;
  const Mapper& mapper_;
  mutable std::vector<grid::FaceFields> partial_beta_, partial_momentum_;  ///< per thread
  GasProperties gas_;
};

/// The pressure gradient component d on the faces of family d ((p_c − p_{c−1}) / h_d), for −V_p ∇p
/// gathered with the face weights. Faces without two cells around them get 0.
grid::FaceFields pressure_gradient(const grid::StaggeredGrid& grid, const grid::Field& p);

}  // namespace spoutdem::coupling
