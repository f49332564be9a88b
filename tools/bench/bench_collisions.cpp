// Event-driven hard-sphere engine throughput (issue 3 figures; one core unless stated):
//  - BM_ElasticGas/N/phi_permille: elastic smooth spheres in a fully periodic cube, started on a
//    simple cubic lattice, equilibrated for 5 collisions per sphere, then measured over steps of
//    ~2 collisions per sphere each (a step rebuilds queue and cell list, as in a flow step).
//  - BM_SettlingBed/N/threads: N = 3e4 spheres of 2.5 mm (e_n 0.9, rough, TC 1e-5 s) poured into
//    the flat bed of docs/model.md §11 (0.154 x 0.014 m) under gravity, flow steps of 1e-4 s,
//    measured over simulated time [0.10, 0.20] s while the bed lands and settles; threads 2 lets
//    the neighbour lists run two lanes where they measure faster than one (the timed choice;
//    counter two_lane_steps: the share of steps that ran two). BM_SettlingBedTwoLanes/N/2: two
//    lanes whenever the bed splits.
//  - BM_Queue*: the three queues on the phi = 0.3 gas (why the tournament tree is the default).
// Counters: collisions/s (pair + wall events per wall-clock second), per-step-per-particle.
#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>
#include <numbers>

#include "spoutdem/collisions/event_engine.hpp"
#include "spoutdem/core/rng.hpp"
#include "spoutdem/particles/particle_store.hpp"

namespace {

using namespace spoutdem;
using collisions::EngineParams;
using collisions::EventEngine;
using Clock = std::chrono::steady_clock;

constexpr double kD = 0.0025;  // m
constexpr double kRho = 2500.0;

void add(particles::ParticleStore& p, const Vec3& x, const Vec3& v, double d) {
  const std::size_t i = p.size();
  p.resize(i + 1);
  p.id[i] = i;
  p.position[i] = x;
  p.velocity[i] = v;
  p.angular_velocity[i] = Vec3::Zero();
  p.diameter[i] = d;
  p.mass[i] = particles::sphere_mass(d, kRho);
  p.last_collision_time[i] = -1e30;
}

/// n³ spheres on a simple cubic lattice at packing fraction phi, unit-variance velocities.
particles::ParticleStore lattice(int n, double phi, geometry::Vessel& v) {
  const double a = kD * std::cbrt(std::numbers::pi / (6.0 * phi));
  v.size = Vec3::Constant(n * a);
  v.periodic = {true, true, true};
  particles::ParticleStore p;
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        CounterRng r(7, RngStream::test, p.size());
        add(p, Vec3(x + 0.5, y + 0.5, z + 0.5) * a, Vec3(r.normal(), r.normal(), r.normal()), kD);
      }
  return p;
}

/// Time for ~c collisions per sphere in a gas of unit velocity variance (Enskog rate).
double time_for(double collisions_per_sphere, double phi) {
  const double g = (1.0 - 0.5 * phi) / std::pow(1.0 - phi, 3);  // Carnahan–Starling contact value
  const double n = 6.0 * phi / (std::numbers::pi * kD * kD * kD);
  const double rate = 4.0 * n * kD * kD * g * std::sqrt(std::numbers::pi);  // T/m = 1
  return collisions_per_sphere / rate;
}

