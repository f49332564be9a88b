// End-to-end acceptance of the service spine (issue 2), through the real executable:
// kill -9 at random moments then resume == uninterrupted run, bit for bit (final checkpoint and
// every catalogue row); SIGTERM gives exit 3 and a resumable run; a truncated newest checkpoint
// falls back to the previous one with the same final result; two workers run four jobs exactly
// once each, also when one dies; unwritable and full output locations fail clearly with earlier
// checkpoints intact; a NaN or an overlap injected mid-run stops the run with the last good state
// written bit for bit under checkpoints/failed_<step>.h5 and the rows up to it committed.
#include <signal.h>
#include <sys/mount.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <random>
#include <thread>

#include "worker/service_helpers.hpp"

using namespace spoutdem;
using namespace spoutdem::testutil;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

/// The uninterrupted reference run of resume.json, computed once for the whole suite.
struct Reference {
  TempDir dir{"spoutdem-ref"};
  double wall_s = 0.0;
  sim::SimState final_state;
  Reference() {
    const auto t0 = Clock::now();
    const auto r =
        cli({"run", service_manifest("resume.json").string(), "--root", dir.path().string()});
    wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
    EXPECT_EQ(r.exit_code, 0) << r.output;
    final_state =
        checkpoint::read_checkpoint(newest_checkpoint(dir.path() / "runs" / "resume"), "");
  }
};
Reference& reference() {
  static Reference ref;
  return ref;
}

void expect_matches_reference(const fs::path& root) {
  const auto& ref = reference();
  const auto st = checkpoint::read_checkpoint(newest_checkpoint(root / "runs" / "resume"), "");
  expect_same_state(ref.final_state, st);
  expect_same_rows(rows(ref.dir.path(), "psd_samples", "resume", "sample_index"),
                   rows(root, "psd_samples", "resume", "sample_index"), "psd_samples");
  expect_same_rows(rows(ref.dir.path(), "particles", "resume", "particle_id"),
                   rows(root, "particles", "resume", "particle_id"), "particles");
  expect_same_rows(rows(ref.dir.path(), "growth_events", "resume", "event_id"),
                   rows(root, "growth_events", "resume", "event_id"), "growth_events");
}

pid_t start_run(const fs::path& root, const fs::path& log) {
  return spawn_process({spoutdem_binary().string(), "run", service_manifest("resume.json").string(),
                        "--root", root.string()},
                       log);
}

}  // namespace

TEST(Service, KillNineAtRandomMomentsThenResumeIsBitForBit) {
  const auto& ref = reference();
  ASSERT_GT(ref.wall_s, 0.0);
  TempDir root("spoutdem-kill");
  // Fixed seed: the kill moments are random but reproducible. Each lands within the first 70 %
  // of a run's wall time, so every attempt dies mid-run (often mid-checkpoint or mid-commit).
  std::mt19937 gen(20261213);
  std::uniform_real_distribution<double> frac(0.05, 0.7);
  int kills = 0;
  for (int attempt = 0; attempt < 4; ++attempt) {
    // A resumed run only has the rest to do: scale the moment by the fraction still to run.
    const fs::path last = newest_checkpoint(root.path() / "runs" / "resume");
    const double done =
        last.empty() ? 0.0 : checkpoint::read_checkpoint(last, "").time_s / ref.final_state.time_s;
    const pid_t pid = start_run(root.path(), root.path() / "out.log");
    std::this_thread::sleep_for(
        std::chrono::duration<double>(frac(gen) * (1.0 - done) * ref.wall_s));
    ::kill(pid, SIGKILL);
    const auto r = wait_process(pid);
    if (r.signal == SIGKILL) ++kills;
  }
  EXPECT_GE(kills, 3) << "the runs ended before they could be killed; lengthen resume.json";
  const auto r =
      cli({"run", service_manifest("resume.json").string(), "--root", root.path().string()});
  ASSERT_EQ(r.exit_code, 0) << r.output;
  expect_matches_reference(root.path());
}

