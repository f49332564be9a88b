// Spray throughput (issue 6 figures): droplet sub-steps per second and captures per second of
// spray::Spray::advance in the flat spout-bed vessel (0.154 x 0.014 x 1 m) with 24000 particles
// of 2.5 mm on a loose lattice (spacing 3.3 mm, solids fraction 0.23, 0 to 0.43 m) and a uniform
// gas velocity of 20 m/s.
//   BM_DropletMotion: droplets spread above the bed (0.5–0.95 m), nothing to capture: the cost
//     of motion, cell-list probes and bookkeeping per droplet sub-step;
//   BM_Capture: droplets spread through the bed: every sub-step probes occupied cells, many
//     droplets are captured (merger and event record included).
// Each iteration restores the droplets (not timed) and advances one flow step of 5e-5 s.
#include <benchmark/benchmark.h>

#include <cmath>

#include "spoutdem/core/rng.hpp"
#include "spoutdem/spray/spray.hpp"

namespace {

using namespace spoutdem;

geometry::Vessel vessel() {
  geometry::Vessel v;
  v.size = Vec3(0.154, 0.014, 1.0);
  return v;
}

particles::ParticleStore bed(std::size_t n) {
  particles::ParticleStore p;
  p.resize(n);
  const double a = 3.3e-3;  // lattice spacing: solids fraction pi/6 (2.5/3.3)^3 = 0.23
  const int nx = 46, ny = 4;
  for (std::size_t i = 0; i < n; ++i) {
    const int ix = static_cast<int>(i % nx), iy = static_cast<int>((i / nx) % ny),
              iz = static_cast<int>(i / (nx * ny));
    p.id[i] = i;
    p.position[i] = Vec3((ix + 0.5) * a, (iy + 0.5) * a, (iz + 0.5) * a);
    p.velocity[i] = Vec3(0.0, 0.0, 0.1 * std::sin(0.37 * static_cast<double>(i)));
    p.diameter[i] = 2.5e-3;
    p.mass[i] = particles::sphere_mass(2.5e-3, 2500.0);
  }
  return p;
}

spray::DropletStore droplets(std::size_t n, double z0, double z1) {
  spray::DropletStore d;
  for (std::size_t i = 0; i < n; ++i) {
    CounterRng r(3, RngStream::test, i);
    d.push_back(i, 0,
                Vec3(0.002 + 0.150 * r.uniform(), 0.001 + 0.012 * r.uniform(),
                     z0 + (z1 - z0) * r.uniform()),
                Vec3::Zero(), 0.0);
  }
  return d;
}

void run(benchmark::State& st, double z0, double z1) {
  const std::size_t nd = static_cast<std::size_t>(st.range(0));
  spray::SprayParams params;
  params.substep_radii = 1.0;  // the manifest's default
  spray::Nozzle n;
  n.direction = Vec3::UnitZ();
  n.droplet_diameter_m = 235e-6;
  n.droplet_density_kg_m3 = 1000.0;
  n.droplet_mass_kg = 1000.0 * M_PI / 6.0 * std::pow(235e-6, 3);
  n.slip_m_s = Vec3(0.0, 0.0, -1.66);
  params.nozzles.push_back(n);
  spray::Spray sp(vessel(), params);
  const particles::ParticleStore p0 = bed(24000);
  const spray::DropletStore d0 = droplets(nd, z0, z1);
  const spray::UniformVelocity gas(Vec3(0.0, 0.0, 20.0));
  std::uint64_t moves = 0, captured = 0, substeps = 0;
  std::vector<growth::GrowthEvent> events;
  for (auto _ : st) {
    st.PauseTiming();
    particles::ParticleStore p = p0;
    spray::DropletStore d = d0;
    spray::NozzleBook book;
    book.resize(1);
    book.injected[0] = nd;
    std::uint64_t next = nd;
    events.clear();
    st.ResumeTiming();
    const auto s = sp.advance({d, book, next}, p, gas, 0.0, 5e-5, &events);
    moves += s.droplet_moves;
    captured += s.captured;
    substeps = s.substeps;
    benchmark::DoNotOptimize(d.position.data());
  }
  st.counters["droplet_substeps/s"] =
      benchmark::Counter(static_cast<double>(moves), benchmark::Counter::kIsRate);
  st.counters["captures/s"] =
      benchmark::Counter(static_cast<double>(captured), benchmark::Counter::kIsRate);
  st.counters["substeps/step"] = static_cast<double>(substeps);
  st.counters["captured/step"] =
      static_cast<double>(captured) / static_cast<double>(st.iterations());
}

void BM_DropletMotion(benchmark::State& st) {
  run(st, 0.5, 0.95);
}
void BM_Capture(benchmark::State& st) {
  run(st, 0.0, 0.43);
}

}  // namespace

BENCHMARK(BM_DropletMotion)->Arg(10000)->Arg(100000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Capture)->Arg(10000)->Arg(100000)->Unit(benchmark::kMillisecond);
