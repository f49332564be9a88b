// Sweeps on Slurm: the manifests of a sweep queued in a service root and submitted as one Slurm job
// array whose task i runs job i of the root (`spoutdem worker --job`). Nothing is written into the
// root beyond what the worker protocol already knows (the catalogue's jobs rows, the run folders):
// the batch script goes to sbatch on its standard input. A task stopped by SIGTERM (scancel
// --batch --signal=TERM, pre-emption, the time limit's warning signal) checkpoints and requeues
// itself; a task whose worker is killed (SIGKILL) requeues itself up to max_requeues times; the
// requeued task resumes from the newest checkpoint with the catalogue exactly once.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "spoutdem/config/manifest.hpp"

namespace spoutdem::worker {

struct SlurmOptions {
  std::filesystem::path root;        ///< the service root (on a file system every node sees)
  std::filesystem::path executable;  ///< the spoutdem the tasks run (as compute nodes see it)
  std::string partition, time_limit, node;  ///< sbatch --partition, --time, --nodelist (if set)
  std::string job_name = "spoutdem";
  std::string output = "slurm-%A_%a.out";  ///< sbatch --output (appended to on requeue)
  int signal_lead_s = 120;               ///< SIGTERM to the batch shell this long before the limit
  int max_requeues = 5;                  ///< requeues after a killed worker (SIGKILL, OOM)
  double lock_wait_s = 60.0;             ///< a requeued task waits this long for its job's lock
  std::vector<std::string> sbatch_args;  ///< passed to sbatch as they are
};

/// One job array as submitted.
struct SlurmArray {
  std::vector<std::string> job_ids;  ///< task i runs job_ids[i]
  std::vector<std::string> skipped;  ///< "<id>: done" / "<id>: failed", not in the array
  std::string script;                ///< the batch script given to sbatch
  std::vector<std::string> sbatch_argv;
  std::string array_id;  ///< Slurm's job id of the array (empty on a dry run)
};

/// The batch script of an array over `job_ids` (task i runs job_ids[i]).
std::string slurm_batch_script(const SlurmOptions& options,
                               const std::vector<std::string>& job_ids);

/// The sbatch command line (program first) for an array of `tasks` tasks of `cpus_per_task` cores.
std::vector<std::string> slurm_sbatch_argv(const SlurmOptions& options, std::size_t tasks,
                                           int cpus_per_task);

/// Queues the manifests in the root's catalogue (as `spoutdem submit`; every manifest is checked
/// before any is queued) and, unless dry_run, submits the array with sbatch. Jobs the catalogue
/// already has as done or failed are left out. InputError for a bad manifest, for a cluster of
/// several nodes without options.node (the catalogue is SQLite in WAL mode: one host writes it),
/// RuntimeError if sbatch or sinfo (from PATH) fails, naming its message. Each task gets as many
/// cores as the most numerics.threads of a manifest in the array.
SlurmArray submit_slurm_array(const SlurmOptions& options,
                              const std::vector<config::ParsedManifest>& manifests, bool dry_run);

}  // namespace spoutdem::worker
