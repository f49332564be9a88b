// Private to worker: what a run tells while it runs: status.json in the run folder (the state,
// progress, rate and ETA, the counters, the last step's timings, the event engine's or the
// soft-sphere engine's statistics, the gas solver's and the spray's; docs/service.md) and the
// progress lines of the log.
#pragma once

#include <cstdint>
#include <filesystem>
#include <nlohmann/json_fwd.hpp>
#include <string>

namespace spoutdem::sim {
class Simulation;
}

namespace spoutdem::worker::detail {

/// What status.json and the progress lines say beside the simulation's own state.
struct RunProgress {
  const std::string& job_id;
  double end_time_s = 0.0;             ///< the manifest's /run/end_time_s
  double wall_s = 0.0;                 ///< wall time since this process started the run
  std::uint64_t steps_at_start = 0;    ///< the step this process started from
  const std::string& worker;           ///< recorded as `worker`
  const std::string& last_checkpoint;  ///< its file name; empty: none yet
  const nlohmann::json& origin;        ///< origin.json of a branch (`started_from`), or null
};

/// Writes <dir>/status.json (atomically) for a run in `state` ("running", "interrupted", "done",
/// "failed"), with `error` where not empty. A write that fails is logged: the status is advisory
/// and the run goes on.
void write_status(const std::filesystem::path& dir, const sim::Simulation& sim,
                  const RunProgress& p, const std::string& state, const std::string& error = {});

/// The progress lines of the log: time, step, wall time, rate and ETA; the gas solver's last step
/// and the share of each part of the step's time; the spray's counters.
void log_progress(const sim::Simulation& sim, const RunProgress& p);

}  // namespace spoutdem::worker::detail