TEST(Service, SigtermCheckpointsExitsThreeAndResumes) {
  TempDir root("spoutdem-term");
  const fs::path run = root.path() / "runs" / "resume";
  (void)reference();
  const pid_t pid = start_run(root.path(), root.path() / "out.log");
  EXPECT_TRUE(wait_for_checkpoints(run, 1));
  ::kill(pid, SIGTERM);
  const auto r = wait_process(pid);
  ASSERT_EQ(r.exit_code, 3) << read_file(root.path() / "out.log");
  ASSERT_FALSE(newest_checkpoint(run).empty());
  const auto status = nlohmann::json::parse(read_file(run / "status.json"));
  EXPECT_EQ(status["state"], "interrupted");
  const auto st = checkpoint::read_checkpoint(newest_checkpoint(run), "");
  EXPECT_GT(st.step, 0u);
  EXPECT_LT(st.time_s, 0.4);
  const auto r2 = cli({"resume", run.string()});
  ASSERT_EQ(r2.exit_code, 0) << r2.output;
  expect_matches_reference(root.path());
}

TEST(Service, TruncatedNewestCheckpointFallsBackToPrevious) {
  TempDir root("spoutdem-trunc");
  const fs::path run = root.path() / "runs" / "resume";
  (void)reference();
  const pid_t pid = start_run(root.path(), root.path() / "out.log");
  EXPECT_TRUE(wait_for_checkpoints(run, 2));
  ::kill(pid, SIGTERM);
  ASSERT_EQ(wait_process(pid).exit_code, 3);
  const auto all = checkpoint::list_checkpoints(run / "checkpoints");
  ASSERT_GE(all.size(), 2u) << "need two checkpoints to fall back";
  fs::resize_file(all.back(), fs::file_size(all.back()) / 2);
  const auto r =
      cli({"run", service_manifest("resume.json").string(), "--root", root.path().string()});
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("corrupt"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(all[all.size() - 2].filename().string()), std::string::npos) << r.output;
  expect_matches_reference(root.path());
}

TEST(Service, AnotherManifestInTheRunFolderIsRefused) {
  TempDir root("spoutdem-other");
  ASSERT_EQ(cli({"run", service_manifest("worker-1.json").string(), "--root", root.path().string()})
                .exit_code,
            0);
  const auto r = cli({"run", service_manifest("worker-1.json").string(), "--root",
                      root.path().string(), "--set", "/run/seed=99"});
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("another manifest"), std::string::npos) << r.output;
}

TEST(Service, TwoWorkersFourJobsEachRunsExactlyOnce) {
  TempDir root("spoutdem-workers");
  std::vector<std::string> submit = {"submit"};
  for (int i = 1; i <= 4; ++i)
    submit.push_back(service_manifest("worker-" + std::to_string(i) + ".json").string());
  submit.insert(submit.end(), {"--root", root.path().string()});
  ASSERT_EQ(cli(submit).exit_code, 0);
  std::vector<pid_t> pids;
  pids.reserve(2);
  for (int w = 0; w < 2; ++w)
    pids.push_back(spawn_process(
        {spoutdem_binary().string(), "worker", "--root", root.path().string(), "--until-idle"},
        root.path() / ("worker" + std::to_string(w) + ".log")));
  for (pid_t p : pids) EXPECT_EQ(wait_process(p).exit_code, 0);
  const auto jobs = catalog::query_readonly(catalog::Catalog::default_path(root.path()),
                                            "SELECT job_id, state FROM jobs ORDER BY job_id");
  ASSERT_EQ(jobs.rows.size(), 4u);
  for (int i = 1; i <= 4; ++i) {
    EXPECT_EQ(std::get<std::string>(jobs.rows[i - 1][1]), "done");
    const std::string log = read_file(root.path() / "runs" / ("w" + std::to_string(i)) / "log.txt");
    std::size_t starts = 0;
    for (std::size_t at = log.find("fresh start"); at != std::string::npos;
         at = log.find("fresh start", at + 1))
      ++starts;
    EXPECT_EQ(starts, 1u) << "job w" << i << " started more than once:\n" << log;
    EXPECT_EQ(log.find("resuming"), std::string::npos) << log;
  }
}

