// End-to-end acceptance of the service spine (issue 2), through the real executable:
// kill -9 at random moments then resume == uninterrupted run, bit for bit (final checkpoint and
// every catalogue row); SIGTERM gives exit 3 and a resumable run; a truncated newest checkpoint
// falls back to the previous one with the same final result; two workers run four jobs exactly
// once each, also when one dies; unwritable and full output locations fail clearly with earlier
// checkpoints intact.
#include <signal.h>
#include <sys/mount.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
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

/// Waits (polling, up to a minute) until the run folder holds at least n checkpoints, so that a
/// signal sent next lands mid-run whatever the machine's load. Returns whether they appeared.
bool wait_for_checkpoints(const fs::path& run, std::size_t n) {
  const auto deadline = Clock::now() + std::chrono::seconds(60);
  while (Clock::now() < deadline) {
    if (checkpoint::list_checkpoints(run / "checkpoints").size() >= n) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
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
void expect_resume_bit_for_bit(const std::string& name, const std::vector<std::string>& sets = {}) {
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
