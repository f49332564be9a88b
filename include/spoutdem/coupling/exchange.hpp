// Gas–particle momentum exchange over one flow step (docs/model.md §6, docs/coupled-step.md), exact
// and stable for any particle response time τ_p = m / K (K = V_p β / ε_p,
// closures::particle_drag_coefficient).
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
//
// With the step's stencils (Mapper::stencils), prepare is one pass over the particles: for each
// it gathers ε_f and, per face family, u and ∂p/∂x_d (packed side by side per face beforehand,
// the gradient formed from the pressure in that packing), evaluates the drag, and spreads K'/V_cell
// and the momentum into per-face pairs (β V_cell, Σ w (K' v0 − m c a)), each family's node
// offsets and weights formed once for its gather and its spread; the pairs are then unpacked into
// β and v_p = momentum / β. The buffers have no ghosts and are kept (and left zeroed) between
// steps. With several threads each thread spreads into its own pairs and every face sums them in
// thread order. The sums, and so the bits, are those of spreading particle by particle in store
// order, face family by face family.
//
// The drag is evaluated at each particle's own state: ε_f and, where given, the gas density ρ_f
// (the ideal gas's ψ p per cell) gathered with the cell-centre weights of the mapping, otherwise
// the constant GasProperties::density_kg_m3. With the Beetstra closure the pass first maps the
// diameter moments Σ w d², Σ w d³ to the cells (Mapper::diameter_moments, the weights of ε_p) and
// gathers them with ε_f: y = d_p / ⟨d⟩, ⟨d⟩ = Σ w m3 / Σ w m2 the local Sauter mean (the other
// closures skip this and keep y = 1).
#pragma once

#include <array>
#include <utility>
#include <vector>

#include "spoutdem/closures/drag.hpp"
#include "spoutdem/coupling/mapping.hpp"

namespace spoutdem::coupling {

/// The gas as the drag closures see it (values from the manifest's /gas: sim/assemble.hpp).
struct GasProperties {
  double density_kg_m3{};
  double viscosity_Pa_s{};
  closures::DragModel drag{};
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
  /// a per particle. beta and particle_velocity are made when their shape is not the grid's, and
  /// their faces overwritten (the ghost layers are not written: 0 in fields made by the grid).
  /// rho_f: the gas density at cell centres (kg/m³, a cell field of this grid), gathered to each
  /// particle like ε_f; nullptr: the constant GasProperties::density_kg_m3.
  ExchangePlan prepare(const particles::ParticleStore& p, const grid::Field& eps_f,
                       const grid::FaceFields& u, const std::vector<Vec3>& accel, double dt,
                       grid::FaceFields& beta, grid::FaceFields& particle_velocity,
                       const grid::Field* rho_f = nullptr) const;

  /// After the gas solve: every particle's velocity relaxed exactly over the step against the
  /// new gas velocity u. Returns Σ_i J_i, the drag impulse the particles received (N s).
  Vec3 apply(particles::ParticleStore& p, const ExchangePlan& plan,
             const grid::FaceFields& u) const;

  /// The same with the step's stencils (Mapper::stencils) and the plan's buffers reused: one pass
  /// over the particles gathers ε_f and u, evaluates the drag and spreads β and the momentum of
  /// every face family.
  void prepare(const particles::ParticleStore& p, const StepStencils& st, const grid::Field& eps_f,
               const grid::FaceFields& u, const std::vector<Vec3>& accel, double dt,
               ExchangePlan& plan, grid::FaceFields& beta, grid::FaceFields& particle_velocity,
               const grid::Field* rho_f = nullptr) const;
  /// The coupled step's form: a = gravity − (V_p / m) ∇p, with ∇p the face pressure gradient
  /// of pressure (as pressure_gradient, formed while the gas velocity is packed for the pass) and
  /// gathered with the face weights in the same pass; plan.accel_m_s2 receives a.
  void prepare(const particles::ParticleStore& p, const StepStencils& st, const grid::Field& eps_f,
               const grid::FaceFields& u, const grid::Field& pressure, const Vec3& gravity,
               double dt, ExchangePlan& plan, grid::FaceFields& beta,
               grid::FaceFields& particle_velocity, const grid::Field* rho_f = nullptr) const;
  Vec3 apply(particles::ParticleStore& p, const StepStencils& st, const ExchangePlan& plan,
             const grid::FaceFields& u) const;