TEST(Service, OrphanedJobOfADeadWorkerIsResumedByAnother) {
  TempDir root("spoutdem-orphan");
  ASSERT_EQ(
      cli({"submit", service_manifest("resume.json").string(), "--root", root.path().string()})
          .exit_code,
      0);
  (void)reference();
  const pid_t a =
      spawn_process({spoutdem_binary().string(), "worker", "--root", root.path().string()},
                    root.path() / "a.log");
  EXPECT_TRUE(wait_for_checkpoints(root.path() / "runs" / "resume", 1));
  ::kill(a, SIGKILL);
  wait_process(a);
  const auto b = cli({"worker", "--root", root.path().string(), "--until-idle"});
  ASSERT_EQ(b.exit_code, 0) << b.output;
  EXPECT_NE(b.output.find("resuming"), std::string::npos) << b.output;
  expect_matches_reference(root.path());
}

TEST(Service, UnwritableRootFailsClearly) {
  TempDir dir("spoutdem-unwritable");
  write_file(dir.path() / "afile", "x");
  const auto r = cli({"run", service_manifest("worker-1.json").string(), "--root",
                      (dir.path() / "afile" / "root").string()});
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("afile"), std::string::npos) << r.output;
}

TEST(Service, FullDiskFailsClearlyAndKeepsEarlierCheckpoints) {
  if (::geteuid() != 0) GTEST_SKIP() << "needs root to mount a tmpfs";
  TempDir dir("spoutdem-full");
  // ~0.5 MB per checkpoint of 5000 particles; 2 MB holds the catalogue, the log and a few.
  if (::mount("tmpfs", dir.path().c_str(), "tmpfs", 0, "size=2m") != 0)
    GTEST_SKIP() << "tmpfs mount not permitted here";
  struct Unmount {
    fs::path p;
    ~Unmount() { ::umount2(p.c_str(), MNT_DETACH); }
  } unmount{dir.path()};
  const auto r =
      cli({"run", service_manifest("disk.json").string(), "--root", dir.path().string()});
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_TRUE(r.output.find("No space left") != std::string::npos ||
              r.output.find("cannot write") != std::string::npos)
      << r.output;
  const auto all = checkpoint::list_checkpoints(dir.path() / "runs" / "disk" / "checkpoints");
  ASSERT_GE(all.size(), 1u) << r.output;
  for (const auto& c : all) EXPECT_NO_THROW(checkpoint::read_checkpoint(c, "")) << c;
  for (const auto& e : fs::directory_iterator(dir.path() / "runs" / "disk" / "checkpoints"))
    EXPECT_EQ(e.path().extension(), ".h5") << "temporary left behind: " << e.path();
}

namespace {

/// Runs `name`.json uninterrupted in one root and, in another, SIGKILL after the first
/// checkpoint, SIGTERM after a later one, then `resume`; the final states (particles, scalars
/// and gas arrays) and the psd_samples rows must be equal bit for bit. `sets` are --set
/// overrides given to both runs (the run folder's manifest keeps them for the resume).
void expect_resume_bit_for_bit(const std::string& name, const std::vector<std::string>& sets = {},
                               const std::function<void(const fs::path& run)>& check = {}) {
  const fs::path manifest = service_manifest(name + ".json");
  TempDir ref("spoutdem-" + name + "-ref"), root("spoutdem-" + name);
  std::vector<std::string> ref_args = {"run", manifest.string(), "--root", ref.path().string()};
  for (const auto& s : sets) ref_args.insert(ref_args.end(), {"--set", s});
  const auto first = cli(ref_args);
  ASSERT_EQ(first.exit_code, 0) << first.output;
  const fs::path run = root.path() / "runs" / name;
  std::vector<std::string> argv = {spoutdem_binary().string(), "run", manifest.string(), "--root",
                                   root.path().string()};
  for (const auto& s : sets) argv.insert(argv.end(), {"--set", s});
  pid_t pid = spawn_process(argv, root.path() / "a.log");
  EXPECT_TRUE(wait_for_checkpoints(run, 1));
  ::kill(pid, SIGKILL);
  (void)wait_process(pid);
  const std::size_t have = checkpoint::list_checkpoints(run / "checkpoints").size();
  pid = spawn_process(argv, root.path() / "b.log");
  EXPECT_TRUE(wait_for_checkpoints(run, std::min<std::size_t>(have + 1, 3)));
  ::kill(pid, SIGTERM);
  const auto r = wait_process(pid);
  EXPECT_TRUE(r.exit_code == 3 || r.exit_code == 0) << read_file(root.path() / "b.log");
  const auto done = cli({"resume", run.string()});
  ASSERT_EQ(done.exit_code, 0) << done.output;
  const auto a = checkpoint::read_checkpoint(newest_checkpoint(ref.path() / "runs" / name), "");
  const auto b = checkpoint::read_checkpoint(newest_checkpoint(run), "");
  EXPECT_GT(a.pair_collisions, 0u);
  EXPECT_EQ(a.overlaps_detected, 0u);
  expect_same_state(a, b);
  expect_same_rows(rows(ref.path(), "psd_samples", name, "sample_index"),
                   rows(root.path(), "psd_samples", name, "sample_index"), "psd_samples");
  // Every growth event (all columns) once, none lost; the liquid balance rows likewise.
  expect_same_rows(rows(ref.path(), "growth_events", name, "event_id"),
                   rows(root.path(), "growth_events", name, "event_id"), "growth_events");
  expect_same_rows(rows(ref.path(), "liquid_balance", name, "sample_index, nozzle"),
                   rows(root.path(), "liquid_balance", name, "sample_index, nozzle"),
                   "liquid_balance");
  if (check) check(run);
}

}  // namespace

