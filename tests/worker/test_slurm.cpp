// `spoutdem slurm` (docs/service.md#slurm). Two kinds of test:
// - SlurmScript: the batch script that `spoutdem slurm --dry-run` prints, run by bash with fake
//   `scontrol` and worker programs: which exit of the worker requeues the task and which does not,
//   and that the batch shell passes SIGTERM on to the worker. No Slurm needed.
// - Slurm: a real single-node Slurm (tools/slurm-single-node.sh: slurmctld, slurmd, munge from
//   Debian) started by each test and stopped by the daemons' ids at its end; the array's jobs
//   must end as the same jobs run by a local worker do, bit for bit, also across a SIGTERM and a
//   SIGKILL of a task. Skipped where the test is not root (Slurm cannot be started); CI is root.
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <ctime>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <thread>

#include "service_helpers.hpp"

namespace fs = std::filesystem;
using namespace spoutdem;
using namespace spoutdem::testutil;

namespace {

void make_executable(const fs::path& p, const std::string& text) {
  write_file(p, text);
  fs::permissions(p, fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec);
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

// ---------------------------------------------------------------------------------------------
// The batch script with fake programs.

/// A scratch folder with a fake worker (what it does is $FAKE_MODE: exitN, kill, term) and a fake
/// scontrol on PATH, both recording their arguments in the folder.
class SlurmScript : public ::testing::Test {
 protected:
  void SetUp() override {
    fs::create_directories(bin());
    make_executable(fake_worker(), R"(#!/bin/bash
echo "$@" > "$FAKE_DIR/args"
case "$FAKE_MODE" in
  exit*) exit "${FAKE_MODE#exit}" ;;
  kill) kill -KILL $$ ;;
  term)
    trap 'echo term > "$FAKE_DIR/got"; sleep 0.3; exit 3' TERM
    echo ready > "$FAKE_DIR/ready"
    while :; do sleep 0.05; done ;;
esac
)");
    // scontrol: `show job` answers $FAKE_STATE (default RUNNING), `requeue` is recorded.
    make_executable(bin() / "scontrol", R"(#!/bin/bash
if [ "$1" = show ]; then echo "   JobState=${FAKE_STATE:-RUNNING} Reason=None"; exit 0; fi
echo "$@" >> "$FAKE_DIR/scontrol"
)");
    const auto r =
        cli({"slurm", (dir_.path() / "root").string(), service_manifest("worker-1.json").string(),
             service_manifest("worker-2.json").string(), "--dry-run", "--executable",
             fake_worker().string(), "--max-requeues", "2", "--lock-wait", "7"});
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const auto first = r.output.find('\n');
    const auto end = r.output.rfind("SCRIPT\n");
    ASSERT_NE(first, std::string::npos);
    ASSERT_NE(end, std::string::npos);
    command_ = r.output.substr(0, first);
    write_file(script(), r.output.substr(first + 1, end - first - 1));
  }

  fs::path bin() const { return dir_.path() / "bin"; }
  fs::path fake_worker() const { return dir_.path() / "fake-worker"; }
  fs::path script() const { return dir_.path() / "task.sh"; }

  /// The environment and bash running the script as task 1 of array 77 after `restarts`.
  std::vector<std::string> task(const std::string& mode, int restarts,
                                const std::string& state = "RUNNING") const {
    return {"/usr/bin/env",
            "FAKE_DIR=" + dir_.path().string(),
            "FAKE_MODE=" + mode,
            "FAKE_STATE=" + state,
            "PATH=" + bin().string() + ":/usr/bin:/bin",
            "SLURM_ARRAY_JOB_ID=77",
            "SLURM_ARRAY_TASK_ID=1",
            "SLURM_RESTART_COUNT=" + std::to_string(restarts),
            "/bin/bash",
            script().string()};
  }
  std::string recorded(const std::string& name) const {
    const fs::path p = dir_.path() / name;
    return fs::exists(p) ? read_file(p) : std::string();
  }

  TempDir dir_{"spoutdem-slurm-script"};
  std::string command_;
};

