// Catalogue benchmarks. Wall-clock figures (UseRealTime): the commit's fsync is part of the cost.
// Files live under $TMPDIR (or /tmp) and are removed at the end.
//
// BM_AppendGrowthEvents: growth_events rows per second through Catalog::append for batch sizes
// 1, 100 and 10000 (one IMMEDIATE transaction, synchronous=FULL commit per batch).
//
// The 1e7-event benchmarks (opt-in: SPOUTDEM_BENCH_1E7=1; they need about 3 GB of disk and minutes
// for the fill) fill one catalogue with 1e7 growth events of 24000 particles, times increasing by
// 10 µs (100 s of simulated time, ~417 events per particle, 1000 events per 10 ms), through
// Catalog::append in batches of 10000 (one transaction each), and then time the queries the
// indexes exist for, each iteration another particle or window:
//   BM_1e7_Fill            the fill: rows/s overall and over its last tenth, file size, index sizes
//   BM_1e7_ParticleEvents  (a) every column of every event of one particle        (~417 rows)
//   BM_1e7_TimeWindow      (b) count(*), avg(diameter_after_m) over a 10 ms window (~1000 events)
//   BM_1e7_ParticleWindow  (c) every column of the events of one particle in a 10 s window (~42)
// The set-up checks with EXPLAIN QUERY PLAN that (a) and (c) search growth_events_by_particle and
// (b) growth_events_by_time, and stops the benchmark (SkipWithError) if not. SPOUTDEM_BENCH_EVENTS
// overrides the event count (a quicker look; the figures then are not the 1e7 ones);
// SPOUTDEM_BENCH_1E7_DIR names an existing empty folder to fill and keep (to look at the file with
// sqlite3 afterwards) instead of a scratch folder.
// Example: SPOUTDEM_BENCH_1E7=1 build/bin/bench_catalog --benchmark_filter=1e7
//
// Measured on a shared 2-core VM (load 2-6 from other builds, so +-15 %), 1e7 events:
//   fill 634 s = 15.8k rows/s (13.6k rows/s over the last tenth; 55-65k rows/s while the table is
//   small: each 10000-row commit then dirties ~9000 random leaf pages of the per-particle index);
//   file 1.76 GiB (table 1153 MiB, by_particle 322 MiB, by_time 285 MiB);
//   (a) 5.4 ms per query (419 rows), (b) 0.92 ms (1000 events), (c) 0.61 ms (42 rows).
//   With by_particle on (job_id, particle_id) as in schema version 1: (c) 6.5 ms (a lookup for
//   each of the particle's ~419 events), (a) and (b) the same, fill 17.3k rows/s, index 213 MiB.
//   Without the fixed planner statistics (schema.hpp) SQLite walked the job's primary key for (a):
//   1.7 s per query, and took by_time for (c): 0.8 s.
#include <benchmark/benchmark.h>
#include <sqlite3.h>
#include <stdlib.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <system_error>
#include <variant>
#include <vector>

#include "spoutdem/catalog/catalog.hpp"
#include "spoutdem/catalog/query.hpp"
#include "spoutdem/core/logging.hpp"