TEST(Service, CollidingSpheresInAPeriodicBoxResumeBitForBit) {
  // Pair collisions (event engine), periodic x, walls in y and z, TC model. The resumed process
  // builds its neighbour structures anew from the checkpointed state (the uninterrupted one keeps
  // them across steps); neither changes an event, so nothing of them needs saving.
  expect_resume_bit_for_bit("collide");
}

TEST(Service, FluidizedBedWithGasResumesBitForBit) {
  // Two-way coupled gas (velocities, pressure, the previous eps_f and the pressure solver's warm
  // start are in the checkpoint) with pair collisions.
  expect_resume_bit_for_bit("fluidized");
}

TEST(Service, SprayedBedKilledWhileSprayingResumesWithTheSameGrowthEvents) {
  // Droplets airborne at every checkpoint, the nozzle's fractional remainder, the droplet id
  // counter and the growth event id are all state; rows past the newest checkpoint are rolled
  // back and regenerated identically, so the catalogue holds each event exactly once.
  expect_resume_bit_for_bit("sprayed");
  TempDir root("spoutdem-sprayed-count");
  ASSERT_EQ(cli({"run", service_manifest("sprayed.json").string(), "--root", root.path().string()})
                .exit_code,
            0);
  const auto st =
      checkpoint::read_checkpoint(newest_checkpoint(root.path() / "runs" / "sprayed"), "");
  ASSERT_EQ(st.nozzles.size(), 1u);
  EXPECT_GT(st.nozzles.merged[0], 1000u);
  EXPECT_EQ(st.nozzles.injected[0], st.nozzles.merged[0] + st.droplets.size() +
                                        st.nozzles.lost_outlet[0] + st.nozzles.lost_wall[0]);
  const auto events = rows(root.path(), "growth_events", "sprayed", "event_id");
  EXPECT_EQ(events.rows.size(), st.nozzles.merged[0]);
  EXPECT_EQ(st.next_growth_event_id, st.nozzles.merged[0]);
}

TEST(Service, SprayedBedOnTwoThreadsKilledAndResumedIsBitForBit) {
  // numerics.threads = 2: the threaded mapping, exchange, gas predictor and pressure solver
  // partition their work by the thread count only, and the engine's kept neighbour structures
  // are rebuilt anew by the resumed process: the same bits as the uninterrupted 2-thread run.
  expect_resume_bit_for_bit("sprayed", {"/numerics/threads=2"});
}

