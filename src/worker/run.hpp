// Private to worker: the run of one job in its run folder, the loop between the flow steps
// (run.cpp; docs/coupled-step.md, "Between steps"): start, resume or branch, the outputs and
// checkpoints at their cadences, the catalogue's rows committed before the checkpoint that counts
// them, a clean stop on a signal or at the wall-time limit, a failed step's last good state.
#pragma once

#include <chrono>
#include <filesystem>

#include "spoutdem/config/manifest.hpp"
#include "spoutdem/worker/job_runner.hpp"
#include "spoutdem/worker/run_folder.hpp"

namespace spoutdem::worker::detail {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0);

/// (Re)writes the run folder's manifest.json; InputError if the folder holds checkpoints of
/// another manifest.
void prepare_run_folder(const config::ParsedManifest& m, const std::filesystem::path& dir);

/// The manifest's warnings (valid, probably unintended), one log line each.
void log_warnings(const config::ParsedManifest& m);

/// Runs the job in its run folder under `lock` (held until the run ends): the log goes to the
/// folder's log.txt, the job is (re)submitted to the catalogue, and a run that fails is recorded
/// as failed (an InputError is rethrown).
Outcome run_with_lock(const config::ParsedManifest& m, const RunOptions& opt, JobLock lock);

}  // namespace spoutdem::worker::detail
