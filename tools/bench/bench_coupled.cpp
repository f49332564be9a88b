// The whole coupled step on a real state (issue 5 figures: wall time per simulated second with
// 1 and 2 threads, the timing breakdown, particle-steps and collisions per second). Needs a run
// folder with a checkpoint, named by the environment:
//   SPOUTDEM_BENCH_RUN=ROOT/runs/spout-bed build/bin/bench_coupled
// (for example after `spoutdem run jobs/spout-bed.json --set /run/end_time_s=0.5`). The newest
// checkpoint's state is stepped with the run's manifest, numerics.threads set to the benchmark
// argument; each benchmark runs the same 400 flow steps from the same state
// (SPOUTDEM_BENCH_STEPS=N: N steps instead, for a large bed such as jobs/yue2020.json's;
// SPOUTDEM_BENCH_SET=/pointer=value: one more manifest override).
#include <benchmark/benchmark.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "spoutdem/checkpoint/checkpoint.hpp"
#include "spoutdem/config/manifest.hpp"
#include "spoutdem/sim/simulation.hpp"

namespace {

using namespace spoutdem;
namespace fs = std::filesystem;

void BM_CoupledStep(benchmark::State& st) {
  const char* run = std::getenv("SPOUTDEM_BENCH_RUN");
  if (run == nullptr) {
    st.SkipWithError("set SPOUTDEM_BENCH_RUN to a run folder with a checkpoint");
    return;
  }
  const auto threads = std::to_string(st.range(0));
  // The run's end is pushed out so that a finished run's last state can be stepped on. The run
  // folder's manifest is the resolved one: each nozzle keeps the stop time it had there (a run
  // made with --set /run/end_time_s=1.2 --set /spray/nozzles/0/stop_time_s=2.2 still sprays).
  std::vector<config::Override> set{config::Override{"/numerics/threads", threads},
                                    config::Override{"/run/end_time_s", "1000"}};
  // SPOUTDEM_BENCH_SET=/pointer=value: one more override (a search parameter, for example).
  if (const char* e = std::getenv("SPOUTDEM_BENCH_SET")) {
    const std::string kv = e;
    const auto eq = kv.find('=');
    if (eq == std::string::npos) {
      st.SkipWithError("SPOUTDEM_BENCH_SET must be /pointer=value");
      return;
    }
    set.push_back(config::Override{kv.substr(0, eq), kv.substr(eq + 1)});
  }
  const auto m = config::load_manifest(fs::path(run) / "manifest.json", set);
  const auto all = checkpoint::list_checkpoints(fs::path(run) / "checkpoints");
  if (all.empty()) {
    st.SkipWithError("no checkpoint in the run folder");
    return;
  }
  sim::Simulation sim(m.config, checkpoint::read_checkpoint(all.back(), ""));
  const double t0 = sim.state().time_s;
  const std::uint64_t pairs0 = sim.state().pair_collisions, walls0 = sim.state().wall_collisions;
  std::uint64_t steps = 0;
  for (auto _ : st) {
    if (sim.finished()) {
      st.SkipWithError("the run ended");
      break;
    }
    sim.step();
    ++steps;
  }
  const double sim_s = sim.state().time_s - t0;
  const auto& t = sim.timings();
  const double wall = t.gas_s + t.mapping_s + t.collisions_s + t.spray_s + t.other_s;
  const double n = static_cast<double>(sim.state().particles.size());
  st.counters["min_per_simulated_s"] = wall / sim_s / 60.0;
  st.counters["steps/s"] = static_cast<double>(steps) / wall;
  st.counters["particle_steps/s"] = n * static_cast<double>(steps) / wall;
  st.counters["collisions/s"] = static_cast<double>(sim.state().pair_collisions - pairs0 +
                                                    sim.state().wall_collisions - walls0) /
                                wall;
  st.counters["gas_%"] = 100.0 * t.gas_s / wall;
  st.counters["mapping_%"] = 100.0 * t.mapping_s / wall;
  st.counters["collisions_%"] = 100.0 * t.collisions_s / wall;
  st.counters["spray_%"] = 100.0 * t.spray_s / wall;
  // The end state's fingerprint (FNV-1a over the bits of every position and velocity) and the
  // collision count: two builds that should step alike (an engine change that keeps the bits)
  // print the same label.
  std::uint64_t h = 1469598103934665603ull;
  const auto mix = [&h](double x) {
    std::uint64_t u;
    std::memcpy(&u, &x, sizeof u);
    for (int b = 0; b < 8; ++b) {
      h ^= (u >> (8 * b)) & 0xffu;
      h *= 1099511628211ull;
    }
  };
  for (std::size_t i = 0; i < sim.state().particles.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      mix(sim.state().particles.position[i][k]);
      mix(sim.state().particles.velocity[i][k]);
    }
  char label[64];
  std::snprintf(label, sizeof label, "state %016llx, %llu collisions",
                static_cast<unsigned long long>(h),
                static_cast<unsigned long long>(sim.state().pair_collisions - pairs0 +
                                                sim.state().wall_collisions - walls0));
  st.SetLabel(label);
}

int bench_steps() {
  const char* e = std::getenv("SPOUTDEM_BENCH_STEPS");
  const long n = e != nullptr ? std::strtol(e, nullptr, 10) : 400;
  return n > 0 ? static_cast<int>(n) : 400;
}

}  // namespace

BENCHMARK(BM_CoupledStep)
    ->Arg(1)
    ->Arg(2)
    ->Iterations(bench_steps())
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