  /// After the gas solve: the pressure-gradient force made the exact counterpart of the gas's
  /// −ε_f ∇p. The gas applies −ε_f,face ∇p^{n+1} on each face with unknowns, ε_f,face the mean of
  /// its two cells; the solids' share (1 − ε_f,face) ∇p V_cell is, with ε_p = Σ_i V_i w_ic /
  /// V_cell, Σ_i V_i (w_iL + w_iR)/2 ∇p_f. So each particle gets −V_i G_i with
  /// G_i = Σ_c w_ic ḡ_c, ḡ_c half the sum of the face gradients ∂p^{n+1}/∂x_d on the two faces of
  /// cell c along d (0 on faces without an unknown: walls and inflow), w_ic its cell weights (those
  /// of ε_p): summed over the particles this is exactly what the gas gave the solids, wherever ε_f
  /// is not clipped. The outlet face (the top, with `outlet_pressure_Pa`; NaN: z is periodic or
  /// closed) is an unknown whose ε_f is its cell's (mirrored ghost): its gradient
  /// 2 (p_out − p_top)/h_z counts in full for the top cell. Next to a wall or the inflow the wall
  /// face has no gas momentum: a particle there feels half the wall-normal gradient of its cell,
  /// the other half of its cell's gas being in no control volume (the floor carries it).
  /// Each particle's velocity changes by Δt (−V_i G_i / m_i − a_p,i), a_p,i = plan a − gravity
  /// (the pressure part of the acceleration the step was prepared with, from ∇p^n). Returns
  /// Σ_i m_i (Δt a_p,i + Δv_i) = Σ_i −V_i G_i Δt to round-off, the pressure impulse the
  /// particles received in the whole step (N s).
  /// Floor faces open to gas below (an inlet channel under the floor: the gas solver's unknowns),
  /// one flag per bottom cell column i + n_x j; empty (the default): none. pressure_kick takes
  /// the gradient (p(i, j, 0) − p(i, j, −1)) / h_z on an open floor face, from the pressure's
  /// ghost below it (the caller holds the gas's pressure there), so that the particles still
  /// receive exactly what the gas gave the solids on that face.
  void set_open_floor(std::vector<char> columns) { open_floor_ = std::move(columns); }

  Vec3 pressure_kick(particles::ParticleStore& p, const StepStencils& st, const ExchangePlan& plan,
                     const grid::Field& pressure, const Vec3& gravity,
                     double outlet_pressure_Pa) const;
  /// Σ_f β_f (u_f − v_pf) V_cell Δt over the faces with unknowns: the drag impulse the gas gave.
  Vec3 gas_impulse(const grid::FaceFields& beta, const grid::FaceFields& particle_velocity,
                   const grid::FaceFields& u, double dt) const;

 private:
  void prepare_impl(const particles::ParticleStore& p, const StepStencils& st,
                    const grid::Field& eps_f, const grid::FaceFields& u,
                    const grid::Field* pressure, const Vec3& gravity,
                    const std::vector<Vec3>* accel, const grid::Field* rho_f, double dt,
                    ExchangePlan& plan, grid::FaceFields& beta,
                    grid::FaceFields& particle_velocity) const;

  /// (u, ∂p/∂x_d) of every face of family d side by side, without ghosts (∂p 0 without pressure).
  void pack(int d, const grid::Field& u, const grid::Field* pressure,
            std::vector<double>& out) const;

  const grid::StaggeredGrid& grid_;
  const Mapper& mapper_;
  // Per face family, the faces without ghosts: (u, ∂p/∂x_d) side by side for the gathers, and
  // the spread sums (β V_cell, momentum) side by side, in total and per thread.
  mutable std::array<std::vector<double>, 3> gathered_, sum_;
  mutable std::vector<std::array<std::vector<double>, 3>> partial_;
  mutable std::array<grid::Field, 3> cell_gradient_;  ///< ḡ of pressure_kick, per axis
  mutable bool sums_zero_ = true;  ///< sum_ and partial_ hold zeros (the unpacking leaves them so)
  mutable grid::Field m2_, m3_;    ///< Beetstra only: the diameter moments of the step
  std::vector<char> open_floor_;   ///< set_open_floor
  GasProperties gas_;
};

/// The pressure gradient component d on the faces of family d ((p_c − p_{c−1}) / h_d), for −V_p ∇p
/// gathered with the face weights. Faces without two cells around them get 0.
grid::FaceFields pressure_gradient(const grid::StaggeredGrid& grid, const grid::Field& p);

}  // namespace spoutdem::coupling