void elastic_gas(benchmark::State& st, collisions::QueueKind queue,
                 collisions::Search search = collisions::Search::automatic, double skin = 0.1) {
  const auto n_req = static_cast<double>(st.range(0));
  const double phi = static_cast<double>(st.range(1)) / 1000.0;
  const int side = static_cast<int>(std::lround(std::cbrt(n_req)));
  geometry::Vessel v;
  particles::ParticleStore p = lattice(side, phi, v);
  EngineParams ep;
  ep.particle = {.restitution = 1.0, .tangential_restitution = -1.0, .friction = 0.0};
  ep.max_events_per_particle_per_step = 1000;
  ep.queue = queue;
  ep.search = search;
  ep.skin_fraction = skin;
  ep.check_overlaps = false;
  EventEngine engine(v, ep);
  const double dt = time_for(static_cast<double>(st.range(2)), phi);
  double t = 0.0;
  (void)engine.advance(p, t, time_for(5.0, phi));  // equilibrate
  t += time_for(5.0, phi);
  std::uint64_t events = 0, steps = 0, cells = 0, stale = 0;
  for (auto _ : st) {
    const auto s = engine.advance(p, t, dt);
    t += dt;
    events += s.pair_events;
    cells += s.cell_events;
    stale += s.stale_events;
    ++steps;
  }
  st.counters["crossings/coll"] = static_cast<double>(cells) / static_cast<double>(events);
  st.counters["stale/coll"] = static_cast<double>(stale) / static_cast<double>(events);
  st.counters["N"] = static_cast<double>(p.size());
  st.counters["collisions/s"] =
      benchmark::Counter(static_cast<double>(events), benchmark::Counter::kIsRate);
  st.counters["coll/particle/step"] =
      static_cast<double>(events) / static_cast<double>(steps * p.size());
  st.counters["overlaps"] = static_cast<double>(engine.count_overlaps(p));
}

