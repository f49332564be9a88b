// The gas phase: volume-averaged Navier-Stokes (DESIGN.md §1.4, paper eq. 5-7) on the staggered
// grid, density constant or the isothermal ideal gas rho = p M / (R T) (p absolute):
//   d(eps_f rho)/dt + div(eps_f rho u) = 0
//   d(eps_f rho u)/dt + div(eps_f rho u u) = -eps_f grad p + div(eps_f sigma) - beta (u - v_p)
//                                            + eps_f rho g,
//   sigma = mu [grad u + grad u^T - (2/3) div(u) I]   (Newtonian; the paper's tau = -sigma).
// One flow step: explicit convection (van Leer TVD or first-order upwind, in the form that keeps a
// uniform stream exact) and stress, drag implicit on the diagonal, then an exact projection with
// the variable eps_f: div(eps_f rho eps_f/a grad p') - eps_f psi p'/dt = d(eps_f rho)/dt
// + div(eps_f rho u*), a = rho eps_f/dt + beta, psi = M/(R T) for the ideal gas (0 otherwise);
// the face density of the fluxes is that of the start of the step. Boundaries: floor inflow by
// region (spout slot u_sp, distributor u_bg; superficial velocities, optionally ramped), prescribed
// pressure at the top, walls no-slip or free-slip, or periodic. Units: SI (m, s, Pa, kg/m^3; beta
// in kg/(m^3 s)).
#pragma once

#include <array>
#include <optional>
#include <vector>

#include "spoutdem/config/job_config.hpp"
#include "spoutdem/core/vec3.hpp"
#include "spoutdem/gas/pressure_solver.hpp"
#include "spoutdem/grid/field.hpp"
#include "spoutdem/grid/staggered_grid.hpp"

namespace spoutdem::gas {

struct GasParams {
  config::DensityModel density_model = config::DensityModel::constant;
  double density_kg_m3 = 1.2;  ///< the constant density; the ideal gas's only for the start
  double viscosity_Pa_s = 1.8e-5;
  double outlet_pressure_Pa = 101325.0;
  double background_velocity_m_s = 0.0;  ///< superficial inflow through the distributor
  double spout_velocity_m_s = 0.0;       ///< superficial inflow through the spout slot
  double ramp_time_s = 0.0;              ///< inflow grows linearly from 0 over this time
  config::ConvectionScheme convection = config::ConvectionScheme::tvd;
  config::WallCondition walls = config::WallCondition::no_slip;
  double pressure_tolerance = 1e-8;
  int pressure_max_iterations = 500;
  Preconditioner preconditioner = Preconditioner::multigrid;
  double temperature_K = 293.15;        ///< isothermal ideal gas
  double molar_mass_kg_mol = 0.028964;  ///< air
  Vec3 gravity_m_s2 = Vec3(0.0, 0.0, -9.81);

  /// The gas section of a manifest.
  static GasParams from_config(const config::GasConfig& gas, const Vec3& gravity_m_s2);
};

/// The particle side of one flow step, all on this solver's grid: eps_f at cell centres at the
/// start (eps_old) and end (eps_new) of the step, the drag coefficient beta (kg/(m^3 s)) and the
/// particle velocity component (m/s) on each face family.
struct GasStepInput {
  const grid::Field& eps_old;
  const grid::Field& eps_new;
  const grid::FaceFields& beta;
  const grid::FaceFields& particle_velocity;
};

struct GasStepStats {
  PressureSolveStats pressure;
  double max_cfl = 0.0;  ///< max |u_d| dt / h_d over all faces after the step
  /// max over cells of |d(eps rho)/dt + div(eps rho u)| / rho_ref (1/s; rho_ref = density_kg_m3)
  double max_cell_imbalance_s = 0.0;
  double rms_cell_imbalance_s = 0.0;       ///< its root mean square
  double rms_predictor_imbalance_s = 0.0;  ///< the same before the projection
  double inflow_kg_s = 0.0;                ///< gas mass per second in through the floor
  double outflow_kg_s = 0.0;               ///< out through the top
  double storage_kg_s = 0.0;               ///< rate of change of the gas mass in the vessel
  double global_imbalance_kg_s = 0.0;      ///< storage + outflow - inflow
  double seconds = 0.0;                    ///< wall time of the whole step
};

/// The gas solver of one grid. Its whole state is velocity(0..2), pressure() and time(): a
/// solver given those continues bit for bit (what a checkpoint must store). The particle side
/// enters only through GasStepInput; a grid with one cell in x or y is a 2-D run.
class GasSolver {
 public:
  GasSolver(grid::StaggeredGrid grid, GasParams params);
  /// The gas phase of a manifest (which must have one).
  static GasSolver from_config(const config::JobConfig& job);

