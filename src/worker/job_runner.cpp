// The job lifecycle's entry points (job_runner.hpp): run and resume a job. The run loop and
// check_job (sim::check_supported) are in run.cpp, the catalogue records in records.cpp,
// status.json and the progress lines in status.cpp, branching from another run's checkpoint in
// branch.cpp, the queue in queue.cpp.
#include "spoutdem/worker/job_runner.hpp"

#include "run.hpp"
#include "spoutdem/checkpoint/checkpoint.hpp"
#include "spoutdem/core/logging.hpp"

namespace spoutdem::worker {
namespace fs = std::filesystem;

fs::path run_dir(const fs::path& root, const std::string& job_id) {
  return root / "runs" / job_id;
}

Outcome run_job(const config::ParsedManifest& m, const RunOptions& options) {
  RunOptions opt = options;
  if (opt.worker_name.empty()) opt.worker_name = default_worker_name();
  detail::log_warnings(m);
  check_job(m);
  const fs::path dir = run_dir(opt.root, m.config.id);
  fs::create_directories(dir);
  JobLock lock(dir);
  if (!lock.held())
    throw RuntimeError("job " + m.config.id + " is already being run by another process (" +
                       (dir / ".lock").string() + " is locked)");
  detail::prepare_run_folder(m, dir);
  return detail::run_with_lock(m, opt, std::move(lock));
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

}  // namespace spoutdem::worker
