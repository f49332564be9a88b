// Job lifecycle: run a job to its end in <root>/runs/<id>/, resuming from the newest valid
// checkpoint of the same manifest; checkpoint at the manifest's cadences (simulated and wall
// time); keep the catalogue exactly-once (rows are committed before the checkpoint that counts
// them, and rows past a resumed checkpoint are rolled back); stop cleanly on SIGTERM/SIGINT.
#pragma once

#include <filesystem>
#include <string>

#include "spoutdem/config/manifest.hpp"

namespace spoutdem::worker {

/// How a run ended; the CLI maps these to exit status 0, 3, 1.
enum class Outcome { done, stopped, failed };

struct RunOptions {
  std::filesystem::path root = ".";
  std::string worker_name;  ///< recorded in the jobs table ("pid@host" by default)
};

/// The run folder of a job under a root.
std::filesystem::path run_dir(const std::filesystem::path& root, const std::string& job_id);

/// The set-up checks run_job makes before it writes anything (capabilities, and the stability
/// limits under /numerics/stability_checks "refuse"): InputError if the job would be refused.
/// `spoutdem validate` calls it, so that what validates also starts.
void check_job(const config::ParsedManifest& manifest);

/// Runs or resumes the job. InputError (exit 2) for a run folder holding another manifest's
/// checkpoint; RuntimeError if another process is running the same job.
Outcome run_job(const config::ParsedManifest& manifest, const RunOptions& options);

/// Resumes the run in run_dir (its manifest.json; the root is two levels up).
Outcome resume_run(const std::filesystem::path& run_dir, RunOptions options);

/// Queues jobs: returns true if newly queued, false if already there with the same manifest.
bool submit_job(const config::ParsedManifest& manifest, const std::filesystem::path& root);

/// Claims and runs queued, interrupted and orphaned jobs until none is left (until_idle) or a
/// signal arrives. Returns 0 when idle, 3 on a signal.
int worker_loop(const RunOptions& options, bool until_idle);

}  // namespace spoutdem::worker