TEST_F(SlurmScript, TheSbatchCommandAsksForARequeueableArrayWithAWarningSignal) {
  for (const char* arg : {"--array=0-1", "--requeue", "--open-mode=append", "--signal=B:TERM@120",
                          "--cpus-per-task=1", "--ntasks=1", "--parsable"})
    EXPECT_NE(command_.find(arg), std::string::npos) << arg << " missing from: " << command_;
  // A dry run queues nothing and writes nothing.
  EXPECT_FALSE(fs::exists(dir_.path() / "root"));
}

TEST_F(SlurmScript, TaskOneRunsTheSecondJobAndADoneJobEndsTheTask) {
  const auto r = run_process(task("exit0", 0));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  const std::string args = recorded("args");
  EXPECT_NE(args.find("worker --root " + (dir_.path() / "root").string() + " --job w2"),
            std::string::npos)
      << args;
  EXPECT_NE(args.find("--lock-wait 7"), std::string::npos) << args;
  EXPECT_NE(args.find("--name slurm:77_1@"), std::string::npos) << args;
  EXPECT_EQ(recorded("scontrol"), "");
}

TEST_F(SlurmScript, AStoppedWorkerRequeuesTheTask) {
  const auto r = run_process(task("exit3", 0));
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_EQ(recorded("scontrol"), "requeue 77_1\n");
  EXPECT_NE(r.output.find("stopped after a checkpoint; requeueing"), std::string::npos) << r.output;
}

TEST_F(SlurmScript, AStopWhileSlurmEndsTheTaskIsNotUndone) {
  // scancel (without --batch --signal) and pre-emption end the job: it is COMPLETING, not
  // RUNNING, when the worker has checkpointed. A cancelled task stays cancelled; a pre-empted one
  // is requeued by Slurm itself.
  const auto stopped = run_process(task("exit3", 0, "COMPLETING"));
  EXPECT_EQ(stopped.exit_code, 3) << stopped.output;
  const auto killed = run_process(task("kill", 0, "CANCELLED"));
  EXPECT_EQ(killed.exit_code, 3) << killed.output;
  EXPECT_EQ(recorded("scontrol"), "");
  EXPECT_NE(stopped.output.find("not requeued: Slurm is ending the task (COMPLETING)"),
            std::string::npos)
      << stopped.output;
}

TEST_F(SlurmScript, AKilledWorkerRequeuesTheTaskUpToTheLimit) {
  const auto again = run_process(task("kill", 1));
  EXPECT_EQ(again.exit_code, 3) << again.output;
  EXPECT_EQ(recorded("scontrol"), "requeue 77_1\n");
  EXPECT_NE(again.output.find("killed by signal 9; requeueing"), std::string::npos) << again.output;
  fs::remove(dir_.path() / "scontrol");
  const auto last = run_process(task("kill", 2));  // --max-requeues 2 reached
  EXPECT_EQ(last.exit_code, 137) << last.output;
  EXPECT_EQ(recorded("scontrol"), "");
  EXPECT_NE(last.output.find("giving up"), std::string::npos) << last.output;
}

TEST_F(SlurmScript, AFailedJobAndABusyJobAreNotRequeued) {
  const auto failed = run_process(task("exit1", 0));
  EXPECT_EQ(failed.exit_code, 1) << failed.output;
  EXPECT_NE(failed.output.find("runs/w2/log.txt"), std::string::npos) << failed.output;
  const auto busy = run_process(task("exit4", 0));
  EXPECT_EQ(busy.exit_code, 0) << busy.output;
  EXPECT_EQ(recorded("scontrol"), "");
}

