// Private to sim: the gas phase of a scene and its two-way coupling with the particles for one flow
// step (docs/coupled-step.md, stage 1): map the particles to ε_f, build the exact implicit exchange
// (coupling::Exchange; with the ideal gas the drag sees the local density ψ p of the step's start,
// the density the gas step uses), solve the gas, relax every particle's velocity exactly against
// the new gas velocity (the kick: drag, −V_p ∇p^n and gravity together), then replace the pressure
// force by −V_p ∇p^{n+1} gathered with the weights of ε_p (Exchange::pressure_kick), so that it is
// exactly what the gas's −ε_f ∇p^{n+1} gave the solids. The gas state lives in the solver and is
// mirrored into SimState's grid arrays after every step, so a checkpoint at any step boundary holds
// it and a resume restores it bit for bit.
//
// With an inlet channel (/gas/inlet_channel_length_m) the solver's grid extends below the floor;
// the particles are mapped and exchange momentum on the grid above the floor (the vessel's grid,
// bed_grid_), whose fields are copied layer by layer into the solver's (eps_f = 1, no drag in the
// channel) and back (the gas velocity and pressure above the floor, with the channel's top layer
// as the pressure's ghost below the open floor: Exchange::set_open_floor). Without a channel the
// two grids are one and nothing is copied.
#pragma once

#include <cstdint>
#include <string>

#include "spoutdem/config/job_config.hpp"
#include "spoutdem/coupling/exchange.hpp"
#include "spoutdem/coupling/mapping.hpp"
#include "spoutdem/gas/gas_solver.hpp"
#include "spoutdem/sim/sim_state.hpp"
#include "spoutdem/sim/simulation.hpp"
#include "spoutdem/spray/spray.hpp"

namespace spoutdem::sim::detail {

/// The gas velocity at a droplet, interpolated with the coupling's kernel; the bound is the
/// largest |u_k| of each face family (the interpolation is a convex combination of face values).
class GasVelocity final : public spray::VelocityField {
 public:
  GasVelocity(const coupling::Mapper& mapper, const grid::FaceFields& u);
  Vec3 at(const Vec3& x, double diameter_m) const override {
    return mapper_.velocity(u_, x, diameter_m);
  }
  Vec3 bound() const override { return bound_; }

 private:
  const coupling::Mapper& mapper_;
  const grid::FaceFields& u_;
  Vec3 bound_ = Vec3::Zero();
};

class GasCoupling {
 public:
  /// A fresh run (state without gas arrays): gas at rest with a hydrostatic pressure, ε_f from
  /// the inserted particles. A resumed run: the gas state from the arrays (checked against the
  /// grid).
  GasCoupling(const config::JobConfig& job, SimState& state);

  /// The kick of one flow step: velocities of state.particles updated; timings accumulated.
  void kick(SimState& state, double dt, StepTimings& timings);

  const gas::GasStepStats& last_gas() const { return last_; }
  /// What the exchange gave the particles in the last step (N s): drag, and −V_p ∇p^{n+1} dt.
  const CouplingImpulses& last_impulses() const { return impulses_; }
  void set_momentum_budget(bool on) {
    solver_.set_momentum_budget(on);
    budget_ = on;
  }
  std::int64_t clipped_cells() const { return clipped_; }
  const gas::GasSolver& solver() const { return solver_; }
  /// The grid above the floor and the gas there at the end of the last step (the solver's own
  /// grid and fields without an inlet channel).
  const grid::StaggeredGrid& bed_grid() const { return bed_grid_; }
  const grid::FaceFields& bed_velocities() const {
    return channel_ > 0 ? u_bed_ : solver_.velocities();
  }
  const grid::Field& bed_pressure() const { return channel_ > 0 ? p_bed_ : solver_.pressure(); }
  /// eps_f of the last gas step's end (state.gas_eps_f_prev); before the first step, the mapped
  /// initial particles.
  const grid::Field& void_fraction() const { return eps_prev_; }
  /// The gas velocity of the last step for the spray.
  GasVelocity velocity_field() const { return GasVelocity(mapper_, bed_velocities()); }

 private:
  void save(SimState& state) const;
  /// The first non-finite interior value of the gas solution (pressure, then u_x, u_y, u_z):
  /// what, the cell or face and its position; "" if every value is finite.
  std::string first_non_finite() const;
  /// The GuardError message of a diverged gas step, with `where` from first_non_finite.
  std::string diverged(const SimState& state, double dt, const std::string& where) const;
  void map_void_fraction(const SimState& state, grid::Field& eps_f);

  /// With a channel: the step's particle fields into the solver's grid (the layers above the
  /// floor), and the solver's velocity and pressure out of it (u_bed_, p_bed_).
  void to_solver_grid();
  void from_solver_grid();

  const config::JobConfig& job_;
  gas::GasSolver solver_;
  grid::StaggeredGrid bed_grid_;  ///< above the floor: the mapping's and the exchange's
  int channel_ = 0;               ///< the solver grid's layers below the floor
  coupling::Mapper mapper_;
  coupling::Exchange exchange_;
  grid::Field eps_prev_, eps_new_, eps_p_;
  grid::Field rho_;  ///< the ideal gas's density for the drag (unused at constant density)
  grid::FaceFields beta_, vp_;
  // With a channel: the solver's inputs on its grid, and its outputs above the floor.
  grid::Field eps_prev_x_, eps_new_x_, rho_x_;
  grid::FaceFields beta_x_, vp_x_, u_bed_;
  grid::Field p_bed_;
  // The step's buffers, kept between steps (no per-step allocation of particle-sized vectors).
  coupling::StepStencils stencils_;
  coupling::ExchangePlan plan_;
  gas::GasStepStats last_;
  CouplingImpulses impulses_;
  bool budget_ = false;
  std::int64_t clipped_ = 0;
};

}  // namespace spoutdem::sim::detail