TEST(Service, SprayedBedOnTwoLanesKilledAndResumedIsBitForBit) {
  // The sprayed bed widened to 0.2 m with 6000 beads and the neighbour lists forced (the
  // automatic choice takes the cell crossings in this dilute bed), so that the collisions run on
  // two lanes (a cut across x, a seventh of the beads near it): gas, collisions on two threads,
  // droplets and growth, killed with SIGKILL and resumed, against the uninterrupted run. The
  // resumed process rebuilds the kept neighbour structures and plans each step's cut afresh from
  // the state; neither changes an event.
  expect_resume_bit_for_bit(
      "sprayed",
      {"/numerics/threads=2", "/vessel/width_m=0.2", "/gas/grid/nx=20", "/particles/count=6000",
       "/particles/insertion/region/max_m=[0.2,0.02,0.08]", "/spray/nozzles/0/position_m/0=0.1",
       "/run/end_time_s=0.05", "/collisions/neighbour_search=neighbour_lists",
       "/numerics/event_lanes=two"},
      [](const fs::path& run) {
        const auto status = nlohmann::json::parse(read_file(run / "status.json"));
        EXPECT_EQ(status["collisions"]["lanes"], 2) << status.dump();
        EXPECT_EQ(status["collisions"]["lanes_redone"], false) << status.dump();
        EXPECT_GT(status["collisions"]["border_events"].get<long>(), 0) << status.dump();
      });
}

namespace {

// The guard tests' scene: the sprayed bed (gas, pair collisions, droplets, growth events and
// every kind of catalogue row) with a flow step of 2^-13 s, so that k dt is exact and a run cut
// at step 99 by /run/end_time_s (99 / 8192 s) takes the very steps of the full run.
const std::string kGuardStep = "/numerics/flow_dt_s=0.0001220703125";

/// The uninterrupted run's state at step 99, the last good state of a fault in step 100, and its
/// root (for the catalogue rows up to it).
struct GuardReference {
  TempDir dir{"spoutdem-guard-ref"};
  sim::SimState at_99;
  GuardReference() {
    const auto r =
        cli({"run", service_manifest("sprayed.json").string(), "--root", dir.path().string(),
             "--set", kGuardStep, "--set", "/run/end_time_s=0.0120849609375"});
    EXPECT_EQ(r.exit_code, 0) << r.output;
    at_99 = checkpoint::read_checkpoint(newest_checkpoint(dir.path() / "runs" / "sprayed"), "");
    EXPECT_EQ(at_99.step, 99u);
  }
};
GuardReference& guard_reference() {
  static GuardReference ref;
  return ref;
}

/// `spoutdem run` of the guard scene in `root` with SPOUTDEM_DEBUG_INJECT_FAULT=`fault`.
ProcessResult run_with_fault(const fs::path& root, const std::string& fault) {
  return run_process({"/usr/bin/env", "SPOUTDEM_DEBUG_INJECT_FAULT=" + fault,
                      spoutdem_binary().string(), "run", service_manifest("sprayed.json").string(),
                      "--root", root.string(), "--set", kGuardStep});
}

/// What every step that fails a guard must leave: exit status 1; the state at the start of the
/// failed step 100 (step 99 of the uninterrupted run, bit for bit) in checkpoints/failed_…99.h5,
/// which no resume reads (the newest checkpoint stays the periodic one of step 82); the job
/// failed with a message (also in log.txt and status.json) that names the step, the time and the
/// file; the catalogue rows of every step up to 99 committed, equal to the uninterrupted run's.
/// Returns the message.
std::string expect_stopped_with_last_good_state(const fs::path& root, const ProcessResult& r) {
  const GuardReference& ref = guard_reference();
  const fs::path run = root / "runs" / "sprayed";
  EXPECT_EQ(r.exit_code, 1) << r.output;
  const fs::path failed = run / "checkpoints" / "failed_000000000099.h5";
  EXPECT_TRUE(fs::exists(failed)) << r.output;
  if (fs::exists(failed)) expect_same_state(ref.at_99, checkpoint::read_checkpoint(failed, ""));
  EXPECT_EQ(newest_checkpoint(run).filename(), "ckpt_000000000082.h5");
  const auto job = catalog::Catalog(catalog::Catalog::default_path(root)).job("sprayed");
  if (!job) {
    ADD_FAILURE() << "no job row";
    return "";
  }
  EXPECT_EQ(job->state, catalog::JobState::failed);
  const std::string& m = job->message;
  for (const std::string part : {"after step 100 (t = 0.0122070312 s", "the step is not taken",
                                 "the last good state (step 99, t = 0.0120849609 s) is in "
                                 "checkpoints/failed_000000000099.h5",
                                 "a resume starts from ckpt_000000000082.h5"})
    EXPECT_NE(m.find(part), std::string::npos) << part << " not in: " << m;
  EXPECT_NE(read_file(run / "log.txt").find("error sprayed: " + m), std::string::npos);
  const auto status = nlohmann::json::parse(read_file(run / "status.json"));
  EXPECT_EQ(status["state"], "failed");
  EXPECT_EQ(status["error"], m);
  EXPECT_EQ(status["step"], 99);
  EXPECT_GT(ref.at_99.next_growth_event_id, 0u);  // growth events up to the fault, each once
  for (const auto& [table, key] :
       {std::pair<std::string, std::string>{"psd_samples", "sample_index"},
        {"growth_events", "event_id"},
        {"liquid_balance", "sample_index, nozzle"}})
    expect_same_rows(rows(ref.dir.path(), table, "sprayed", key), rows(root, table, "sprayed", key),
                     table);
  return m;
}

}  // namespace

