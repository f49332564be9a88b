#include "spoutdem/worker/job_runner.hpp"

#include <unistd.h>

#include <spdlog/fmt/fmt.h>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <thread>

#include "contact_report.hpp"
#include "spoutdem/catalog/catalog.hpp"
#include "spoutdem/checkpoint/checkpoint.hpp"
#include "spoutdem/core/hash.hpp"
#include "spoutdem/core/logging.hpp"
#include "spoutdem/diagnostics/bed_pressure.hpp"
#include "spoutdem/diagnostics/psd.hpp"
#include "spoutdem/output/gas_snapshot.hpp"
#include "spoutdem/output/snapshot.hpp"
#include "spoutdem/sim/simulation.hpp"
#include "spoutdem/worker/run_folder.hpp"
#include "spoutdem/worker/signals.hpp"
#include "step_log.hpp"

namespace spoutdem::worker {
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

struct SprayTotals {
  std::uint64_t injected = 0, merged = 0, lost_outlet = 0, lost_wall = 0;
  double injected_kg = 0.0, merged_kg = 0.0;
};

/// The spray's counters summed over the nozzles.
SprayTotals spray_totals(const spray::SprayParams& sp, const sim::SimState& s) {
  SprayTotals t;
  for (std::size_t k = 0; k < sp.nozzles.size(); ++k) {
    t.injected += s.nozzles.injected[k];
    t.merged += s.nozzles.merged[k];
    t.lost_outlet += s.nozzles.lost_outlet[k];
    t.lost_wall += s.nozzles.lost_wall[k];
    t.injected_kg += static_cast<double>(s.nozzles.injected[k]) * sp.nozzles[k].droplet_mass_kg;
    t.merged_kg += static_cast<double>(s.nozzles.merged[k]) * sp.nozzles[k].droplet_mass_kg;
  }
  return t;
}

/// The bed pressure drop of the simulation's current gas pressure (diagnostics/bed_pressure.hpp);
/// none without gas.
std::optional<double> bed_pressure_drop(const sim::Simulation& sim) {
  const gas::GasSolver* g = sim.gas_solver();
  if (g == nullptr) return std::nullopt;
  // The bottom layer above the floor (an inlet channel below it is not the bed's).
  return diagnostics::bed_pressure_drop_Pa(sim.gas_above_floor()->pressure,
                                           g->params().outlet_pressure_Pa);
}

/// The debugging fault of SPOUTDEM_DEBUG_INJECT_FAULT ("nan@STEP" or "overlap@STEP": in flow
/// step STEP, counted from the run's start; sim::Fault), or none if the variable is unset. Any
/// other value is an InputError: a typo must not run a job normally (nor fault it unnoticed).
std::pair<sim::Fault, std::uint64_t> debug_fault_from_environment() {
  constexpr const char* kVar = "SPOUTDEM_DEBUG_INJECT_FAULT";
  const char* v = std::getenv(kVar);
  if (v == nullptr) return {sim::Fault::none, 0};
  const std::string text = v;
  const std::size_t at = text.find('@');
  const std::string kind = text.substr(0, at);
  const std::string digits = at == std::string::npos ? "" : text.substr(at + 1);
  const bool number = !digits.empty() && digits.size() <= 18 &&
                      digits.find_first_not_of("0123456789") == std::string::npos;
  const std::uint64_t step = number ? std::stoull(digits) : 0;
  if ((kind != "nan" && kind != "overlap") || step == 0)
    throw InputError(kVar, text,
                     "expected nan@STEP or overlap@STEP with STEP >= 1 (a debugging fault "
                     "injected in that flow step; unset the variable to run normally)");
  return {kind == "nan" ? sim::Fault::non_finite : sim::Fault::overlap, step};
}

/// The catalogue row of a merger's growth event (particle_index is not catalogued).
catalog::GrowthEventRow growth_event_row(const growth::GrowthEvent& e) {
  return {.event_id = e.event_id,
          .time_s = e.time_s,
          .particle_id = e.particle_id,
          .droplet_mass_kg = e.droplet_mass_kg,
          .diameter_before_m = e.diameter_before_m,
          .diameter_after_m = e.diameter_after_m,
          .x_m = e.position_m.x(),
          .y_m = e.position_m.y(),
          .z_m = e.position_m.z(),
          .vx_m_s = e.velocity_m_s.x(),
          .vy_m_s = e.velocity_m_s.y(),
          .vz_m_s = e.velocity_m_s.z(),
          .nozzle = e.nozzle,
          .droplet_id = e.droplet_id};
}

/// The catalogue's particles rows of a run that starts with the particles p.
std::vector<catalog::ParticleRow> particle_rows(const particles::ParticleStore& p) {
  std::vector<catalog::ParticleRow> rows(p.size());
  for (std::size_t i = 0; i < rows.size(); ++i)
    rows[i] = {
        .particle_id = p.id[i], .initial_diameter_m = p.diameter[i], .initial_mass_kg = p.mass[i]};
  return rows;
}

/// The manifest values a branch must share with the run it starts from: they shape the state (the
/// vessel, the particles as inserted, the gas grid, the spray's nozzle count) or fix its clock
/// (step k ends at k * flow_dt_s). Everything else may change.
const char* const kBranchInvariants[] = {"/vessel", "/particles", "/gas/grid",
                                         "/numerics/flow_dt_s", "/numerics/adaptive_dt"};

/// Reads `from` (a checkpoint of any run, fully verified) as the start of the run of `m`, after
/// checking that `m` may continue it: InputError naming the first manifest value that differs
/// where it must not, or an end time not after the checkpoint's. Returns the state and fills
/// `origin` (the provenance written to origin.json). With `expected_sha256` (the checkpoint named
/// by an origin.json), a file whose SHA-256 differs is refused too.
sim::SimState branch_state(const config::ParsedManifest& m, const fs::path& from,
                           nlohmann::json& origin, const std::string& expected_sha256 = {}) {
  const std::string where = "--from " + from.string();
  if (!fs::is_regular_file(from)) throw InputError(where, "", "no such checkpoint file");
  checkpoint::CheckpointInfo info;
  sim::SimState s;
  try {
    s = checkpoint::read_checkpoint(from, "", &info);
  } catch (const checkpoint::CorruptCheckpoint& e) {
    throw InputError(where, "", e.what());  // the file given is bad input, not a failed run
  }
  const auto parent = nlohmann::json::parse(info.manifest_json);
  const auto child = nlohmann::json::parse(m.resolved_json);
  const auto at = [](const nlohmann::json& j, const char* ptr) {
    const nlohmann::json::json_pointer p(ptr);
    return j.contains(p) ? j.at(p) : nlohmann::json();
  };
  for (const char* ptr : kBranchInvariants)
    if (at(parent, ptr) != at(child, ptr))
      throw InputError(where, ptr,
                       "differs from the checkpoint's run (" + at(parent, ptr).dump() + " there, " +
                           at(child, ptr).dump() +
                           " here); a run started from a checkpoint keeps the vessel, the "
                           "particles, the gas grid and the flow step of the run that wrote it");
  if (parent.contains("gas") != child.contains("gas"))
    throw InputError(
        where, "/gas",
        std::string("the checkpoint's run ") + (parent.contains("gas") ? "has" : "has no") +
            " gas phase, this manifest " + (child.contains("gas") ? "has" : "has none"));
  const auto nozzles = [&](const nlohmann::json& j) {
    return j.contains("spray") ? j["spray"]["nozzles"].size() : std::size_t{0};
  };
  if (nozzles(parent) != nozzles(child))
    throw InputError(where, "/spray/nozzles",
                     "the checkpoint holds the bookkeeping of " + std::to_string(nozzles(parent)) +
                         " nozzles, this manifest has " + std::to_string(nozzles(child)));
  if (!(m.config.run.end_time_s > s.time_s))
    throw InputError(where, "/run/end_time_s",
                     fmt::format("{} s is not after the checkpoint's time, {} s",
                                 m.config.run.end_time_s, s.time_s));
  Sha256 h;
  {
    std::ifstream in(from, std::ios::binary);
    std::vector<char> buf(1 << 20);
    while (in.read(buf.data(), static_cast<std::streamsize>(buf.size())) || in.gcount() > 0)
      h.update(buf.data(), static_cast<std::size_t>(in.gcount()));
  }
  const std::string sha = h.hex();
  if (!expected_sha256.empty() && sha != expected_sha256)
    throw InputError(where, "",
                     "has changed since the job was set to start from it (SHA-256 " + sha +
                         ", origin.json records " + expected_sha256 + ")");
  origin = {{"checkpoint", fs::absolute(from).lexically_normal().string()},
            {"checkpoint_sha256", sha},
            {"job_id", parent.value("id", std::string())},
            {"manifest_sha256", info.manifest_sha256},
            {"time_s", s.time_s},
            {"step", s.step}};
  return s;
}

/// Everything one run of one job needs; execute() is the loop between the flow steps
/// (docs/coupled-step.md, "Between steps").
class Run {
 public:
  Run(const config::ParsedManifest& m, const RunOptions& opt, fs::path dir)
      : m_(m),
        job_(m.config),
        opt_(opt),
        dir_(std::move(dir)),
        catalog_(catalog::Catalog::default_path(opt.root)),
        fault_(debug_fault_from_environment()) {}

