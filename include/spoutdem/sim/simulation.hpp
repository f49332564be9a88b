// The coupled step (docs/coupled-step.md), owned here and only here. Today's scene is the particle
// phase in a closed or periodic vessel, with a gas phase two-way coupled where the scene has one:
// the kick at the start of each flow step (gravity; with gas also drag, exactly relaxed, and
// −V_p ∇p, after the gas step: sim/gas_coupling.hpp), then event-driven hard-sphere free flight
// (collisions::EventEngine: pair, wall and cell events in time order) to the end of the step;
// without pair collisions the O(N) exact wall flight. Gas, coupling and spray slot into step() in
// the order of docs/coupled-step.md: after the flight the spray (spray::Spray: inject, move,
// capture, merge) and the overlaps the grown particles create
// (collisions::EventEngine::set_diameters). Times in s.
#pragma once

#include <cstdint>
#include <memory>
#include <span>

#include "spoutdem/collisions/event_engine.hpp"
#include "spoutdem/config/job_config.hpp"
#include "spoutdem/gas/gas_solver.hpp"
#include "spoutdem/geometry/vessel.hpp"
#include "spoutdem/sim/sim_state.hpp"
#include "spoutdem/spray/spray.hpp"

namespace spoutdem::sim {

namespace detail {
class GasCoupling;
}

/// Wall time spent per part of the coupled step since the run (or resume) started (s).
struct StepTimings {
  double gas_s = 0.0;         ///< gas momentum + pressure solve
  double mapping_s = 0.0;     ///< particle–grid mapping, exchange set-up and relaxation
  double collisions_s = 0.0;  ///< event-driven free flight
  double spray_s = 0.0;       ///< droplet injection, motion, capture, mergers, growth overlaps
  double other_s = 0.0;       ///< the rest of step()
};

/// The gas's momentum exchange with the particles in one step, as the particles received it (N s):
/// the drag (exactly what the gas lost, coupling::Exchange) and the pressure-gradient force
/// Σ −V_p ∇p^{n+1} dt (coupling::Exchange::pressure_kick: the counterpart of the gas's
/// −ε_f ∇p^{n+1} on the solids, to round-off).
struct CouplingImpulses {
  Vec3 drag_N_s = Vec3::Zero();
  Vec3 pressure_N_s = Vec3::Zero();
};

/// Scene set-up errors that config cannot see (a capability a manifest asks for and this build
/// does not have) are InputErrors naming the pointer.
void check_supported(const config::JobConfig& job);

/// The state of a fresh run: particles inserted, every counter at zero.
SimState initial_state(const config::JobConfig& job);

class Simulation {
 public:
  Simulation(const config::JobConfig& job, SimState state);
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  /// Advances one flow step (the last one is shortened to land on run.end_time_s exactly).
  void step();
  bool finished() const;

  const SimState& state() const { return state_; }
  /// The state for the output cadence counters the worker advances (next_*_index); the physics
  /// fields are the simulation's to change.
  SimState& bookkeeping() { return state_; }
  const config::JobConfig& job() const { return job_; }
  /// Flow steps of the whole run: exact with a fixed step, an estimate from the last step with
  /// the adaptive one (/numerics/adaptive_dt).
  std::uint64_t total_steps() const;
  /// Simulated time at the end of step k (k * dt, the last step clipped to end_time_s).
  double time_of_step(std::uint64_t k) const;
  /// Collision statistics of the last step (zeros before the first, or without pair collisions
  /// except wall_events and cap_hits).
  const collisions::StepStats& last_step_stats() const { return last_stats_; }
  const StepTimings& timings() const { return timings_; }
  /// Gas diagnostics of the last step (pressure iterations and residual, CFL, mass balance);
  /// null in a scene without gas.
  const gas::GasStepStats* last_gas_stats() const;
  /// The gas solver: its grid, face velocities and cell pressure at the end of the last step (at
  /// time state().time_s); null in a scene without gas.
  const gas::GasSolver* gas_solver() const;
  /// eps_f at the cell centres as the last gas step used it (its end-of-step field, mapped from
  /// the particles at the start of that step; the checkpoint's /gas/eps_f_prev); null without gas.
  const grid::Field* gas_void_fraction() const;
  /// The exchange's impulses on the particles in the last step; null without gas.
  const CouplingImpulses* last_coupling_impulses() const;
  /// Turns the gas solver's per-step momentum budget on (gas::GasStepStats::momentum; a
  /// diagnostic costing ~10 % of a gas step). No effect without gas.
  void set_gas_momentum_budget(bool on);
  /// Cells whose ε_f was clipped at /gas/min_void_fraction in the last mapping.
  std::int64_t clipped_cells() const;
  /// The growth events of the last step (event ids assigned from next_growth_event_id), in the
  /// order they happened; empty without spray.
  const std::vector<growth::GrowthEvent>& last_growth_events() const { return events_; }
  /// The spray's counters of the last step; null without spray.
  const spray::SprayStepStats* last_spray_stats() const { return spray_ ? &last_spray_ : nullptr; }
  /// The spray's parameters (nozzles with droplet mass); null without spray.
  const spray::SprayParams* spray_params() const { return spray_ ? &spray_->params() : nullptr; }
  /// Growth overlaps that had no room and capped a diameter (collisions::GrowthResult::shrunk).
  std::uint64_t growth_shrinks() const { return growth_shrinks_; }
  /// Growth between steps: sets particle i's diameter and mass, resolving any contact it creates
  /// (collisions::EventEngine::set_diameter); the next step re-predicts every event.
  collisions::GrowthResult set_diameter(std::size_t i, double diameter_m, double mass_kg);

 private:
  // The stages of step() (docs/coupled-step.md).
  /// Stage 1: the gas step and the particles' kick (or gravity alone without gas).
  void kick(double dt);
  /// Stage 2: the particles' event-driven flight over [t0, t0 + dt] into last_stats_.
  void fly(double t0, double dt);
  /// The flight's counters into the state, and the log lines of overlaps and cap hits.
  void report_collisions(double t1);
  /// Stage 4: throws RuntimeError naming the first particle whose state is not finite.
  void check_finite(double t1) const;

  const config::JobConfig& job_;
  geometry::Vessel vessel_;
  SimState state_;
  std::uint64_t total_steps_ = 0;
  bool adaptive_ =
      false;  ///< flow step min(flow_dt_s, gas CFL/viscous limit), a function of the state
  double last_dt_ = 0.0;
  std::unique_ptr<collisions::EventEngine> engine_;  ///< null without pair collisions
  std::unique_ptr<detail::GasCoupling> gas_;         ///< null without a gas phase
  std::unique_ptr<spray::Spray> spray_;              ///< null without a spray
  spray::SprayStepStats last_spray_;
  std::vector<growth::GrowthEvent> events_;
  std::vector<std::uint8_t> grown_;  ///< scratch: particles grown in this step
  std::uint64_t growth_shrinks_ = 0;
  void spray_step(double t0, double dt);
  std::vector<collisions::GrowthResult> grow(std::span<const collisions::DiameterChange> changes);
  StepTimings timings_;
  collisions::StepStats last_stats_;
  std::uint64_t cap_reports_logged_ = 0;
};

}  // namespace spoutdem::sim