TEST_F(SlurmScript, TheBatchShellPassesSigtermToTheWorkerAndRequeues) {
  // The time limit's --signal=B:TERM and `scancel --batch` reach the batch shell.
  const pid_t pid = spawn_process(task("term", 0), dir_.path() / "task.log");
  for (int i = 0; i < 600 && recorded("ready").empty(); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  ASSERT_EQ(recorded("ready"), "ready\n");
  ::kill(pid, SIGTERM);
  const auto r = wait_process(pid);
  EXPECT_EQ(r.exit_code, 3) << read_file(dir_.path() / "task.log");
  EXPECT_EQ(recorded("got"), "term\n");  // the worker got it and stopped with status 3
  EXPECT_EQ(recorded("scontrol"), "requeue 77_1\n");
}

TEST_F(SlurmScript, SubmissionNamesTheHostOnSeveralNodesAndSbatchFailures) {
  // Fake sinfo (two nodes) and sbatch (records its arguments and the script, answers
  // "4242;ci" as --parsable does, or fails as sbatch does with FAKE_SBATCH_FAIL=1).
  make_executable(bin() / "sinfo", "#!/bin/bash\nprintf 'n1\\nn2\\n'\n");
  make_executable(bin() / "sbatch", R"(#!/bin/bash
echo "$@" > "$FAKE_DIR/sbatch-args"
cat > "$FAKE_DIR/sbatch-script"
if [ "${FAKE_SBATCH_FAIL:-0}" = 1 ]; then
  echo "sbatch: error: Batch job submission failed: Invalid partition name specified" >&2; exit 1
fi
echo "4242;ci"
)");
  const fs::path root = dir_.path() / "root";
  auto slurm = [&](std::vector<std::string> extra, bool fail) {
    std::vector<std::string> argv = {"/usr/bin/env",
                                     "FAKE_DIR=" + dir_.path().string(),
                                     "FAKE_SBATCH_FAIL=" + std::string(fail ? "1" : "0"),
                                     "PATH=" + bin().string() + ":/usr/bin:/bin",
                                     spoutdem_binary().string(),
                                     "slurm",
                                     root.string(),
                                     service_manifest("worker-1.json").string(),
                                     service_manifest("worker-2.json").string()};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return run_process(argv);
  };
  const auto no_host = slurm({}, false);
  EXPECT_EQ(no_host.exit_code, 2) << no_host.output;
  EXPECT_NE(no_host.output.find("--node"), std::string::npos) << no_host.output;
  EXPECT_NE(no_host.output.find("WAL"), std::string::npos) << no_host.output;
  EXPECT_FALSE(fs::exists(root)) << "a refused sweep wrote into the root";

  const auto failed =
      slurm({"--node", "n1", "--cpus-per-task", "2", "--partition", "nosuch"}, true);
  EXPECT_EQ(failed.exit_code, 1) << failed.output;
  EXPECT_NE(failed.output.find("Invalid partition name specified"), std::string::npos)
      << failed.output;
  EXPECT_NE(failed.output.find("the jobs stay queued"), std::string::npos) << failed.output;

  const auto ok = slurm({"--node", "n1", "--cpus-per-task", "2", "--time", "1:00:00"}, false);
  ASSERT_EQ(ok.exit_code, 0) << ok.output;
  EXPECT_NE(ok.output.find("submitted array job 4242 (2 tasks)"), std::string::npos) << ok.output;
  EXPECT_NE(ok.output.find("4242_1  w2"), std::string::npos) << ok.output;
  const std::string args = recorded("sbatch-args");
  for (const char* a : {"--nodelist=n1", "--cpus-per-task=2", "--time=1:00:00", "--array=0-1"})
    EXPECT_NE(args.find(a), std::string::npos) << a << " missing from: " << args;
  EXPECT_NE(recorded("sbatch-script").find("JOBS=(w1 w2)"), std::string::npos);
  // Both queued, with the task's cores as the manifest's threads (the bits of a 2-thread run).
  const auto q =
      cli({"query", "--root", root.string(), "--csv",
           // NOLINTNEXTLINE(bugprone-suspicious-missing-comma): one statement over two literals
           "SELECT job_id, state, json_extract(manifest_json, '$.numerics.threads') AS threads "
           "FROM jobs ORDER BY job_id"});
  EXPECT_EQ(q.output, "job_id,state,threads\nw1,queued,2\nw2,queued,2\n");
}

// ---------------------------------------------------------------------------------------------
// A real single-node Slurm.

fs::path cluster_script() {
  return source_dir() / "tools" / "slurm-single-node.sh";
}

/// squeue/scancel/... through env, so that PATH finds them.
ProcessResult slurm_cmd(std::vector<std::string> args) {
  args.insert(args.begin(), "/usr/bin/env");
  return run_process(args);
}

bool alive(pid_t pid) {
  if (::kill(pid, 0) != 0) return false;
  std::string stat;
  try {
    stat = read_file("/proc/" + std::to_string(pid) + "/stat");
  } catch (const std::exception&) {
    return false;  // it ended between the two looks
  }
  const auto close = stat.rfind(')');
  return close == std::string::npos || stat.substr(close + 2, 1) != "Z";
}

/// The pids of live processes whose command line contains `text`.
std::vector<pid_t> processes_mentioning(const std::string& text) {
  std::vector<pid_t> out;
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string name = e.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::string cmd;
    try {
      cmd = read_file(e.path() / "cmdline");
    } catch (const std::exception&) {
      continue;
    }
    for (char& c : cmd)
      if (c == '\0') c = ' ';
    const pid_t pid = std::stoi(name);
    if (pid != ::getpid() && cmd.find(text) != std::string::npos && alive(pid)) out.push_back(pid);
  }
  return out;
}