  Outcome execute();

 private:
  void start_or_resume();
  void record_due_outputs();
  void commit_and_checkpoint();
  [[noreturn]] void stop_after_failed_step(const std::string& what);
  void report_progress(bool force);
  void write_status(const std::string& state, const std::string& error = {});

  const config::ParsedManifest& m_;
  const config::JobConfig& job_;
  const RunOptions& opt_;
  fs::path dir_;
  catalog::Catalog catalog_;
  std::unique_ptr<sim::Simulation> sim_;
  std::vector<catalog::GrowthEventRow> pending_events_;
  std::vector<catalog::PsdSampleRow> pending_samples_;
  std::vector<catalog::LiquidBalanceRow> pending_liquid_;
  std::vector<catalog::ContactSampleRow> pending_contacts_;
  std::uint64_t last_checkpoint_step_ = UINT64_MAX;
  Clock::time_point wall0_ = Clock::now();
  Clock::time_point last_wall_checkpoint_ = Clock::now();
  Clock::time_point last_progress_ = Clock::now();
  std::uint64_t steps_at_start_ = 0;
  std::string last_checkpoint_;
  std::pair<sim::Fault, std::uint64_t> fault_;  ///< SPOUTDEM_DEBUG_INJECT_FAULT
  nlohmann::json origin_;     ///< origin.json of a run started from another's checkpoint, or null
  detail::StepLog step_log_;  ///< the warnings of each step's report
};

void Run::start_or_resume() {
  const fs::path ckpt_dir = dir_ / "checkpoints";
  fs::create_directories(ckpt_dir);
  auto loaded = checkpoint::load_newest_valid(ckpt_dir, m_.sha256);
  // A run started from another run's checkpoint records where it came from in origin.json; a
  // process killed before the branch point's own checkpoint was written starts from it again.
  const fs::path origin_file = dir_ / "origin.json";
  fs::path from = opt_.start_from;
  std::string from_sha;  // set where `from` is origin.json's checkpoint
  if (fs::exists(origin_file)) {
    origin_ = nlohmann::json::parse(read_text_file(origin_file), nullptr, false);
    if (origin_.is_discarded() || !origin_.contains("checkpoint")) {
      log().warn("{}: {} is unreadable; ignored", job_.id, origin_file.string());
      origin_ = nlohmann::json();
    } else if (from.empty() && !loaded) {
      from = origin_["checkpoint"].get<std::string>();
      from_sha = origin_.value("checkpoint_sha256", std::string());
    }
  }
  if (loaded && !opt_.start_from.empty())
    log().info(
        "{}: the run folder holds checkpoints of this manifest; resuming (--from {} is used "
        "only by a run folder without one)",
        job_.id, opt_.start_from.string());
  if (loaded) {
    const auto& s = loaded->state;
    const std::uint64_t removed =
        catalog_.rollback_to(job_.id, s.next_growth_event_id, s.next_psd_sample_index);
    log().info(
        "{}: resuming from {} (t = {:.6g} s, step {}); {} catalogue rows past it rolled back",
        job_.id, loaded->info.path.filename().string(), s.time_s, s.step, removed);
    last_checkpoint_step_ = s.step;
    last_checkpoint_ = loaded->info.path.filename().string();
    sim_ = std::make_unique<sim::Simulation>(job_, std::move(loaded->state));
  } else if (!from.empty()) {
    nlohmann::json origin;
    sim::SimState s = branch_state(m_, from, origin, from_sha);
    catalog_.begin_fresh_run(job_.id, particle_rows(s.particles));
    write_file_atomic(dir_ / "origin.json", origin.dump(2) + "\n");
    log().info("{}: starting from {} (job {}, t = {:.6g} s, step {}) with {} particles", job_.id,
               from.string(), origin["job_id"].get<std::string>(), s.time_s, s.step,
               s.particles.size());
    origin_ = std::move(origin);
    sim_ = std::make_unique<sim::Simulation>(job_, std::move(s));
    // The branch point becomes this run's first checkpoint (under this manifest), so a kill from
    // here on resumes from the run folder alone, without the other run's file.
    commit_and_checkpoint();
  } else {
    if (fs::exists(origin_file)) fs::remove(origin_file);
    origin_ = nlohmann::json();
    sim::SimState s = sim::initial_state(job_);
    catalog_.begin_fresh_run(job_.id, particle_rows(s.particles));
    log().info("{}: fresh start with {} particles", job_.id, s.particles.size());
    sim_ = std::make_unique<sim::Simulation>(job_, std::move(s));
    record_due_outputs();  // the t = 0 samples and snapshot
  }
  steps_at_start_ = sim_->state().step;
  if (const auto [fault, step] = fault_; fault != sim::Fault::none) {
    sim_->inject_fault(fault, step);
    log().warn(
        "{}: SPOUTDEM_DEBUG_INJECT_FAULT: a debugging fault ({}) will be injected in step {}",
        job_.id, fault == sim::Fault::non_finite ? "a NaN velocity" : "an overlap", step);
  }
}

// Simulated-time cadences: output k is due at the end of the first step with t >= k * interval
// (less a sliver of the step so that t = k * interval computed with round-off still counts).
void Run::record_due_outputs() {
  const sim::SimState& s = sim_->state();
  const sim::OutputCursor cur = sim_->output_cursor();
  const double slack = 1e-6 * job_.numerics.flow_dt_s;
  const auto& out = job_.output;
  if (out.psd_sample_interval_s > 0.0) {
    while (static_cast<double>(cur.next_psd_sample_index) * out.psd_sample_interval_s <=
           s.time_s + slack) {
      const auto st = diagnostics::psd_stats(s.particles);
      pending_samples_.push_back({.sample_index = cur.next_psd_sample_index,
                                  .time_s = s.time_s,
                                  .particle_count = st.count,
                                  .mean_diameter_m = st.mean_m,
                                  .sd_diameter_m = st.sd_m,
                                  .d10_m = st.d10_m,
                                  .d50_m = st.d50_m,
                                  .d90_m = st.d90_m,
                                  .total_mass_kg = st.total_mass_kg,
                                  .bed_pressure_drop_Pa = bed_pressure_drop(*sim_)});
      if (const spray::SprayParams* sp = sim_->spray_params()) {
        const auto airborne = spray::airborne_per_nozzle(s.droplets, sp->nozzles.size());
        for (std::size_t k = 0; k < sp->nozzles.size(); ++k) {
          const double m = sp->nozzles[k].droplet_mass_kg;
          const auto& b = s.nozzles;
          auto kg = [m](std::uint64_t n) { return static_cast<double>(n) * m; };
          pending_liquid_.push_back({.sample_index = cur.next_psd_sample_index,
                                     .time_s = s.time_s,
                                     .nozzle = static_cast<std::int64_t>(k),
                                     .droplets_injected = b.injected[k],
                                     .droplets_merged = b.merged[k],
                                     .droplets_airborne = airborne[k],
                                     .droplets_lost_outlet = b.lost_outlet[k],
                                     .droplets_lost_wall = b.lost_wall[k],
                                     .injected_kg = kg(b.injected[k]),
                                     .merged_kg = kg(b.merged[k]),
                                     .airborne_kg = kg(airborne[k]),
                                     .lost_outlet_kg = kg(b.lost_outlet[k]),
                                     .lost_wall_kg = kg(b.lost_wall[k])});
        }
      }
      detail::append_contact_rows(sim_->last_step_stats(), cur.next_psd_sample_index, s.time_s,
                                  pending_contacts_);
      ++cur.next_psd_sample_index;
    }
  }
  if (out.snapshot_interval_s > 0.0) {
    bool due = false;
    while (static_cast<double>(cur.next_snapshot_index) * out.snapshot_interval_s <=
           s.time_s + slack) {
      ++cur.next_snapshot_index;
      due = true;
    }
    if (due) {
      std::optional<output::GasSnapshot> gas;
      if (const gas::GasSolver* g = sim_->gas_solver()) {
        const auto above = sim_->gas_above_floor();  // the vessel's grid, as eps_f
        gas = output::sample_gas(above->grid, above->velocity, above->pressure,
                                 *sim_->gas_void_fraction(), g->params().outlet_pressure_Pa);
      }
      output::write_snapshot(dir_, cur.next_snapshot_index - 1, s.time_s, s.particles,
                             job_.spray ? &s.droplets : nullptr, gas ? &*gas : nullptr);
    }
  }
}

void Run::commit_and_checkpoint() {
  // Exactly-once: rows first, then the checkpoint that counts them. A crash in between leaves
  // rows past the newest checkpoint, which the resume rolls back and regenerates identically.
  catalog_.append(job_.id, pending_events_, pending_samples_, pending_liquid_, pending_contacts_);
  pending_events_.clear();
  pending_samples_.clear();
  pending_liquid_.clear();
  pending_contacts_.clear();
  const fs::path path =
      checkpoint::write_checkpoint(dir_ / "checkpoints", sim_->state(), m_.sha256, m_.resolved_json,
                                   job_.output.keep_checkpoints);
  last_checkpoint_step_ = sim_->state().step;
  last_checkpoint_ = path.filename().string();
  last_wall_checkpoint_ = Clock::now();
  catalog_.set_job_progress(job_.id, sim_->state().time_s, sim_->state().step);
}

void Run::stop_after_failed_step(const std::string& what) {
  // The step was undone (sim::Simulation::step): the state is the last good one, at the start of
  // the failed step. Its catalogue rows first, then the file that counts them (the exactly-once
  // order of commit_and_checkpoint), under a name no resume reads: a resume starts from the
  // newest ckpt_ file and, the run being deterministic, meets the same failure again.
  const sim::SimState& s = sim_->state();
  std::string where;
  try {
    catalog_.append(job_.id, pending_events_, pending_samples_, pending_liquid_, pending_contacts_);
    pending_events_.clear();
    pending_samples_.clear();
    pending_liquid_.clear();
    pending_contacts_.clear();
    try {
      const fs::path path =
          checkpoint::write_failed_checkpoint(dir_ / "checkpoints", s, m_.sha256, m_.resolved_json);
      where = fmt::format("the last good state (step {}, t = {:.9g} s) is in checkpoints/{}",
                          s.step, s.time_s, path.filename().string());
    } catch (const std::exception& e) {
      where =
          fmt::format("the last good state (step {}) could not be written: {}", s.step, e.what());
    }
  } catch (const std::exception& e) {
    where = fmt::format(
        "the last good state (step {}) was not written: committing its catalogue rows failed: {}",
        s.step, e.what());
  }
  const std::string message = fmt::format(
      "{}; {}; a resume starts from {}", what, where,
      last_checkpoint_.empty() ? std::string("the beginning (no checkpoint)") : last_checkpoint_);
  write_status("failed", message);
  throw RuntimeError(message);  // run_locked logs it and marks the job failed
}

void Run::write_status(const std::string& state, const std::string& error) {
  const auto& s = sim_->state();
  const double wall = seconds_since(wall0_);
  const double steps = static_cast<double>(s.step - steps_at_start_);
  const double rate = wall > 0.0 ? steps / wall : 0.0;
  const double left = static_cast<double>(sim_->total_steps() - s.step);
  nlohmann::json j = {
      {"job_id", job_.id},
      {"state", state},
      {"time_s", s.time_s},
      {"end_time_s", job_.run.end_time_s},
      {"step", s.step},
      {"total_steps", sim_->total_steps()},
      {"progress", static_cast<double>(s.step) / static_cast<double>(sim_->total_steps())},
      {"wall_s", wall},
      {"steps_per_s", rate},
      {"eta_s", rate > 0.0 ? left / rate : -1.0},
      {"last_checkpoint", last_checkpoint_},
      {"updated_at", utc_now()},
      {"worker", opt_.worker_name},
      {"counters",
       {{"wall_collisions", s.wall_collisions},
        {"pair_collisions", s.pair_collisions},
        {"overlaps_detected", s.overlaps_detected},
        {"event_cap_hits", s.event_cap_hits}}},
  };
  if (!error.empty()) j["error"] = error;
  if (!origin_.is_null()) j["started_from"] = origin_;
  const sim::StepTimings& t = sim_->timings();
  j["timing_s"] = {{"gas", t.gas_s},
                   {"spray", t.spray_s},
                   {"mapping", t.mapping_s},
                   {"collisions", t.collisions_s},
                   {"other", t.other_s}};
  {
    // The event engine's last flow step: how the collision time is spent (stale events and
    // structure events per pair collision tell whether the skin suits the bed).
    const collisions::StepStats& c = sim_->last_step_stats();
    j["collisions"] = {{"search", sim_->last_search()},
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
  if (const soft::SoftStats* st = sim_->last_soft_stats()) {
    // The soft-sphere engine's last flow step.
    j["soft_sphere"] = {{"substeps", st->substeps},
                        {"substep_s", st->substep_s},
                        {"list_builds", st->list_builds},
                        {"pair_contacts", st->pair_contacts},
                        {"wall_contacts", st->wall_contacts},
                        {"max_overlap_fraction", st->max_overlap_fraction},
                        {"springs", sim_->state().contacts.size()}};
  }
  if (const gas::GasStepStats* g = sim_->last_gas_stats()) {
    j["gas"] = {{"pressure_iterations", g->pressure.iterations},
                {"pressure_residual", g->pressure.relative_residual},
                {"pressure_converged", g->pressure.converged},
                {"max_cfl", g->max_cfl},
                {"max_cell_imbalance_1_s", g->max_cell_imbalance_s},
                {"global_imbalance_kg_s", g->global_imbalance_kg_s},
                {"clipped_cells", sim_->clipped_cells()},
                {"bed_pressure_drop_Pa", *bed_pressure_drop(*sim_)}};
  }
  if (const spray::SprayParams* sp = sim_->spray_params()) {
    const SprayTotals tot = spray_totals(*sp, s);
    j["spray"] = {
        {"droplets_injected", tot.injected},       {"droplets_merged", tot.merged},
        {"droplets_airborne", s.droplets.size()},  {"droplets_lost_outlet", tot.lost_outlet},
        {"droplets_lost_wall", tot.lost_wall},     {"liquid_injected_kg", tot.injected_kg},
        {"liquid_merged_kg", tot.merged_kg},       {"growth_events", s.next_growth_event_id},
        {"growth_no_room", sim_->growth_shrinks()}};
  }
  try {
    write_file_atomic(dir_ / "status.json", j.dump(2) + "\n");
  } catch (const RuntimeError& e) {
    log().warn("{}", e.what());  // status is advisory; the run goes on
  }
}

void Run::report_progress(bool force) {
  if (!force && seconds_since(last_progress_) < job_.output.progress_interval_wall_s) return;
  last_progress_ = Clock::now();
  const auto& s = sim_->state();
  const double wall = seconds_since(wall0_);
  const double rate = wall > 0.0 ? static_cast<double>(s.step - steps_at_start_) / wall : 0.0;
  const double eta = rate > 0.0 ? static_cast<double>(sim_->total_steps() - s.step) / rate
                                : std::numeric_limits<double>::quiet_NaN();
  log().info("{}: t = {:.4f} / {:.4f} s ({:.1f} %), step {}, wall {}, {:.0f} steps/s, ETA {}",
             job_.id, s.time_s, job_.run.end_time_s,
             100.0 * static_cast<double>(s.step) / static_cast<double>(sim_->total_steps()), s.step,
             format_duration(wall), rate, format_duration(eta));
  if (const gas::GasStepStats* g = sim_->last_gas_stats()) {
    const sim::StepTimings& t = sim_->timings();
    const double total = t.gas_s + t.mapping_s + t.collisions_s + t.spray_s + t.other_s;
    const auto pct = [&](double x) { return total > 0.0 ? 100.0 * x / total : 0.0; };
    log().info(
        "{}: gas: {} pressure iterations (residual {:.1e}), max CFL {:.2f}, mass imbalance "
        "{:.2e} kg/s, {} clipped cells, bed pressure drop {:.1f} Pa; time: gas {:.0f} %, mapping "
        "{:.0f} %, collisions {:.0f} %, spray {:.0f} %, other {:.0f} %",
        job_.id, g->pressure.iterations, g->pressure.relative_residual, g->max_cfl,
        g->global_imbalance_kg_s, sim_->clipped_cells(), *bed_pressure_drop(*sim_), pct(t.gas_s),
        pct(t.mapping_s), pct(t.collisions_s), pct(t.spray_s), pct(t.other_s));
  }
  if (const spray::SprayParams* sp = sim_->spray_params()) {
    const SprayTotals tot = spray_totals(*sp, s);
    log().info(
        "{}: spray: {} droplets injected ({:.3g} kg), {} merged ({:.3g} kg), {} airborne, lost {} "
        "at the outlet and {} on walls",
        job_.id, tot.injected, tot.injected_kg, tot.merged, tot.merged_kg, s.droplets.size(),
        tot.lost_outlet, tot.lost_wall);
  }
  write_status("running");
}

Outcome Run::execute() {
  start_or_resume();
  catalog_.set_job_state(job_.id, catalog::JobState::running, opt_.worker_name);
  write_status("running");
  const auto& out = job_.output;
  while (!sim_->finished()) {
    if (stop_requested() ||
        (job_.run.wall_time_limit_s > 0.0 && seconds_since(wall0_) >= job_.run.wall_time_limit_s)) {
      if (last_checkpoint_step_ != sim_->state().step) commit_and_checkpoint();
      catalog_.set_job_state(job_.id, catalog::JobState::interrupted, opt_.worker_name,
                             "stopped by a signal or the wall-time limit");
      write_status("interrupted");
      log().info("{}: stopped at t = {:.6g} s after checkpoint {}; resumable", job_.id,
                 sim_->state().time_s, last_checkpoint_);
      return Outcome::stopped;
    }
    try {
      sim_->step();
    } catch (const RuntimeError& e) {
      step_log_.write(sim_->last_report(), sim_->vessel());
      stop_after_failed_step(e.what());
    }
    step_log_.write(sim_->last_report(), sim_->vessel());
    for (const growth::GrowthEvent& e : sim_->last_growth_events())
      pending_events_.push_back(growth_event_row(e));
    record_due_outputs();
    const sim::OutputCursor cur = sim_->output_cursor();
    bool checkpoint_due = false;
    if (out.checkpoint_interval_s > 0.0) {
      const double slack = 1e-6 * job_.numerics.flow_dt_s;
      while (static_cast<double>(cur.next_checkpoint_index) * out.checkpoint_interval_s <=
             sim_->state().time_s + slack) {
        ++cur.next_checkpoint_index;
        checkpoint_due = true;
      }
    }
    if (out.checkpoint_wall_interval_s > 0.0 &&
        seconds_since(last_wall_checkpoint_) >= out.checkpoint_wall_interval_s)
      checkpoint_due = true;
    if (checkpoint_due && !sim_->finished()) commit_and_checkpoint();
    report_progress(false);
  }
  commit_and_checkpoint();  // the final state
  report_progress(true);
  catalog_.set_job_state(job_.id, catalog::JobState::done, opt_.worker_name);
  write_status("done");
  log().info("{}: done at t = {:.6g} s, {} steps in {}", job_.id, sim_->state().time_s,
             sim_->state().step, format_duration(seconds_since(wall0_)));
  return Outcome::done;
}

Outcome run_locked(const config::ParsedManifest& m, const RunOptions& opt, const fs::path& dir) {
  log_to_file(dir / "log.txt");
  struct CloseLog {
    ~CloseLog() { log_close_files(); }
  } close_log;
  catalog::Catalog(catalog::Catalog::default_path(opt.root))
      .submit_job(m.config.id, m.resolved_json, m.sha256, m.config.run.end_time_s);
  try {
    Run run(m, opt, dir);
    return run.execute();
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    log().error("{}: {}", m.config.id, e.what());
    try {
      catalog::Catalog(catalog::Catalog::default_path(opt.root))
          .set_job_state(m.config.id, catalog::JobState::failed, opt.worker_name, e.what());
    } catch (const std::exception& e2) {
      log().error("{}: cannot record the failure in the catalogue: {}", m.config.id, e2.what());
    }
    return Outcome::failed;
  }
}

Outcome run_with_lock(const config::ParsedManifest& m, const RunOptions& opt, JobLock lock) {
  (void)lock;  // held until this function returns
  return run_locked(m, opt, run_dir(opt.root, m.config.id));
}

void prepare_run_folder(const config::ParsedManifest& m, const fs::path& dir) {
  // A run folder of another manifest that already holds checkpoints is refused (load_newest_valid
  // raises the InputError); otherwise the resolved manifest is (re)written.
  const fs::path manifest = dir / "manifest.json";
  if (fs::exists(manifest)) {
    const std::string old = read_text_file(manifest);
    if (old == m.resolved_json + "\n") return;
    if (!checkpoint::list_checkpoints(dir / "checkpoints").empty())
      throw InputError(dir.string(), m.config.id,
                       "this run folder holds checkpoints of another manifest; use another id or "
                       "remove the folder");
  }
  write_file_atomic(manifest, m.resolved_json + "\n");
}

/// The manifest's warnings (valid, probably unintended), one log line each.
void log_warnings(const config::ParsedManifest& m) {
  for (const auto& w : m.warnings)
    log().warn("{}: {}: {}{}{}", m.config.id, w.pointer, w.value, w.value.empty() ? "" : ": ",
               w.rule);
}

}  // namespace

void check_job(const config::ParsedManifest& m) {
  sim::check_supported(m.config);
}

fs::path run_dir(const fs::path& root, const std::string& job_id) {
  return root / "runs" / job_id;
}

Outcome run_job(const config::ParsedManifest& m, const RunOptions& options) {
  RunOptions opt = options;
  if (opt.worker_name.empty()) opt.worker_name = default_worker_name();
  log_warnings(m);
  check_job(m);
  const fs::path dir = run_dir(opt.root, m.config.id);
  fs::create_directories(dir);
  JobLock lock(dir);
  if (!lock.held())
    throw RuntimeError("job " + m.config.id + " is already being run by another process (" +
                       (dir / ".lock").string() + " is locked)");
  prepare_run_folder(m, dir);
  return run_with_lock(m, opt, std::move(lock));
}

Outcome resume_run(const fs::path& dir, RunOptions options) {
  const fs::path manifest = dir / "manifest.json";
  if (!fs::exists(manifest))
    throw InputError(dir.string(), "", "not a run folder: it has no manifest.json");
  const auto m = config::load_manifest(manifest);
  if (fs::weakly_canonical(dir).filename() != m.config.id)
    throw InputError(dir.string(), m.config.id, "run folder name differs from the manifest's id");
  options.root = fs::weakly_canonical(dir).parent_path().parent_path();
  if (checkpoint::list_checkpoints(dir / "checkpoints").empty())
    log().warn("{}: no checkpoint in {}; starting from the beginning", m.config.id, dir.string());
  return run_job(m, options);
}

bool submit_job(const config::ParsedManifest& m, const fs::path& root, const fs::path& start_from) {
  sim::check_supported(m.config);
  nlohmann::json origin;
  const fs::path dir = run_dir(root, m.config.id);
  const fs::path origin_file = dir / "origin.json";
  if (!start_from.empty()) {
    (void)branch_state(m, start_from, origin);  // refused here, not when a worker starts it
    if (fs::exists(origin_file)) {
      const auto old = nlohmann::json::parse(read_text_file(origin_file), nullptr, false);
      if (!old.is_discarded() && old.value("checkpoint_sha256", std::string()) !=
                                     origin["checkpoint_sha256"].get<std::string>())
        throw InputError(origin_file.string(), old.value("checkpoint", std::string()),
                         "the job is already set to start from another checkpoint");
    }
  }
  fs::create_directories(root);
  catalog::Catalog cat(catalog::Catalog::default_path(root));
  const bool fresh =
      cat.submit_job(m.config.id, m.resolved_json, m.sha256, m.config.run.end_time_s);
  // The worker that claims the job starts from origin.json's checkpoint (Run::start_or_resume);
  // a run folder that already holds checkpoints or an origin keeps them.
  if (!start_from.empty() && !fs::exists(origin_file) &&
      checkpoint::list_checkpoints(dir / "checkpoints").empty()) {
    fs::create_directories(dir);
    write_file_atomic(origin_file, origin.dump(2) + "\n");
  }
  return fresh;
}

namespace {

/// What came of trying to claim one job.
struct Claim {
  enum class Kind { ran, locked, not_runnable } kind;
  Outcome outcome = Outcome::failed;       ///< how the run ended (kind ran)
  std::optional<catalog::JobState> state;  ///< the catalogue's state (kind not_runnable; none:
                                           ///< no such job)
};

/// Takes the job's lock if it is free and, if the catalogue (read under the lock: the job may
/// have finished between a scan and the claim) says it is queued, interrupted or orphaned, runs it.
Claim claim_and_run(const RunOptions& opt, const std::string& job_id) {
  const fs::path dir = run_dir(opt.root, job_id);
  fs::create_directories(dir);
  JobLock lock(dir);
  if (!lock.held()) return {Claim::Kind::locked};
  catalog::Catalog cat(catalog::Catalog::default_path(opt.root));
  const auto fresh = cat.job(job_id);
  if (!fresh) return {Claim::Kind::not_runnable};
  if (fresh->state == catalog::JobState::done || fresh->state == catalog::JobState::failed)
    return {Claim::Kind::not_runnable, Outcome::failed, fresh->state};
  log().info("worker {}: claimed {} ({})", opt.worker_name, job_id,
             catalog::to_string(fresh->state));
  Outcome o = Outcome::failed;
  try {
    const auto m = config::parse_manifest(fresh->manifest_json, "jobs table: " + job_id);
    log_warnings(m);
    prepare_run_folder(m, dir);
    o = run_with_lock(m, opt, std::move(lock));
  } catch (const InputError& e) {
    log().error("{}: {}", job_id, e.what());
    cat.set_job_state(job_id, catalog::JobState::failed, opt.worker_name, e.what());
  }
  return {Claim::Kind::ran, o};
}

/// Sleeps about `seconds`, returning early on a stop request.
void nap(double seconds) {
  for (int i = 0; i < static_cast<int>(seconds * 10.0) && !stop_requested(); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
}

}  // namespace

int worker_loop(const RunOptions& options, bool until_idle) {
  RunOptions opt = options;
  if (opt.worker_name.empty()) opt.worker_name = default_worker_name();
  fs::create_directories(opt.root);
  for (;;) {
    if (stop_requested()) return 3;
    bool ran = false;
    std::vector<catalog::JobRow> jobs;
    {
      catalog::Catalog cat(catalog::Catalog::default_path(opt.root));
      jobs = cat.jobs();
    }
    for (const auto& row : jobs) {
      if (row.state == catalog::JobState::done || row.state == catalog::JobState::failed) continue;
      const Claim c = claim_and_run(opt, row.job_id);
      if (c.kind != Claim::Kind::ran) continue;  // another worker has it, or it just finished
      if (c.outcome == Outcome::stopped) return 3;
      ran = true;
      break;  // rescan: states may have changed while this job ran
    }
    if (!ran) {
      if (until_idle) return 0;
      nap(2.0);
    }
  }
}

int run_catalog_job(const RunOptions& options, const std::string& job_id, double lock_wait_s) {
  RunOptions opt = options;
  if (opt.worker_name.empty()) opt.worker_name = default_worker_name();
  const fs::path db = catalog::Catalog::default_path(opt.root);
  if (!fs::exists(db) || !catalog::Catalog(db).job(job_id))
    throw InputError(db.string(), job_id, "no such job in the catalogue (submit it first)");
  const auto t0 = Clock::now();
  for (;;) {
    if (stop_requested()) return 3;
    const Claim c = claim_and_run(opt, job_id);
    switch (c.kind) {
      case Claim::Kind::ran:
        return c.outcome == Outcome::done ? 0 : c.outcome == Outcome::stopped ? 3 : 1;
      case Claim::Kind::not_runnable:
        if (c.state == catalog::JobState::done) {
          log().info("worker {}: {} is already done", opt.worker_name, job_id);
          return 0;
        }
        log().error("worker {}: {} is {}; not run again (submit it under another id)",
                    opt.worker_name, job_id, c.state ? catalog::to_string(*c.state) : "gone");
        return 1;
      case Claim::Kind::locked:
        if (seconds_since(t0) >= lock_wait_s) {
          log().warn(
              "worker {}: {} is being run by another process ({} stayed locked for {:.0f} s);"
              " leaving it to that process",
              opt.worker_name, job_id, (run_dir(opt.root, job_id) / ".lock").string(), lock_wait_s);
          return 4;
        }
        nap(1.0);
        break;
    }
  }
}

}  // namespace spoutdem::worker
