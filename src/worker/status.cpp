#include "status.hpp"

#include <limits>
#include <nlohmann/json.hpp>

#include "contact_report.hpp"
#include "records.hpp"
#include "spoutdem/core/logging.hpp"
#include "spoutdem/sim/simulation.hpp"
#include "spoutdem/worker/run_folder.hpp"

namespace spoutdem::worker::detail {
namespace fs = std::filesystem;

void write_status(const fs::path& dir, const sim::Simulation& sim, const RunProgress& p,
                  const std::string& state, const std::string& error) {
  const auto& s = sim.state();
  const double wall = p.wall_s;
  const double steps = static_cast<double>(s.step - p.steps_at_start);
  const double rate = wall > 0.0 ? steps / wall : 0.0;
  const double left = static_cast<double>(sim.total_steps() - s.step);
  nlohmann::json j = {
      {"job_id", p.job_id},
      {"state", state},
      {"time_s", s.time_s},
      {"end_time_s", p.end_time_s},
      {"step", s.step},
      {"total_steps", sim.total_steps()},
      {"progress", static_cast<double>(s.step) / static_cast<double>(sim.total_steps())},
      {"wall_s", wall},
      {"steps_per_s", rate},
      {"eta_s", rate > 0.0 ? left / rate : -1.0},
      {"last_checkpoint", p.last_checkpoint},
      {"updated_at", utc_now()},
      {"worker", p.worker},
      {"counters",
       {{"wall_collisions", s.wall_collisions},
        {"pair_collisions", s.pair_collisions},
        {"overlaps_detected", s.overlaps_detected},
        {"event_cap_hits", s.event_cap_hits}}},
  };
  if (!error.empty()) j["error"] = error;
  if (!p.origin.is_null()) j["started_from"] = p.origin;
  const sim::StepTimings& t = sim.timings();
  j["timing_s"] = {{"gas", t.gas_s},
                   {"spray", t.spray_s},
                   {"mapping", t.mapping_s},
                   {"collisions", t.collisions_s},
                   {"other", t.other_s}};
  {
    // The event engine's last flow step: how the collision time is spent (stale events and
    // structure events per pair collision tell whether the skin suits the bed).
    const collisions::StepStats& c = sim.last_step_stats();
    j["collisions"] = {{"search", sim.last_search()},
                       {"pair_events", c.pair_events},
                       {"wall_events", c.wall_events},
                       {"stale_events", c.stale_events},
                       {"structure_events", c.cell_events},
                       {"elastic_events", c.elastic_events},
                       {"max_particle_events", c.max_particle_events},
                       {"lanes", c.lanes},
                       {"border_events", c.border_events},
                       {"lanes_redone", c.lanes_redone},
                       {"seconds_per_event_one_lane", c.seconds_per_event_one_lane},
                       {"seconds_per_event_two_lanes", c.seconds_per_event_two_lanes},
                       {"timed_steps_one_lane", c.timed_steps_one_lane},
                       {"timed_steps_two_lanes", c.timed_steps_two_lanes}};
    j["contacts"] = detail::contacts_json(c);
  }
  if (const soft::SoftStats* st = sim.last_soft_stats()) {
    // The soft-sphere engine's last flow step.
    j["soft_sphere"] = {{"substeps", st->substeps},
                        {"substep_s", st->substep_s},
                        {"list_builds", st->list_builds},
                        {"pair_contacts", st->pair_contacts},
                        {"wall_contacts", st->wall_contacts},
                        {"max_overlap_fraction", st->max_overlap_fraction},
                        {"springs", sim.state().contacts.size()}};
  }
  if (const gas::GasStepStats* g = sim.last_gas_stats()) {
    j["gas"] = {{"pressure_iterations", g->pressure.iterations},
                {"pressure_residual", g->pressure.relative_residual},
                {"pressure_converged", g->pressure.converged},
                {"max_cfl", g->max_cfl},
                {"max_cell_imbalance_1_s", g->max_cell_imbalance_s},
                {"global_imbalance_kg_s", g->global_imbalance_kg_s},
                {"clipped_cells", sim.clipped_cells()},
                {"bed_pressure_drop_Pa", *bed_pressure_drop(sim)}};
  }
  if (const spray::SprayParams* sp = sim.spray_params()) {
    const SprayTotals tot = spray_totals(*sp, s);
    j["spray"] = {
        {"droplets_injected", tot.injected},      {"droplets_merged", tot.merged},
        {"droplets_airborne", s.droplets.size()}, {"droplets_lost_outlet", tot.lost_outlet},
        {"droplets_lost_wall", tot.lost_wall},    {"liquid_injected_kg", tot.injected_kg},
        {"liquid_merged_kg", tot.merged_kg},      {"growth_events", s.next_growth_event_id},
        {"growth_no_room", sim.growth_shrinks()}};
  }
  try {
    write_file_atomic(dir / "status.json", j.dump(2) + "\n");
  } catch (const RuntimeError& e) {
    log().warn("{}", e.what());  // status is advisory; the run goes on
  }
}

void log_progress(const sim::Simulation& sim, const RunProgress& p) {
  const auto& s = sim.state();
  const double wall = p.wall_s;
  const double rate = wall > 0.0 ? static_cast<double>(s.step - p.steps_at_start) / wall : 0.0;
  const double eta = rate > 0.0 ? static_cast<double>(sim.total_steps() - s.step) / rate
                                : std::numeric_limits<double>::quiet_NaN();
  log().info("{}: t = {:.4f} / {:.4f} s ({:.1f} %), step {}, wall {}, {:.0f} steps/s, ETA {}",
             p.job_id, s.time_s, p.end_time_s,
             100.0 * static_cast<double>(s.step) / static_cast<double>(sim.total_steps()), s.step,
             format_duration(wall), rate, format_duration(eta));
  if (const gas::GasStepStats* g = sim.last_gas_stats()) {
    const sim::StepTimings& t = sim.timings();
    const double total = t.gas_s + t.mapping_s + t.collisions_s + t.spray_s + t.other_s;
    const auto pct = [&](double x) { return total > 0.0 ? 100.0 * x / total : 0.0; };
    log().info(
        "{}: gas: {} pressure iterations (residual {:.1e}), max CFL {:.2f}, mass imbalance "
        "{:.2e} kg/s, {} clipped cells, bed pressure drop {:.1f} Pa; time: gas {:.0f} %, mapping "
        "{:.0f} %, collisions {:.0f} %, spray {:.0f} %, other {:.0f} %",
        p.job_id, g->pressure.iterations, g->pressure.relative_residual, g->max_cfl,
        g->global_imbalance_kg_s, sim.clipped_cells(), *bed_pressure_drop(sim), pct(t.gas_s),
        pct(t.mapping_s), pct(t.collisions_s), pct(t.spray_s), pct(t.other_s));
  }
  if (const spray::SprayParams* sp = sim.spray_params()) {
    const SprayTotals tot = spray_totals(*sp, s);
    log().info(
        "{}: spray: {} droplets injected ({:.3g} kg), {} merged ({:.3g} kg), {} airborne, lost {} "
        "at the outlet and {} on walls",
        p.job_id, tot.injected, tot.injected_kg, tot.merged, tot.merged_kg, s.droplets.size(),
        tot.lost_outlet, tot.lost_wall);
  }
}

}  // namespace spoutdem::worker::detail