/// Seconds since the epoch of "spoutdem-slurm 2026-12-18T17:55:29.586133828Z task ..." lines
/// that contain `what` (in order).
std::vector<double> stamps(const std::string& log, const std::string& what) {
  std::vector<double> out;
  std::istringstream in(log);
  const std::regex re(R"(^spoutdem-slurm (\d+)-(\d+)-(\d+)T(\d+):(\d+):(\d+)\.(\d+)Z )");
  for (std::string line; std::getline(in, line);) {
    std::smatch m;
    if (line.find(what) == std::string::npos || !std::regex_search(line, m, re)) continue;
    std::tm tm{};
    tm.tm_year = std::stoi(m[1]) - 1900;
    tm.tm_mon = std::stoi(m[2]) - 1;
    tm.tm_mday = std::stoi(m[3]);
    tm.tm_hour = std::stoi(m[4]);
    tm.tm_min = std::stoi(m[5]);
    tm.tm_sec = std::stoi(m[6]);
    out.push_back(static_cast<double>(::timegm(&tm)) + std::stod("0." + m[7].str()));
  }
  return out;
}

class Slurm : public ::testing::Test {
 protected:
  void SetUp() override {
    if (::geteuid() != 0)
      GTEST_SKIP() << "not root: a single-node Slurm (slurmctld, slurmd, munge) cannot be started "
                      "here; CI runs these tests as root";
    const auto r = run_process({"/bin/bash", cluster_script().string(), "start"});
    ASSERT_EQ(r.exit_code, 0) << "cannot start Slurm: " << r.output;
    started_ = true;
    std::istringstream pids(read_file("/var/run/slurm-single-node/pids"));
    std::string name;
    for (pid_t pid; pids >> name >> pid;) daemons_.emplace_back(name, pid);
  }

  void TearDown() override {
    if (!started_) return;
    const auto r = run_process({"/bin/bash", cluster_script().string(), "stop"});
    EXPECT_EQ(r.exit_code, 0) << r.output;
    for (const auto& [name, pid] : daemons_)
      EXPECT_FALSE(alive(pid)) << name << " (pid " << pid << ") still runs after the test";
    EXPECT_TRUE(processes_mentioning(dir_.path().string()).empty())
        << "a process of this test still runs";
  }