TEST(Guards, AnInjectedNonFiniteStateStopsTheRunWithTheLastGoodStateCheckpointed) {
  // Issue 13 item 3: a NaN velocity injected mid-run (SPOUTDEM_DEBUG_INJECT_FAULT=nan@100, after
  // the spray stage of step 100) stops the run with the last good state written and named. A
  // resume starts from the newest periodic checkpoint, not from the failed_ file, and meets the
  // same failure again (armed again here), writing the same last good state.
  TempDir root("spoutdem-guard-nan");
  const std::string m =
      expect_stopped_with_last_good_state(root.path(), run_with_fault(root.path(), "nan@100"));
  const std::uint64_t id = guard_reference().at_99.particles.id[0];
  EXPECT_NE(m.find("particle " + std::to_string(id) + " has a non-finite velocity after step 100"),
            std::string::npos)
      << m;
  const auto again = run_with_fault(root.path(), "nan@100");
  EXPECT_NE(again.output.find("resuming from ckpt_000000000082.h5"), std::string::npos)
      << again.output;
  expect_stopped_with_last_good_state(root.path(), again);
}

TEST(Guards, AnInjectedOverlapStopsTheRunNamingThePair) {
  // SPOUTDEM_DEBUG_INJECT_FAULT=overlap@100 moves the particle at store index 1 onto the one at
  // index 0 before the flight of step 100: the overlap guard stops the run naming the pair, the
  // depth and both positions, with the last good state written as for a NaN.
  TempDir root("spoutdem-guard-overlap");
  const std::string m =
      expect_stopped_with_last_good_state(root.path(), run_with_fault(root.path(), "overlap@100"));
  const auto& ids = guard_reference().at_99.particles.id;
  EXPECT_NE(m.find("particles " + std::to_string(ids[0]) + " and " + std::to_string(ids[1]) +
                   " overlap by "),
            std::string::npos)
      << m;
  EXPECT_NE(m.find("of the smaller diameter (depth "), std::string::npos) << m;
}

TEST(Guards, AMalformedDebugFaultIsRefused) {
  // The debugging variable cannot fault a run by a near miss, nor be ignored: anything but
  // nan@STEP or overlap@STEP (STEP >= 1) is bad input (exit 2) naming the variable.
  TempDir root("spoutdem-guard-typo");
  for (const std::string bad : {"nan", "nan@0", "NaN@5", "overlap@x", "overlap@5 "}) {
    const auto r = run_with_fault(root.path(), bad);
    EXPECT_EQ(r.exit_code, 2) << bad << ": " << r.output;
    EXPECT_NE(r.output.find("SPOUTDEM_DEBUG_INJECT_FAULT: " + bad + ": expected nan@STEP"),
              std::string::npos)
        << r.output;
  }
  EXPECT_FALSE(
      fs::exists(root.path() / "runs" / "sprayed" / "checkpoints" / "ckpt_000000000001.h5"));
}
