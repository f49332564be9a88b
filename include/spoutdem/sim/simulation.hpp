// The coupled step (DESIGN.md §2), owned here and only here. Today's scene is the particle phase
// in a closed vessel: an external kick (gravity) at the start of each flow step, then free flight
// with exact wall events to the end of the step. Gas, coupling and spray slot into step() in the
// order of §2 as they arrive. Times in s.
#pragma once

#include <cstdint>

#include "spoutdem/config/job_config.hpp"
#include "spoutdem/geometry/vessel.hpp"
#include "spoutdem/sim/sim_state.hpp"

namespace spoutdem::sim {

/// Scene set-up errors that config cannot see (a capability a manifest asks for and this build
/// does not have) are InputErrors naming the pointer.
void check_supported(const config::JobConfig& job);

/// The state of a fresh run: particles inserted, every counter at zero.
SimState initial_state(const config::JobConfig& job);

class Simulation {
 public:
  Simulation(const config::JobConfig& job, SimState state);

  /// Advances one flow step (the last one is shortened to land on run.end_time_s exactly).
  void step();
  bool finished() const { return state_.step >= total_steps_; }

  const SimState& state() const { return state_; }
  /// The state for the output cadence counters the worker advances (next_*_index); the physics
  /// fields are the simulation's to change.
  SimState& bookkeeping() { return state_; }
  const config::JobConfig& job() const { return job_; }
  std::uint64_t total_steps() const { return total_steps_; }
  /// Simulated time at the end of step k (k * dt, the last step clipped to end_time_s).
  double time_of_step(std::uint64_t k) const;

 private:
  const config::JobConfig& job_;
  geometry::Vessel vessel_;
  SimState state_;
  std::uint64_t total_steps_ = 0;
};

}  // namespace spoutdem::sim