  /// Advances u and p by dt to time() + dt.
  GasStepStats step(double dt, const GasStepInput& in);

  /// Largest step with max CFL <= cfl and the explicit stress stable (for the adaptive step).
  double stable_dt(double cfl) const;

  const grid::StaggeredGrid& grid() const { return grid_; }
  const GasParams& params() const { return params_; }
  double time() const { return time_s_; }
  void set_time(double t) { time_s_ = t; }
  /// Face velocity component d (m/s); interior faces 0..n_d along d.
  grid::Field& velocity(int d) { return u_[d]; }
  const grid::Field& velocity(int d) const { return u_[d]; }
  /// All three face velocity families.
  const grid::FaceFields& velocities() const { return u_; }
  /// Cell-centre pressure (Pa); starts hydrostatic from the outlet pressure.
  grid::Field& pressure() { return p_; }
  const grid::Field& pressure() const { return p_; }
  /// Cell-centre gas density at the start of the last step (kg/m^3).
  const grid::Field& density() const { return rho_; }
  /// The last step's pressure correction p' (Pa, one value per cell, compact order). Not state:
  /// each solve starts from p' = 0 (the old pressure), so restoring it is harmless but unneeded.
  std::vector<double>& pressure_correction() { return x_; }
  const std::vector<double>& pressure_correction() const { return x_; }
  /// Per-cell continuity residual d(eps rho)/dt + div(eps rho u) of the last step (kg/(m^3 s)).
  const grid::Field& imbalance() const { return residual_; }
  /// Superficial inflow velocity through bottom face (i, j) at time t (m/s).
  double inflow_velocity(int i, int j, double t) const;

 private:
  void fill_cell_ghosts(grid::Field& f) const;
  void fill_pressure_ghosts(grid::Field& f, double outlet_value) const;
  void fill_velocity_ghosts(int d, grid::Field& f) const;
  void sync_periodic_faces(int d, grid::Field& f) const;
  void set_boundary_faces(double t, const grid::Field& eps);
  double face_eps(int d, const grid::Field& eps, std::size_t cell_right) const;
  void continuity_residual(double dt, const grid::FaceFields& u, const grid::Field& rho_new,
                           grid::Field& out) const;
  void build_links();

  grid::StaggeredGrid grid_;
  GasParams params_;
  std::array<bool, 3> collapsed_ = {false, false, false};  ///< one cell in x or y: a 2-D run
  bool outlet_ = true;                                     ///< z is not periodic
  double time_s_ = 0.0;

  grid::FaceFields u_, ustar_, coef_, mflux_;
  grid::Field p_, dp_, div_, residual_, eps_o_, eps_n_;
  grid::Field rho_, erho_o_, erho_n_;  ///< rho at the start of the step; eps rho at both levels
  bool ideal_ = false;
  double psi_ = 0.0;                                   ///< d rho / d p = M/(R T) of the ideal gas
  std::array<std::array<int, 2>, 3> unknown_range_{};  ///< unknown face indices along d
  struct LinkFace {
    int d;
    std::size_t face;
  };
  std::vector<LinkFace> link_faces_;
  std::vector<double> link_coeff_, diag_, rhs_, x_;
  std::optional<PressureSolver> pressure_solver_;
};

}  // namespace spoutdem::gas
