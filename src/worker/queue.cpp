// The queue: jobs submitted to the catalogue (submit_job) and the workers that claim and run them
// (worker_loop, and run_catalog_job for one job: `spoutdem worker --job`).
#include <nlohmann/json.hpp>
#include <optional>
#include <thread>

#include "branch.hpp"
#include "run.hpp"
#include "spoutdem/catalog/catalog.hpp"
#include "spoutdem/checkpoint/checkpoint.hpp"
#include "spoutdem/core/logging.hpp"
#include "spoutdem/worker/job_runner.hpp"
#include "spoutdem/worker/signals.hpp"

namespace spoutdem::worker {
namespace fs = std::filesystem;
using detail::Clock;
using detail::seconds_since;

bool submit_job(const config::ParsedManifest& m, const fs::path& root, const fs::path& start_from) {
  check_job(m);  // sim::check_supported
  nlohmann::json origin;
  const fs::path dir = run_dir(root, m.config.id);
  const fs::path origin_file = dir / "origin.json";
  if (!start_from.empty()) {
    (void)detail::branch_state(m, start_from, origin);  // refused here, not when a worker starts it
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
    detail::log_warnings(m);
    detail::prepare_run_folder(m, dir);
    o = detail::run_with_lock(m, opt, std::move(lock));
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