void BM_ElasticGas(benchmark::State& st) {
  elastic_gas(st, collisions::QueueKind::tournament_tree);
}
BENCHMARK(BM_ElasticGas)
    ->ArgsProduct({{10000, 100000}, {100, 300, 500}, {2, 20}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(2.0);

void BM_ElasticGasCellCrossings(benchmark::State& st) {
  elastic_gas(st, collisions::QueueKind::tournament_tree, collisions::Search::cell_crossings);
}
BENCHMARK(BM_ElasticGasCellCrossings)
    ->ArgsProduct({{10000, 100000}, {100, 300, 500}, {2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(2.0);

// Neighbour lists forced on the gas, skin (percent of d) as the fourth argument.
void BM_ElasticGasNeighbourLists(benchmark::State& st) {
  elastic_gas(st, collisions::QueueKind::tournament_tree, collisions::Search::neighbour_lists,
              static_cast<double>(st.range(3)) / 100.0);
}
BENCHMARK(BM_ElasticGasNeighbourLists)
    ->ArgsProduct({{100000}, {300}, {2}, {10, 30, 60}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(2.0);

void BM_QueueTournament(benchmark::State& st) {
  elastic_gas(st, collisions::QueueKind::tournament_tree);
}
void BM_QueueIndexedHeap(benchmark::State& st) {
  elastic_gas(st, collisions::QueueKind::indexed_heap);
}
void BM_QueueLazyHeap(benchmark::State& st) {
  elastic_gas(st, collisions::QueueKind::lazy_heap);
}
void BM_QueueCalendar(benchmark::State& st) {
  elastic_gas(st, collisions::QueueKind::calendar);
}
BENCHMARK(BM_QueueCalendar)
    ->Args({100000, 300, 20})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(2.0);
BENCHMARK(BM_QueueTournament)
    ->Args({100000, 300, 20})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(2.0);
BENCHMARK(BM_QueueIndexedHeap)
    ->Args({100000, 300, 20})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(2.0);
BENCHMARK(BM_QueueLazyHeap)
    ->Args({100000, 300, 20})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(2.0);

void settling_bed(benchmark::State& st, collisions::Search search,
                  collisions::LaneChoice lanes = collisions::LaneChoice::timed) {
  const auto n = static_cast<std::size_t>(st.range(0));
  geometry::Vessel v;
  v.size = Vec3(0.154, 0.014, 0.6);
  // Loose lattice (spacing 1.3 d) with small random velocities, filling from the floor up.
  const double a = 1.3 * kD;
  const int nx = static_cast<int>(v.size.x() / a), ny = static_cast<int>(v.size.y() / a);
  particles::ParticleStore p;
  for (std::size_t s = 0; p.size() < n; ++s) {
    const std::size_t row = s / static_cast<std::size_t>(nx);  // the lattice site's indices
    const std::size_t layer = row / static_cast<std::size_t>(ny);
    const auto ix = static_cast<double>(s % nx), iy = static_cast<double>(row % ny),
               iz = static_cast<double>(layer);
    CounterRng r(3, RngStream::test, s);
    add(p, Vec3((ix + 0.5) * a, (iy + 0.5) * a, 0.01 + (iz + 0.5) * a),
        0.1 * Vec3(r.normal(), r.normal(), r.normal()), kD);
  }
  EngineParams ep;
  ep.particle = {.restitution = 0.9, .tangential_restitution = 0.33, .friction = 0.1};
  ep.wall = ep.particle;
  ep.tc_s = 1e-5;
  ep.max_events_per_particle_per_step = 1000;
  ep.search = search;
  ep.skin_fraction = 0.25;
  ep.check_overlaps = false;
  ep.threads = static_cast<int>(st.range(1));  // 2: the neighbour lists' two lanes
  ep.lane_choice = lanes;
  EventEngine engine(v, ep);
  const double dt = 1e-4;
  const Vec3 g(0.0, 0.0, -9.81);
  auto step = [&](double t) {
    for (auto& u : p.velocity) u += dt * g;
    return engine.advance(p, t, dt);
  };
  std::uint64_t k = 0;
  for (; k < 1000; ++k) (void)step(static_cast<double>(k) * dt);  // 0.1 s: the bed lands
  std::uint64_t events = 0, steps = 0, cap = 0, two_lanes = 0;
  std::uint32_t most = 0;
  for (auto _ : st) {
    for (int j = 0; j < 1000; ++j, ++k) {  // 0.1 s of settling per iteration
      const auto s = step(static_cast<double>(k) * dt);
      events += s.collisions();
      two_lanes += s.lanes == 2 ? 1 : 0;
      cap += s.cap_hits;
      most = std::max(most, s.max_particle_events);
      ++steps;
    }
  }
  st.counters["collisions/s"] =
      benchmark::Counter(static_cast<double>(events), benchmark::Counter::kIsRate);
  st.counters["coll/particle/step"] = static_cast<double>(events) / static_cast<double>(steps * n);
  st.counters["steps/s"] =
      benchmark::Counter(static_cast<double>(steps), benchmark::Counter::kIsRate);
  st.counters["max_events_1_sphere"] = most;
  st.counters["two_lane_steps"] = static_cast<double>(two_lanes) / static_cast<double>(steps);
  st.counters["cap_hits"] = static_cast<double>(cap);
  st.counters["overlaps"] = static_cast<double>(engine.count_overlaps(p));
}
void BM_SettlingBed(benchmark::State& st) {
  settling_bed(st, collisions::Search::automatic);
}
void BM_SettlingBedTwoLanes(benchmark::State& st) {
  settling_bed(st, collisions::Search::automatic, collisions::LaneChoice::two);
}
void BM_SettlingBedCellCrossings(benchmark::State& st) {
  settling_bed(st, collisions::Search::cell_crossings);
}
// Arguments: spheres, threads.
BENCHMARK(BM_SettlingBed)
    ->Args({30000, 1})
    ->Args({30000, 2})
    ->Unit(benchmark::kSecond)
    ->UseRealTime()
    ->Iterations(1);
BENCHMARK(BM_SettlingBedTwoLanes)
    ->Args({30000, 2})
    ->Unit(benchmark::kSecond)
    ->UseRealTime()
    ->Iterations(1);
BENCHMARK(BM_SettlingBedCellCrossings)
    ->Args({30000, 1})
    ->Unit(benchmark::kSecond)
    ->UseRealTime()
    ->Iterations(1);

}  // namespace
