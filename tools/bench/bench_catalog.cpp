// Catalogue insert rate: growth_events rows per second through Catalog::append for batch sizes
// 1, 100 and 10000 (one IMMEDIATE transaction, synchronous=FULL commit per batch). Wall-clock rates
// (UseRealTime): the commit's fsync is part of the cost. The file lives under $TMPDIR (or /tmp).
#include <benchmark/benchmark.h>
#include <stdlib.h>

#include <cstdint>
#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

#include "spoutdem/catalog/catalog.hpp"
#include "spoutdem/core/logging.hpp"

namespace {

using spoutdem::catalog::Catalog;
using spoutdem::catalog::GrowthEventRow;

/// A scratch folder removed at the end of the benchmark.
class ScratchDir {
 public:
  ScratchDir() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "bench-catalog-XXXXXX").string();
    if (mkdtemp(tmpl.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    path_ = tmpl;
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

GrowthEventRow event(std::uint64_t id) {
  const double t = 1e-4 * static_cast<double>(id);
  return {.event_id = id,
          .time_s = t,
          .particle_id = id % 4000,
          .droplet_mass_kg = 1.3e-12 * (1.0 + 1e-3 * static_cast<double>(id % 97)),
          .diameter_before_m = 1.5e-3 + 1e-9 * static_cast<double>(id % 101),
          .diameter_after_m = 1.5e-3 + 1.1e-9 * static_cast<double>(id % 101),
          .x_m = 0.0123 + 1e-6 * static_cast<double>(id % 1009),
          .y_m = 0.0045,
          .z_m = 0.2 + 1e-5 * static_cast<double>(id % 503),
          .vx_m_s = 0.01 * static_cast<double>(id % 7) - 0.03,
          .vy_m_s = 0.0,
          .vz_m_s = 1.7 - 1e-3 * static_cast<double>(id % 211),
          .nozzle = 0,
          .droplet_id = id * 3 + 1};
}

void BM_AppendGrowthEvents(benchmark::State& state) {
  spoutdem::log_set_console_level(spdlog::level::warn);
  const auto batch = static_cast<std::uint64_t>(state.range(0));
  ScratchDir dir;
  Catalog cat(Catalog::default_path(dir.path()));
  cat.submit_job("bench", R"({"id":"bench"})", "sha", 1.0);
  std::vector<GrowthEventRow> rows;
  rows.reserve(batch);
  std::uint64_t next = 0;
  for (auto _ : state) {
    rows.clear();
    for (std::uint64_t i = 0; i < batch; ++i) rows.push_back(event(next + i));
    cat.append("bench", rows, {});
    next += batch;
  }
  state.counters["rows/s"] =
      benchmark::Counter(static_cast<double>(next), benchmark::Counter::kIsRate);
  state.counters["batch"] = static_cast<double>(batch);
}
BENCHMARK(BM_AppendGrowthEvents)
    ->Arg(1)
    ->Arg(100)
    ->Arg(10000)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(2.0);

}  // namespace
