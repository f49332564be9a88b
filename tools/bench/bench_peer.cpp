// Our half of the peer benchmark (issue 10 item 5): tools/bench_edmd.sh runs this beside the
// event-driven hard-sphere code of Smallenburg (Eur. Phys. J. E 45:22, 2022) on the same case.
//  - BM_PeerCase/n/phi_permille: N = 4 n³ elastic smooth monodisperse spheres in a fully periodic
//    cube, started on an FCC lattice of n³ cubic cells at packing fraction phi (the peer's fcc()),
//    Maxwellian velocities from CounterRng shifted to zero total momentum and scaled to
//    T/m = 1 m²/s² exactly (the peer's randommovement()), melted in for 5 collisions per sphere
//    and one untimed advance() of ~20 (the first step of the chosen search builds its structures
//    from scratch, as the peer builds its neighbour lists in its untimed init), then measured
//    over advance() calls of ~20 collisions per sphere each (Enskog rate with the
//    Carnahan–Starling contact value; every call loads, predicts every sphere, rebuilds the queue
//    and synchronises at its end, as a flow step does; the neighbour lists are kept).
//    How long is set by --benchmark_min_time (the script passes it). The engine runs with its
//    automatic neighbour search and the peer's neighbour shell (skin 0.5 d, the peer's
//    shellsize 1.5): neighbour lists where the free path is below a quarter diameter (packing
//    0.3 and 0.5), cell crossings in the dilute gas (0.1).
// Environment (for exploring, not used by the script): SPOUTDEM_PEER_SEARCH=n|c forces neighbour
// lists or cell crossings instead of the automatic choice, SPOUTDEM_PEER_SKIN the skin fraction.
// Counters: collisions/s (pair events per wall-clock second), coll/particle (collisions per sphere
// per advance() call, 2 × pair events / N: ≈ 20 checks the rate formula), N, overlaps at the end,
// rebuild/coll and stale/coll (structure events: neighbourhood rebuilds or cell crossings, and
// stale events, per pair collision).
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <numbers>

#include "spoutdem/collisions/event_engine.hpp"
#include "spoutdem/core/rng.hpp"
#include "spoutdem/particles/particle_store.hpp"

namespace {

using namespace spoutdem;

constexpr double kD = 0.0025;  // m
constexpr double kRho = 2500.0;

/// 4 n³ spheres on an FCC lattice at packing fraction phi in the periodic cube v.
particles::ParticleStore fcc(int n, double phi, geometry::Vessel& v) {
  const auto n_spheres = static_cast<std::size_t>(4 * n * n * n);
  const double side =
      std::cbrt(static_cast<double>(n_spheres) * std::numbers::pi * kD * kD * kD / (6.0 * phi));
  const double a = side / n;
  v.size = Vec3::Constant(side);
  v.periodic = {true, true, true};
  particles::ParticleStore p;
  p.resize(n_spheres);
  const Vec3 basis[4] = {Vec3(0.25, 0.25, 0.25), Vec3(0.75, 0.75, 0.25), Vec3(0.75, 0.25, 0.75),
                         Vec3(0.25, 0.75, 0.75)};
  std::size_t i = 0;
  Vec3 momentum = Vec3::Zero();
  for (int x = 0; x < n; ++x)
    for (int y = 0; y < n; ++y)
      for (int z = 0; z < n; ++z) {
        const Vec3 cell(static_cast<double>(x), static_cast<double>(y), static_cast<double>(z));
        for (const Vec3& b : basis) {
          CounterRng r(7, RngStream::test, i);
          p.id[i] = i;
          p.position[i] = (cell + b) * a;
          p.velocity[i] = Vec3(r.normal(), r.normal(), r.normal());
          p.diameter[i] = kD;
          p.mass[i] = particles::sphere_mass(kD, kRho);
          p.last_collision_time[i] = -1e30;
          momentum += p.velocity[i];
          ++i;
        }
      }
  const Vec3 mean = momentum / static_cast<double>(n_spheres);
  double v2 = 0.0;
  for (Vec3& u : p.velocity) {
    u -= mean;
    v2 += u.squaredNorm();
  }
  const double scale = std::sqrt(3.0 * static_cast<double>(n_spheres) / v2);
  for (Vec3& u : p.velocity) u *= scale;
  return p;
}

/// Time for ~c collisions per sphere in a gas of T/m = 1 m²/s² (Enskog rate).
double time_for(double collisions_per_sphere, double phi) {
  const double g = (1.0 - 0.5 * phi) / std::pow(1.0 - phi, 3);  // Carnahan–Starling contact value
  const double n = 6.0 * phi / (std::numbers::pi * kD * kD * kD);
  const double rate = 4.0 * n * kD * kD * g * std::sqrt(std::numbers::pi);
  return collisions_per_sphere / rate;
}

void BM_PeerCase(benchmark::State& st) {
  const double phi = static_cast<double>(st.range(1)) / 1000.0;
  geometry::Vessel v;
  particles::ParticleStore p = fcc(static_cast<int>(st.range(0)), phi, v);
  collisions::EngineParams ep;
  ep.particle = {.restitution = 1.0, .tangential_restitution = -1.0, .friction = 0.0};
  ep.max_events_per_particle_per_step = 1000;
  ep.search = collisions::Search::automatic;
  ep.skin_fraction = 0.5;  // the peer's neighbour shell: (r_i + r_k) × 1.5
  if (const char* e = std::getenv("SPOUTDEM_PEER_SEARCH"))
    ep.search =
        e[0] == 'n' ? collisions::Search::neighbour_lists : collisions::Search::cell_crossings;
  if (const char* e = std::getenv("SPOUTDEM_PEER_SKIN")) ep.skin_fraction = std::strtod(e, nullptr);
  ep.check_overlaps = false;
  collisions::EventEngine engine(v, ep);
  double t = 0.0;
  const double melt = time_for(5.0, phi), dt = time_for(20.0, phi);
  (void)engine.advance(p, t, melt);
  t += melt;
  (void)engine.advance(p, t, dt);  // untimed: the search's structures built (see above)
  t += dt;
  std::uint64_t events = 0, steps = 0, structure = 0, stale = 0;
  for (auto _ : st) {
    const collisions::StepStats s = engine.advance(p, t, dt);
    events += s.pair_events;
    structure += s.cell_events;
    stale += s.stale_events;
    t += dt;
    ++steps;
  }
  const auto n = static_cast<double>(p.size());
  st.counters["N"] = n;
  st.counters["collisions/s"] =
      benchmark::Counter(static_cast<double>(events), benchmark::Counter::kIsRate);
  st.counters["coll/particle"] =
      2.0 * static_cast<double>(events) / (static_cast<double>(steps) * n);
  const auto per_collision = [&](std::uint64_t x) {
    return static_cast<double>(x) / static_cast<double>(events > 0 ? events : 1);
  };
  st.counters["rebuild/coll"] = per_collision(structure);
  st.counters["stale/coll"] = per_collision(stale);
  st.counters["overlaps"] = static_cast<double>(engine.count_overlaps(p));
}
BENCHMARK(BM_PeerCase)
    ->ArgsProduct({{14, 29}, {100, 300, 500}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