namespace {

using spoutdem::catalog::Catalog;
using spoutdem::catalog::GrowthEventRow;
using spoutdem::catalog::ParticleRow;

/// A scratch folder removed at the end of the benchmark; or `keep`, an existing folder, kept.
class ScratchDir {
 public:
  explicit ScratchDir(const char* keep = nullptr) {
    if (keep != nullptr && *keep != '\0') {
      path_ = keep;
      keep_ = true;
      return;
    }
    std::string tmpl = (std::filesystem::temp_directory_path() / "bench-catalog-XXXXXX").string();
    if (mkdtemp(tmpl.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    path_ = tmpl;
  }
  ~ScratchDir() {
    if (keep_) return;
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  bool keep_ = false;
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

// ---- 1e7 growth events: fill and indexed queries ------------------------------------------------

constexpr std::uint64_t kParticles = 24000;
constexpr std::uint64_t kBatch = 10000;
constexpr double kEventDt = 1e-5;         // s between consecutive events
constexpr double kWindow = 10e-3;         // (b): 10 ms
constexpr double kParticleWindow = 10.0;  // (c): 10 s
const std::string kJob = "bench1e7";

std::uint64_t mix(std::uint64_t x) {  // splitmix64
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

/// Event `id` of the 1e7 run: a pseudo-random particle (not round robin, so that the per-particle
/// index is written as in a real bed), times increasing.
GrowthEventRow big_event(std::uint64_t id) {
  GrowthEventRow e = event(id);
  e.time_s = kEventDt * static_cast<double>(id);
  e.particle_id = mix(id) % kParticles;
  e.nozzle = static_cast<std::int64_t>(id % 3);
  return e;
}

std::uint64_t event_count() {
  const char* n = std::getenv("SPOUTDEM_BENCH_EVENTS");
  return n != nullptr ? std::strtoull(n, nullptr, 10) : 10'000'000ULL;
}

/// The filled catalogue, shared by the 1e7 benchmarks (filled by the first that needs it).
struct BigCatalog {
  ScratchDir dir{std::getenv("SPOUTDEM_BENCH_1E7_DIR")};
  std::filesystem::path file;
  std::uint64_t events = 0;
  double fill_s = 0.0;
  double last_tenth_rows_per_s = 0.0;
  std::string plan_error;  // empty: every query plan uses the index it should
};

std::unique_ptr<BigCatalog>& big_slot() {
  static std::unique_ptr<BigCatalog> slot;
  return slot;
}

/// The three queries, ?1 job, then particle and/or window bounds.
const char* const kSqlParticle =
    "SELECT * FROM growth_events WHERE job_id = ?1 AND particle_id = ?2";
const char* const kSqlWindow =
    "SELECT count(*), avg(diameter_after_m) FROM growth_events "
    "WHERE job_id = ?1 AND time_s >= ?2 AND time_s < ?3";
const char* const kSqlParticleWindow =
    "SELECT * FROM growth_events WHERE job_id = ?1 AND particle_id = ?2 "
    "AND time_s >= ?3 AND time_s < ?4";

/// EXPLAIN QUERY PLAN's detail lines of `sql` (parameters left unbound: the plan does not depend
/// on them without sqlite_stat1, which the catalogue never writes).
std::string plan_of(const std::filesystem::path& file, const std::string& sql) {
  const auto r = spoutdem::catalog::query_readonly(file, "EXPLAIN QUERY PLAN " + sql);
  std::string out;
  for (const auto& row : r.rows) {
    if (const auto* s = std::get_if<std::string>(&row.back())) out += *s + "; ";
  }
  return out;
}

std::string check_plans(const std::filesystem::path& file) {
  std::string err;
  const auto need = [&](const char* sql, const char* index) {
    const std::string plan = plan_of(file, sql);
    if (plan.find("USING INDEX " + std::string(index)) == std::string::npos &&
        plan.find("USING COVERING INDEX " + std::string(index)) == std::string::npos) {
      err += std::string(sql) + " -> " + plan + " (wanted " + index + ") ";
    }
  };
  need(kSqlParticle, "growth_events_by_particle");
  need(kSqlWindow, "growth_events_by_time");
  need(kSqlParticleWindow, "growth_events_by_particle");
  return err;
}

BigCatalog& big_catalog() {
  auto& slot = big_slot();
  if (slot) return *slot;
  spoutdem::log_set_console_level(spdlog::level::warn);
  auto big = std::make_unique<BigCatalog>();
  big->file = Catalog::default_path(big->dir.path());
  if (std::filesystem::exists(big->file)) {
    throw std::runtime_error(big->file.string() + " exists already: give an empty folder");
  }
  big->events = event_count();
  Catalog cat(big->file);
  cat.submit_job(kJob, R"({"id":"bench1e7"})", "sha", 1.0);
  std::vector<ParticleRow> particles;
  for (std::uint64_t p = 0; p < kParticles; ++p) particles.push_back({p, 1.5e-3, 3.8e-6});
  cat.begin_fresh_run(kJob, particles);

  std::vector<GrowthEventRow> rows;
  rows.reserve(kBatch);
  const auto start = std::chrono::steady_clock::now();
  auto tenth_start = start;
  const std::uint64_t tenth_from = big->events - big->events / 10;
  for (std::uint64_t next = 0; next < big->events; next += kBatch) {
    if (next <= tenth_from && tenth_from < next + kBatch) {
      tenth_start = std::chrono::steady_clock::now();
    }
    rows.clear();
    const std::uint64_t end = std::min(next + kBatch, big->events);
    for (std::uint64_t id = next; id < end; ++id) rows.push_back(big_event(id));
    cat.append(kJob, rows, {});
  }
  const auto stop = std::chrono::steady_clock::now();
  big->fill_s = std::chrono::duration<double>(stop - start).count();
  big->last_tenth_rows_per_s = static_cast<double>(big->events - tenth_from) /
                               std::chrono::duration<double>(stop - tenth_start).count();
  big->plan_error = check_plans(big->file);
  slot = std::move(big);
  return *slot;
}

/// A read connection with prepared statements, as an analysis tool would hold one.
class Reader {
 public:
  explicit Reader(const std::filesystem::path& file) {
    if (sqlite3_open_v2(file.c_str(), &db_, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
      throw std::runtime_error("cannot open " + file.string());
    }
  }
  ~Reader() {
    sqlite3_finalize(stmt_);
    sqlite3_close(db_);
  }
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  void prepare(const char* sql) {
    if (sqlite3_prepare_v2(db_, sql, -1, &stmt_, nullptr) != SQLITE_OK) {
      throw std::runtime_error(sqlite3_errmsg(db_));
    }
    sqlite3_bind_text(stmt_, 1, kJob.c_str(), -1, SQLITE_STATIC);
  }
  sqlite3_stmt* stmt() { return stmt_; }
  std::int64_t sqlite_int(int col) { return sqlite3_column_int64(stmt_, col); }

  /// Steps through every row, touching every column; returns the row count.
  std::uint64_t run() {
    std::uint64_t n = 0;
    double sink = 0.0;
    while (sqlite3_step(stmt_) == SQLITE_ROW) {
      ++n;
      for (int c = 1; c < sqlite3_column_count(stmt_); ++c) sink += sqlite3_column_double(stmt_, c);
    }
    benchmark::DoNotOptimize(sink);
    sqlite3_reset(stmt_);
    return n;
  }

 private:
  sqlite3* db_ = nullptr;
  sqlite3_stmt* stmt_ = nullptr;
};

bool ready(benchmark::State& state, const BigCatalog& big) {
  if (big.plan_error.empty()) return true;
  state.SkipWithError(("query plan: " + big.plan_error).c_str());
  return false;
}

void BM_1e7_Fill(benchmark::State& state) {
  for (auto _ : state) big_catalog();
  const BigCatalog& big = big_catalog();
  if (!ready(state, big)) return;
  std::error_code ec;
  const double bytes = static_cast<double>(std::filesystem::file_size(big.file, ec));
  state.counters["events"] = static_cast<double>(big.events);
  state.counters["fill_s"] = big.fill_s;
  state.counters["rows/s"] = static_cast<double>(big.events) / big.fill_s;
  state.counters["last10%_rows/s"] = big.last_tenth_rows_per_s;
  state.counters["db_MiB"] = bytes / (1024.0 * 1024.0);
  // Sizes of the table and its indexes (dbstat, where this SQLite has it).
  try {
    const auto r = spoutdem::catalog::query_readonly(
        big.file,
        "SELECT name, sum(pgsize) FROM dbstat WHERE name LIKE 'growth_events%' GROUP BY name");
    for (const auto& row : r.rows) {
      const auto& name = std::get<std::string>(row[0]);
      state.counters[name + "_MiB"] =
          static_cast<double>(std::get<std::int64_t>(row[1])) / (1024.0 * 1024.0);
    }
  } catch (const std::exception&) {
    // no dbstat: the file size above has to do
  }
}

void BM_1e7_ParticleEvents(benchmark::State& state) {
  const BigCatalog& big = big_catalog();
  if (!ready(state, big)) return;
  Reader r(big.file);
  r.prepare(kSqlParticle);
  std::uint64_t rows = 0, queries = 0;
  for (auto _ : state) {
    sqlite3_bind_int64(r.stmt(), 2, static_cast<std::int64_t>(mix(queries) % kParticles));
    rows += r.run();
    ++queries;
  }
  state.counters["rows/query"] = static_cast<double>(rows) / static_cast<double>(queries);
  state.counters["queries/s"] =
      benchmark::Counter(static_cast<double>(queries), benchmark::Counter::kIsRate);
}

void BM_1e7_TimeWindow(benchmark::State& state) {
  const BigCatalog& big = big_catalog();
  if (!ready(state, big)) return;
  Reader r(big.file);
  r.prepare(kSqlWindow);
  const double span = kEventDt * static_cast<double>(big.events) - kWindow;
  std::uint64_t counted = 0, queries = 0;
  for (auto _ : state) {
    const double t0 = span * static_cast<double>(mix(queries) >> 11) * 0x1p-53;
    sqlite3_bind_double(r.stmt(), 2, t0);
    sqlite3_bind_double(r.stmt(), 3, t0 + kWindow);
    if (sqlite3_step(r.stmt()) == SQLITE_ROW)
      counted += static_cast<std::uint64_t>(r.sqlite_int(0));
    sqlite3_reset(r.stmt());
    ++queries;
  }
  state.counters["events/query"] = static_cast<double>(counted) / static_cast<double>(queries);
  state.counters["queries/s"] =
      benchmark::Counter(static_cast<double>(queries), benchmark::Counter::kIsRate);
}

void BM_1e7_ParticleWindow(benchmark::State& state) {
  const BigCatalog& big = big_catalog();
  if (!ready(state, big)) return;
  Reader r(big.file);
  r.prepare(kSqlParticleWindow);
  const double span = kEventDt * static_cast<double>(big.events) - kParticleWindow;
  std::uint64_t rows = 0, queries = 0;
  for (auto _ : state) {
    const double t0 = span * static_cast<double>(mix(queries + 1'000'000) >> 11) * 0x1p-53;
    sqlite3_bind_int64(r.stmt(), 2, static_cast<std::int64_t>(mix(queries) % kParticles));
    sqlite3_bind_double(r.stmt(), 3, t0);
    sqlite3_bind_double(r.stmt(), 4, t0 + kParticleWindow);
    rows += r.run();
    ++queries;
  }
  state.counters["rows/query"] = static_cast<double>(rows) / static_cast<double>(queries);
  state.counters["queries/s"] =
      benchmark::Counter(static_cast<double>(queries), benchmark::Counter::kIsRate);
}

/// Registers the 1e7 benchmarks only when SPOUTDEM_BENCH_1E7=1, so that a plain run stays short.
const bool kRegistered1e7 = [] {
  const char* on = std::getenv("SPOUTDEM_BENCH_1E7");
  if (on == nullptr || std::string(on) != "1") return false;
  benchmark::RegisterBenchmark("BM_1e7_Fill", BM_1e7_Fill)
      ->Iterations(1)
      ->Unit(benchmark::kSecond)
      ->UseRealTime();
  benchmark::RegisterBenchmark("BM_1e7_ParticleEvents", BM_1e7_ParticleEvents)
      ->Unit(benchmark::kMicrosecond)
      ->UseRealTime()
      ->MinTime(2.0);
  benchmark::RegisterBenchmark("BM_1e7_TimeWindow", BM_1e7_TimeWindow)
      ->Unit(benchmark::kMicrosecond)
      ->UseRealTime()
      ->MinTime(2.0);
  benchmark::RegisterBenchmark("BM_1e7_ParticleWindow", BM_1e7_ParticleWindow)
      ->Unit(benchmark::kMicrosecond)
      ->UseRealTime()
      ->MinTime(2.0);
  return true;
}();

}  // namespace
