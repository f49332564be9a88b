// Checkpoint write and read throughput (field bytes per second) for 1e5 and 1e6 particles, in a
// temporary folder under $TMPDIR (or /tmp). A write includes the fsync of file and folder; a read
// verifies every SHA-256 and Fletcher32 checksum (the file is in the page cache after the first).
// Sha256 alone is measured too, since writing and reading each hash every byte once.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <map>
#include <random>
#include <string>
#include <system_error>

#include "spoutdem/checkpoint/checkpoint.hpp"
#include "spoutdem/core/hash.hpp"
#include "spoutdem/core/logging.hpp"

namespace {

namespace fs = std::filesystem;
using spoutdem::sim::SimState;

const std::string kSha(64, 'b');
const std::string kManifest = R"({"id":"bench","run":{"end_time_s":1.0}})";

/// A scratch folder removed at exit.
class Scratch {
 public:
  Scratch() {
    std::string tmpl = (fs::temp_directory_path() / "spoutdem-bench-ckpt-XXXXXX").string();
    if (::mkdtemp(tmpl.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    path_ = tmpl;
  }
  ~Scratch() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

const fs::path& scratch() {
  static Scratch s;
  return s.path();
}

/// A state of n particles with random field values (cached per n).
const SimState& state_of(std::size_t n) {
  static std::map<std::size_t, SimState> cache;
  auto it = cache.find(n);
  if (it != cache.end()) return it->second;
  SimState s;
  s.step = 1000;
  s.time_s = 0.5;
  s.particles.resize(n);
  std::mt19937_64 rng(n);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  s.particles.for_each_field([&](const spoutdem::particles::FieldInfo&, auto& v) {
    auto* d = reinterpret_cast<unsigned char*>(v.data());
    for (std::size_t i = 0; i + 8 <= v.size() * sizeof(v[0]); i += 8) {
      const double x = u(rng);
      std::memcpy(d + i, &x, 8);
    }
  });
  for (std::size_t i = 0; i < n; ++i) s.particles.id[i] = i;
  return cache.emplace(n, std::move(s)).first->second;
}

std::size_t field_bytes(const SimState& s) {
  std::size_t bytes = 0;
  s.particles.for_each_field([&](const spoutdem::particles::FieldInfo&, const auto& v) {
    bytes += v.size() * sizeof(v[0]);
  });
  return bytes;
}

void BM_WriteCheckpoint(benchmark::State& st) {
  const SimState& s = state_of(static_cast<std::size_t>(st.range(0)));
  const fs::path dir = scratch() / ("write-" + std::to_string(st.range(0)));
  fs::path file;
  for (auto _ : st) file = spoutdem::checkpoint::write_checkpoint(dir, s, kSha, kManifest, 1);
  st.SetBytesProcessed(static_cast<std::int64_t>(st.iterations() * field_bytes(s)));
  st.counters["file_MB"] = static_cast<double>(fs::file_size(file)) / 1e6;
}

void BM_ReadCheckpoint(benchmark::State& st) {
  const SimState& s = state_of(static_cast<std::size_t>(st.range(0)));
  const fs::path dir = scratch() / ("read-" + std::to_string(st.range(0)));
  const fs::path file = spoutdem::checkpoint::write_checkpoint(dir, s, kSha, kManifest, 1);
  for (auto _ : st) {
    SimState r = spoutdem::checkpoint::read_checkpoint(file, kSha);
    benchmark::DoNotOptimize(r.particles.position.data());
  }
  st.SetBytesProcessed(static_cast<std::int64_t>(st.iterations() * field_bytes(s)));
}

void BM_Sha256(benchmark::State& st) {
  const SimState& s = state_of(static_cast<std::size_t>(st.range(0)));
  for (auto _ : st) {
    spoutdem::Sha256 h;
    s.particles.for_each_field([&](const spoutdem::particles::FieldInfo&, const auto& v) {
      h.update(v.data(), v.size() * sizeof(v[0]));
    });
    benchmark::DoNotOptimize(h.hex());
  }
  st.SetBytesProcessed(static_cast<std::int64_t>(st.iterations() * field_bytes(s)));
}

const int kQuiet = [] {
  spoutdem::log_set_console_level(spdlog::level::warn);
  return 0;
}();

}  // namespace

BENCHMARK(BM_WriteCheckpoint)
    ->Arg(100000)
    ->Arg(1000000)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_ReadCheckpoint)
    ->Arg(100000)
    ->Arg(1000000)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_Sha256)->Arg(100000)->Arg(1000000)->Unit(benchmark::kMillisecond);
