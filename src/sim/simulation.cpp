#include "spoutdem/sim/simulation.hpp"

#include <cmath>

#include "spoutdem/collisions/wall_flight.hpp"
#include "spoutdem/core/error.hpp"
#include "spoutdem/particles/insertion.hpp"

namespace spoutdem::sim {

void check_supported(const config::JobConfig& job) {
  // Capabilities that later issues bring (pair collisions #3, gas #4/#5, spray #6). A manifest
  // that asks for them is refused up front rather than run without them.
  if (job.collisions.particle_particle)
    throw InputError("/collisions/particle_particle", "true",
                     "particle-particle collisions are not available in this build yet; set false");
  if (job.gas)
    throw InputError("/gas", "{...}", "the gas phase is not available in this build yet");
  if (job.spray) throw InputError("/spray", "{...}", "spray is not available in this build yet");
  for (int k = 0; k < 3; ++k)
    if (job.vessel.periodic[k])
      throw InputError("/vessel/periodic", "true",
                       "periodic boundaries are not available in this build yet");
}

SimState initial_state(const config::JobConfig& job) {
  SimState s;
  s.particles = particles::insert_particles(job);
  return s;
}

Simulation::Simulation(const config::JobConfig& job, SimState state)
    : job_(job), vessel_(geometry::Vessel::from_config(job.vessel)), state_(std::move(state)) {
  // Steps needed to reach end_time; the relative slack keeps end_time/dt = integer from adding a
  // sliver step through round-off.
  const double n = job_.run.end_time_s / job_.numerics.flow_dt_s;
  total_steps_ = static_cast<std::uint64_t>(std::ceil(n * (1.0 - 1e-12)));
  if (total_steps_ == 0) total_steps_ = 1;
}

double Simulation::time_of_step(std::uint64_t k) const {
  if (k >= total_steps_) return job_.run.end_time_s;
  return static_cast<double>(k) * job_.numerics.flow_dt_s;
}

void Simulation::step() {
  SPOUTDEM_ASSERT(!finished(), "step() after the end");
  const double t0 = state_.time_s;
  const double t1 = time_of_step(state_.step + 1);
  const double dt = t1 - t0;
  auto& p = state_.particles;

  // 1. gas: none yet.  2. particles: external kick, then event-driven free flight.
  const Vec3 dv = dt * job_.gravity_m_s2;
  for (auto& v : p.velocity) v += dv;
  const collisions::WallFlightParams params{
      .wall = job_.collisions.wall,
      .tc_s = job_.collisions.tc_s,
      .max_events_per_particle = job_.collisions.max_events_per_particle_per_step};
  const auto c = collisions::advance_with_walls(p, vessel_, params, t0, dt);
  state_.wall_collisions += c.wall_events;
  if (c.cap_hits > 0) ++state_.event_cap_hits;
  // 3. spray, 4. coupling: none yet.

  state_.step += 1;
  state_.time_s = t1;
}

}  // namespace spoutdem::sim