  fs::path root() const { return dir_.path() / "root"; }
  fs::path logs() const { return dir_.path() / "logs"; }
  fs::path ref() const { return dir_.path() / "ref"; }

  /// `spoutdem slurm` into root(); returns the array id.
  std::string submit(const std::vector<std::string>& manifests,
                     const std::vector<std::string>& sets = {}) {
    fs::create_directories(logs());
    std::vector<std::string> args = {"slurm", root().string()};
    for (const auto& m : manifests) args.push_back(service_manifest(m).string());
    for (const auto& s : sets) args.insert(args.end(), {"--set", s});
    args.insert(args.end(), {"--output", (logs() / "slurm-%A_%a.out").string()});
    submitted_at_ = std::chrono::system_clock::now();
    const auto r = cli(args);
    EXPECT_EQ(r.exit_code, 0) << r.output;
    std::smatch m;
    EXPECT_TRUE(std::regex_search(r.output, m, std::regex(R"(submitted array job (\d+) )")))
        << r.output;
    return m.size() > 1 ? m[1].str() : std::string();
  }

  /// Waits until the array has left the queue (a guard against a hang, not a speed bound).
  void wait_until_gone(const std::string& array) {
    for (int i = 0; i < 1200; ++i) {
      const auto q = slurm_cmd({"squeue", "-h", "-j", array, "-o", "%i %T"});
      if (q.exit_code != 0 || q.output.find_first_not_of(" \n") == std::string::npos) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(500));
    }
    ADD_FAILURE() << "array " << array
                  << " still queued after 600 s: " << slurm_cmd({"squeue"}).output;
  }

  /// Waits until the run has checkpointed and its status says time_s >= t.
  void wait_until_time(const std::string& job, double t) {
    const fs::path run = root() / "runs" / job;
    for (int i = 0; i < 1200; ++i) {
      try {
        const auto st = nlohmann::json::parse(read_file(run / "status.json"));
        if (st.value("time_s", 0.0) >= t && !newest_checkpoint(run).empty()) return;
      } catch (const std::exception&) {
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    ADD_FAILURE() << job << " never reached t = " << t << " s";
  }

  std::string task_log(const std::string& array, int task) const {
    const fs::path p = logs() / ("slurm-" + array + "_" + std::to_string(task) + ".out");
    return fs::exists(p) ? read_file(p) : std::string();
  }

  /// The same manifests run by `spoutdem run` in ref() (a local run).
  void run_locally(const std::string& manifest, const std::vector<std::string>& sets = {}) {
    std::vector<std::string> args = {"run", service_manifest(manifest).string(), "--root",
                                     ref().string()};
    for (const auto& s : sets) args.insert(args.end(), {"--set", s});
    const auto r = cli(args);
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }

  /// Final state and every catalogue row of `job` equal in root() and ref().
  void expect_same_as_local(const std::string& job) {
    SCOPED_TRACE(job);
    const auto a = checkpoint::read_checkpoint(newest_checkpoint(ref() / "runs" / job), "");
    const auto b = checkpoint::read_checkpoint(newest_checkpoint(root() / "runs" / job), "");
    expect_same_state(a, b);
    for (const auto& [table, key] : std::vector<std::pair<std::string, std::string>>{
             {"particles", "particle_id"},
             {"psd_samples", "sample_index"},
             {"growth_events", "event_id"},
             {"liquid_balance", "sample_index, nozzle"}})
      expect_same_rows(rows(ref(), table, job, key), rows(root(), table, job, key), table);
    const auto state = cli({"query", "--root", root().string(), "--csv",
                            "SELECT state, worker FROM jobs WHERE job_id = '" + job + "'"});
    EXPECT_NE(state.output.find("done,slurm:"), std::string::npos) << state.output;
  }

  /// Requeue-to-resume: from the task's "requeueing" line to its next start.
  void report_requeue(const std::string& log) {
    const auto requeued = stamps(log, "requeueing");
    const auto started = stamps(log, ", start ");
    ASSERT_EQ(requeued.size(), 1u) << log;
    ASSERT_EQ(started.size(), 2u) << log;
    const double s = started[1] - requeued[0];
    std::printf("requeue-to-resume %.2f s\n", s);
    RecordProperty("requeue_to_resume_s", std::to_string(s));
  }

  TempDir dir_{"spoutdem-slurm"};
  bool started_ = false;
  std::vector<std::pair<std::string, pid_t>> daemons_;
  std::chrono::system_clock::time_point submitted_at_;
};

TEST_F(Slurm, AnArrayOfFourJobsEndsWithEachDoneOnceAsALocalWorkerRunsThem) {
  const std::vector<std::string> manifests = {"worker-1.json", "worker-2.json", "worker-3.json",
                                              "sprayed.json"};
  const std::vector<std::string> jobs = {"w1", "w2", "w3", "sprayed"};
  const std::string array = submit(manifests);
  ASSERT_FALSE(array.empty());
  // The reference: the same four by one local worker while the array runs.
  for (const auto& m : manifests)
    ASSERT_EQ(cli({"submit", service_manifest(m).string(), "--root", ref().string()}).exit_code, 0);
  const auto local = cli({"worker", "--root", ref().string(), "--until-idle"});
  ASSERT_EQ(local.exit_code, 0) << local.output;
  wait_until_gone(array);

  for (std::size_t i = 0; i < jobs.size(); ++i) {
    const std::string log = task_log(array, static_cast<int>(i));
    EXPECT_EQ(count(log, "task " + array + "_" + std::to_string(i) + ": job " + jobs[i] + " on "),
              1u)
        << log;
    EXPECT_EQ(count(log, "job " + jobs[i] + " done"), 1u) << log;
    const std::string run_log = read_file(root() / "runs" / jobs[i] / "log.txt");
    EXPECT_EQ(count(run_log, "fresh start"), 1u) << run_log;  // run once
    EXPECT_EQ(count(run_log, "resuming"), 0u) << run_log;
    expect_same_as_local(jobs[i]);
  }
  const auto st =
      nlohmann::json::parse(cli({"status", "--root", root().string(), "--json"}).output);
  ASSERT_EQ(st.size(), 4u);
  for (const auto& j : st) EXPECT_EQ(j["state"], "done") << j.dump();
  // Nothing in the root that the worker protocol does not know.
  for (const auto& e : fs::directory_iterator(root())) {
    const std::string name = e.path().filename().string();
    EXPECT_TRUE(name == "runs" || name.rfind("catalog.sqlite", 0) == 0) << name;
  }
  const auto first = stamps(task_log(array, 0), ", start 0");
  if (!first.empty())
    std::printf("submission-to-start %.2f s\n",
                first[0] - std::chrono::duration<double>(submitted_at_.time_since_epoch()).count());
}

TEST_F(Slurm, ATaskStoppedBySigtermIsRequeuedAndEndsAsTheUninterruptedRun) {
  const std::vector<std::string> sets = {"/run/end_time_s=0.3"};
  const std::string array = submit({"sprayed.json"}, sets);
  ASSERT_FALSE(array.empty());
  wait_until_time("sprayed", 0.04);
  // What pre-emption, the time limit's warning and `scancel --batch --signal=TERM` deliver.
  const auto c = slurm_cmd({"scancel", "--batch", "--signal=TERM", array + "_0"});
  ASSERT_EQ(c.exit_code, 0) << c.output;
  run_locally("sprayed.json", sets);
  wait_until_gone(array);
  const std::string log = task_log(array, 0);
  EXPECT_NE(log.find("job sprayed stopped after a checkpoint; requeueing"), std::string::npos)
      << log;
  EXPECT_NE(log.find("job sprayed done"), std::string::npos) << log;
  const std::string run_log = read_file(root() / "runs" / "sprayed" / "log.txt");
  EXPECT_EQ(count(run_log, "resuming from"), 1u) << run_log;
  report_requeue(log);
  expect_same_as_local("sprayed");
}

TEST_F(Slurm, ATaskOnANodeThatFailsIsRequeuedBySlurmAndEndsAsTheUninterruptedRun) {
  const std::vector<std::string> sets = {"/run/end_time_s=0.3"};
  const std::string array = submit({"sprayed.json"}, sets);
  ASSERT_FALSE(array.empty());
  wait_until_time("sprayed", 0.04);
  // The node marked down, as slurmctld does when a node stops answering: Slurm kills the job
  // and, the task being --requeue, queues it again; the node returns to service
  // (ReturnToService=2) and the task resumes there.
  const auto down = slurm_cmd({"scontrol", "update", "NodeName=localhost", "State=DOWN",
                               "Reason=spoutdem-node-failure-test"});
  ASSERT_EQ(down.exit_code, 0) << down.output;
  run_locally("sprayed.json", sets);
  (void)slurm_cmd({"scontrol", "update", "NodeName=localhost", "State=RESUME"});
  wait_until_gone(array);
  const std::string log = task_log(array, 0);
  EXPECT_NE(log.find("NODE FAILURE"), std::string::npos) << log;
  EXPECT_NE(log.find("not requeued: Slurm is ending the task"), std::string::npos)
      << log;  // Slurm requeues it, the script does not do it twice
  EXPECT_EQ(count(log, ", start "), 2u) << log;
  EXPECT_NE(log.find("job sprayed done"), std::string::npos) << log;
  const std::string run_log = read_file(root() / "runs" / "sprayed" / "log.txt");
  EXPECT_EQ(count(run_log, "resuming from"), 1u) << run_log;
  expect_same_as_local("sprayed");
}

TEST_F(Slurm, APlainScancelEndsTheTaskAndLeavesTheJobResumable) {
  const std::string array = submit({"sprayed.json"}, {"/run/end_time_s=0.3"});
  ASSERT_FALSE(array.empty());
  wait_until_time("sprayed", 0.04);
  const auto c = slurm_cmd({"scancel", array + "_0"});
  ASSERT_EQ(c.exit_code, 0) << c.output;
  wait_until_gone(array);
  const std::string log = task_log(array, 0);
  EXPECT_EQ(count(log, ", start "), 1u) << log;  // not requeued
  EXPECT_NE(log.find("not requeued: Slurm is ending the task"), std::string::npos) << log;
  const auto state = cli({"query", "--root", root().string(), "--csv",
                          "SELECT state FROM jobs WHERE job_id = 'sprayed'"});
  EXPECT_NE(state.output.find("interrupted"), std::string::npos) << state.output;
  EXPECT_FALSE(newest_checkpoint(root() / "runs" / "sprayed").empty());
}

TEST_F(Slurm, ATaskWhoseWorkerIsKilledIsRequeuedAndEndsAsTheUninterruptedRun) {
  const std::vector<std::string> sets = {"/run/end_time_s=0.3"};
  const std::string array = submit({"sprayed.json"}, sets);
  ASSERT_FALSE(array.empty());
  wait_until_time("sprayed", 0.04);
  // SIGKILL, as the out-of-memory killer does: no checkpoint, no catalogue commit.
  const auto workers = processes_mentioning(root().string() + " --job sprayed");
  ASSERT_EQ(workers.size(), 1u);
  ::kill(workers[0], SIGKILL);
  run_locally("sprayed.json", sets);
  wait_until_gone(array);
  const std::string log = task_log(array, 0);
  EXPECT_NE(log.find("killed by signal 9; requeueing"), std::string::npos) << log;
  EXPECT_NE(log.find("job sprayed done"), std::string::npos) << log;
  const std::string run_log = read_file(root() / "runs" / "sprayed" / "log.txt");
  EXPECT_EQ(count(run_log, "resuming from"), 1u) << run_log;
  report_requeue(log);
  expect_same_as_local("sprayed");
}

}  // namespace
