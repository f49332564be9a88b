#include "spoutdem/worker/slurm.hpp"

#include <poll.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <optional>
#include <set>
#include <sstream>

#include "spoutdem/catalog/catalog.hpp"
#include "spoutdem/worker/job_runner.hpp"

extern char** environ;

namespace spoutdem::worker {
namespace fs = std::filesystem;

namespace {

/// A word for bash: single-quoted, with ' written as '\''.
std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

struct ProgramResult {
  int status = -1;  ///< exit status, or 128 + signal
  std::string out, err;
};

/// Runs argv[0] (looked up in PATH) with `input` on its standard input; collects both outputs.
ProgramResult run_program(const std::vector<std::string>& argv, const std::string& input) {
  int in[2], out[2], err[2];
  if (::pipe(in) != 0 || ::pipe(out) != 0 || ::pipe(err) != 0)
    throw RuntimeError(std::string("cannot create a pipe for ") + argv[0] + ": " +
                       std::strerror(errno));
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, in[0], 0);
  posix_spawn_file_actions_adddup2(&fa, out[1], 1);
  posix_spawn_file_actions_adddup2(&fa, err[1], 2);
  for (int fd : {in[0], in[1], out[0], out[1], err[0], err[1]})
    posix_spawn_file_actions_addclose(&fa, fd);
  std::vector<char*> args;
  args.reserve(argv.size() + 1);
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, args[0], &fa, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  ::close(in[0]);
  ::close(out[1]);
  ::close(err[1]);
  if (rc != 0) {
    for (int fd : {in[1], out[0], err[0]}) ::close(fd);
    throw RuntimeError("cannot run " + argv[0] + ": " + std::strerror(rc));
  }
  // Feed the input and drain both outputs together, so that neither side blocks on a full pipe.
  std::signal(SIGPIPE, SIG_IGN);
  ProgramResult r;
  std::size_t written = 0;
  int in_fd = in[1];
  if (input.empty()) {
    ::close(in_fd);
    in_fd = -1;
  }
  int open_outputs = 2;
  char buf[4096];
  while (open_outputs > 0 || in_fd >= 0) {
    pollfd fds[3] = {{out[0], POLLIN, 0}, {err[0], POLLIN, 0}, {in_fd, POLLOUT, 0}};
    if (::poll(fds, 3, -1) < 0) {
      if (errno == EINTR) continue;
      break;
    }
    for (int k = 0; k < 2; ++k) {
      if (fds[k].fd < 0 || !(fds[k].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      const ssize_t n = ::read(fds[k].fd, buf, sizeof(buf));
      if (n > 0) {
        (k == 0 ? r.out : r.err).append(buf, static_cast<std::size_t>(n));
      } else if (n == 0 || errno != EINTR) {
        ::close(fds[k].fd);
        (k == 0 ? out[0] : err[0]) = -1;
        --open_outputs;
      }
    }
    if (in_fd >= 0 && (fds[2].revents & (POLLOUT | POLLERR | POLLHUP))) {
      const ssize_t n = ::write(in_fd, input.data() + written, input.size() - written);
      if (n > 0) written += static_cast<std::size_t>(n);
      if (n < 0 && errno != EINTR) written = input.size();  // the reader has gone
      if (written == input.size()) {
        ::close(in_fd);
        in_fd = -1;
      }
    }
  }
  int st = 0;
  while (::waitpid(pid, &st, 0) < 0 && errno == EINTR) {
  }
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  return r;
}

std::string trim(std::string s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.pop_back();
  std::size_t b = 0;
  while (b < s.size() && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  return s.substr(b);
}

std::string describe_failure(const std::vector<std::string>& argv, const ProgramResult& r) {
  std::string cmd;
  for (const auto& a : argv) cmd += (cmd.empty() ? "" : " ") + a;
  return cmd + " exited with " + std::to_string(r.status) + ": " +
         trim(r.err.empty() ? r.out : r.err);
}

/// The nodes Slurm would place the array on (the partition's, or the default partition's).
std::set<std::string> cluster_nodes(const SlurmOptions& o) {
  std::vector<std::string> argv = {"sinfo", "-h", "-N", "-o", "%N"};
  if (!o.partition.empty()) argv.insert(argv.end(), {"-p", o.partition});
  const auto r = run_program(argv, {});
  if (r.status != 0) throw RuntimeError(describe_failure(argv, r));
  std::set<std::string> nodes;
  std::istringstream in(r.out);
  for (std::string line; std::getline(in, line);)
    if (std::string node = trim(line); !node.empty()) nodes.insert(std::move(node));
  return nodes;
}

}  // namespace

std::string slurm_batch_script(const SlurmOptions& o, const std::vector<std::string>& job_ids) {
  std::ostringstream s;
  s << "#!/bin/bash\n"
       "# spoutdem slurm: task i of this array runs job i of the service root with\n"
       "# `spoutdem worker --job`, and requeues itself when the worker stops after a checkpoint\n"
       "# (exit 3: SIGTERM from scancel --batch, pre-emption or the time limit's warning signal)\n"
       "# or is killed (SIGKILL, out of memory; at most MAX_REQUEUES times). Made by spoutdem and\n"
       "# given to sbatch on its standard input; see docs/service.md#slurm.\n"
       "set -u\n"
    << "SPOUTDEM=" << shell_quote(o.executable.string()) << "\n"
    << "ROOT=" << shell_quote(o.root.string()) << "\n"
    << "MAX_REQUEUES=" << o.max_requeues << "\n"
    << "LOCK_WAIT_S=" << o.lock_wait_s << "\n"
    << "JOBS=(";
  for (std::size_t i = 0; i < job_ids.size(); ++i) s << (i ? " " : "") << job_ids[i];
  s << ")\n"
       "JOB=${JOBS[${SLURM_ARRAY_TASK_ID:?not a Slurm array task}]}\n"
       "TASK=${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}\n"
       "RESTART=${SLURM_RESTART_COUNT:-0}\n"
       "say() { echo \"spoutdem-slurm $(date -u +%Y-%m-%dT%H:%M:%S.%NZ) task $TASK: $*\"; }\n"
       "say \"job $JOB on $(hostname), start $RESTART\"\n"
       "\"$SPOUTDEM\" worker --root \"$ROOT\" --job \"$JOB\" --lock-wait \"$LOCK_WAIT_S\" \\\n"
       "  --name \"slurm:$TASK@$(hostname)\" &\n"
       "child=$!\n"
       "# The batch shell gets the time limit's --signal=B:TERM and scancel --batch; pass them "
       "on.\n"
       "trap 'kill -TERM \"$child\" 2>/dev/null' TERM INT USR1\n"
       "wait \"$child\"; rc=$?\n"
       "# A trapped signal ends `wait` early (status > 128) while the worker is still writing its\n"
       "# checkpoint: wait again for its own status.\n"
       "while [ \"$rc\" -gt 128 ] && kill -0 \"$child\" 2>/dev/null; do wait \"$child\"; rc=$?; "
       "done\n"
       "# Requeue only while the task is RUNNING: a signal that comes with Slurm ending the task\n"
       "# (scancel, pre-emption, which requeues by itself, the time limit) is not undone.\n"
       "requeue() {\n"
       "  state=$(scontrol show job \"${SLURM_JOB_ID:-$TASK}\" 2>/dev/null |\n"
       "    grep -o 'JobState=[A-Z_]*' | head -n 1)\n"
       "  state=${state#JobState=}\n"
       "  if [ -n \"$state\" ] && [ \"$state\" != RUNNING ]; then\n"
       "    say \"$1; not requeued: Slurm is ending the task ($state)\"\n"
       "    exit 3\n"
       "  fi\n"
       "  say \"$1; requeueing\"\n"
       "  scontrol requeue \"$TASK\" || say \"scontrol requeue $TASK failed\"\n"
       "  exit 3\n"
       "}\n"
       "case \"$rc\" in\n"
       "  0) say \"job $JOB done\"; exit 0 ;;\n"
       "  3) requeue \"job $JOB stopped after a checkpoint\" ;;\n"
       "  4) say \"job $JOB is being run by another process; left to it\"; exit 0 ;;\n"
       "esac\n"
       "if [ \"$rc\" -gt 128 ]; then\n"
       "  if [ \"$RESTART\" -lt \"$MAX_REQUEUES\" ]; then\n"
       "    requeue \"the worker of job $JOB was killed by signal $((rc - 128))\"\n"
       "  fi\n"
       "  say \"the worker of job $JOB was killed by signal $((rc - 128)) after $RESTART requeues;"
       " giving up\"\n"
       "else\n"
       "  say \"job $JOB failed (exit $rc): see $ROOT/runs/$JOB/log.txt\"\n"
       "fi\n"
       "exit \"$rc\"\n";
  return s.str();
}

std::vector<std::string> slurm_sbatch_argv(const SlurmOptions& o, std::size_t tasks,
                                           int cpus_per_task) {
  std::vector<std::string> a = {"sbatch",
                                "--parsable",
                                "--array=0-" + std::to_string(tasks - 1),
                                "--job-name=" + o.job_name,
                                "--ntasks=1",
                                "--cpus-per-task=" + std::to_string(cpus_per_task),
                                "--requeue",
                                "--open-mode=append",
                                "--output=" + o.output,
                                "--signal=B:TERM@" + std::to_string(o.signal_lead_s)};
  if (!o.partition.empty()) a.push_back("--partition=" + o.partition);
  if (!o.time_limit.empty()) a.push_back("--time=" + o.time_limit);
  if (!o.node.empty()) a.push_back("--nodelist=" + o.node);
  a.insert(a.end(), o.sbatch_args.begin(), o.sbatch_args.end());
  return a;
}

SlurmArray submit_slurm_array(const SlurmOptions& o,
                              const std::vector<config::ParsedManifest>& manifests, bool dry_run) {
  if (manifests.empty()) throw InputError("spoutdem slurm", "", "no manifest given");
  if (o.max_requeues < 0) throw InputError("--max-requeues", "", "must be 0 or more");
  if (o.signal_lead_s < 0) throw InputError("--signal-lead", "", "must be 0 or more seconds");
  std::set<std::string> ids;
  for (const auto& m : manifests) {
    check_job(m);
    if (!ids.insert(m.config.id).second)
      throw InputError("spoutdem slurm", m.config.id, "two manifests of the sweep have this id");
  }
  if (!dry_run && o.node.empty()) {
    const auto nodes = cluster_nodes(o);
    if (nodes.size() > 1)
      throw InputError(
          "--node", "",
          "the cluster has " + std::to_string(nodes.size()) +
              " nodes; name the one host the array runs on with --node (the catalogue is one "
              "SQLite file in WAL mode, which only processes on one host may write at a time)");
  }
  SlurmArray a;
  int cpus = 1;  // each task's cores: the most threads a manifest of the array asks for
  {
    // A dry run writes nothing, not even an empty catalogue.
    const fs::path db = catalog::Catalog::default_path(o.root);
    if (!dry_run) fs::create_directories(o.root);
    std::optional<catalog::Catalog> cat;
    if (!dry_run || fs::exists(db)) cat.emplace(db);
    for (const auto& m : manifests) {
      const auto row = cat ? cat->job(m.config.id) : std::nullopt;
      if (row &&
          (row->state == catalog::JobState::done || row->state == catalog::JobState::failed)) {
        if (row->manifest_sha256 != m.sha256)
          throw InputError(catalog::Catalog::default_path(o.root).string(), m.config.id,
                           "the catalogue holds another manifest under this id; use another id");
        a.skipped.push_back(m.config.id + ": " + std::string(catalog::to_string(row->state)));
        continue;
      }
      if (!dry_run) submit_job(m, o.root);
      a.job_ids.push_back(m.config.id);
      cpus = std::max(cpus, m.config.numerics.threads);
    }
  }
  if (a.job_ids.empty()) return a;
  a.script = slurm_batch_script(o, a.job_ids);
  a.sbatch_argv = slurm_sbatch_argv(o, a.job_ids.size(), cpus);
  if (dry_run) return a;
  const auto r = run_program(a.sbatch_argv, a.script);
  if (r.status != 0)
    throw RuntimeError(describe_failure(a.sbatch_argv, r) +
                       " (the jobs stay queued in the catalogue: submit again, or run a worker)");
  a.array_id = trim(r.out.substr(0, r.out.find(';')));  // --parsable: "id[;cluster]"
  if (a.array_id.empty() || a.array_id.find_first_not_of("0123456789") != std::string::npos)
    throw RuntimeError("sbatch printed no job id: " + trim(r.out));
  return a;
}

}  // namespace spoutdem::worker
