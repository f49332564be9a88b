// Speed of the soft-sphere engine on a settled bed (docs/soft-sphere.md §5): the LIGGGHTS peer's
// case, 24 750 glass beads (d 2.5 mm, ρ 2526 kg/m³) on a 3 mm simple cubic lattice (5 × 50 × 99
// sites from 1.5 mm off the walls, each moved by a uniform random offset of at most 0.2 mm per
// axis) in a walled box 15 × 150 × 450 mm; Hertz with tangential history, E 1e8 Pa, ν 0.35,
// e 0.97, μ 0.1, walls of the same material, DEM step 6.6667e-6 s, gravity as a kick of g h
// before every step (as the peer applies it). The bed settles (settle steps, on 1 thread), then
// the same settled state (store + exported contact history) is run for `measure` steps on 1 and
// on 2 threads, `repeats` times each, one after the other. Prints particle-steps per second.
//
// Usage: bench_soft [settle_steps=30000] [measure_steps=6000] [repeats=3] [substeps_per_call=1]
//                   [state_file]
//   [threads=2]
//   threads: time 1 thread, and 2 unless 1 here. Each repeat prints its wall time and the
//   process's CPU time (on a loaded machine one thread's CPU time is the steadier figure).
//   state_file: where it exists, the settled state (store and springs) is read from it and the
//   settling skipped; otherwise the settled state is written to it (so that builds of different
//   commits are timed on the same bed, one after the other, without settling each time).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <random>
#include <string>
#include <vector>

#include "spoutdem/particles/particle_store.hpp"
#include "spoutdem/soft/soft_engine.hpp"

using namespace spoutdem;

namespace {

constexpr double kDt = 6.6667e-6, kG = 9.81;

particles::ParticleStore bed() {
  particles::ParticleStore p;
  std::mt19937_64 rng(15485863);
  std::uniform_real_distribution<double> u(-2e-4, 2e-4);
  const double d = 2.5e-3, rho = 2526.0;
  for (int k = 0; k < 99; ++k)
    for (int j = 0; j < 50; ++j)
      for (int i = 0; i < 5; ++i) {
        const std::size_t n = p.size();
        p.resize(n + 1);
        p.id[n] = n;
        p.position[n] = Vec3(1.5e-3 + 3e-3 * i + u(rng), 1.5e-3 + 3e-3 * j + u(rng),
                             1.5e-3 + 3e-3 * k + u(rng));
        p.velocity[n] = Vec3::Zero();
        p.angular_velocity[n] = Vec3::Zero();
        p.diameter[n] = d;
        p.mass[n] = particles::sphere_mass(d, rho);
      }
  return p;
}

soft::SoftParams params(int threads) {
  soft::SoftParams s;
  s.normal_law = soft::NormalLaw::hertz;
  s.youngs_modulus_Pa = s.wall_youngs_modulus_Pa = 1e8;
  s.poisson_ratio = s.wall_poisson_ratio = 0.35;
  s.particle = {.restitution = 0.97, .friction = 0.1, .rolling_friction = 0.0};
  s.wall = s.particle;
  s.time_step_s = kDt;
  s.skin_fraction = 0.4;  // the peer's skin, 1 mm
  s.threads = threads;
  return s;
}

/// Runs `steps` DEM steps, `per` to a call (the kick g h per DEM step applied to a call's
/// first sub-step as g h per); returns the list builds.
std::uint64_t run(soft::SoftEngine& eng, particles::ParticleStore& p, long steps, int per) {
  std::uint64_t builds = 0;
  for (long k = 0; k < steps; k += per) {
    for (auto& v : p.velocity) v.z() -= kG * kDt * per;
    const soft::SoftStats s = eng.advance(p, k * kDt, kDt * per);
    builds += s.list_builds;
    if (!s.ok()) {
      std::fprintf(stderr, "guard at step %ld: overlap %.3g, non-finite %llu\n", k,
                   s.max_overlap_fraction, static_cast<unsigned long long>(s.non_finite));
      std::exit(1);
    }
  }
  return builds;
}

/// The settled state as raw doubles: n, then x, v, ω of each bead; the springs' count, then
/// id_a, id_b, spring of each (the same machine reads it back).
void save(const std::string& path, const particles::ParticleStore& p,
          const soft::ContactHistory& h) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) return;
  const std::uint64_t n = p.size(), m = h.size();
  std::fwrite(&n, sizeof n, 1, f);
  std::fwrite(p.position.data(), sizeof(Vec3), n, f);
  std::fwrite(p.velocity.data(), sizeof(Vec3), n, f);
  std::fwrite(p.angular_velocity.data(), sizeof(Vec3), n, f);
  std::fwrite(&m, sizeof m, 1, f);
  std::fwrite(h.id_a.data(), sizeof(std::uint64_t), m, f);
  std::fwrite(h.id_b.data(), sizeof(std::uint64_t), m, f);
  std::fwrite(h.spring.data(), sizeof(Vec3), m, f);
  std::fclose(f);
}

bool load(const std::string& path, particles::ParticleStore& p, soft::ContactHistory& h) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) return false;
  std::uint64_t n = 0, m = 0;
  bool ok = std::fread(&n, sizeof n, 1, f) == 1 && n == p.size();
  ok = ok && std::fread(p.position.data(), sizeof(Vec3), n, f) == n;
  ok = ok && std::fread(p.velocity.data(), sizeof(Vec3), n, f) == n;
  ok = ok && std::fread(p.angular_velocity.data(), sizeof(Vec3), n, f) == n;
  ok = ok && std::fread(&m, sizeof m, 1, f) == 1;
  if (ok) {
    for (std::uint64_t k = 0; k < m; ++k) h.push_back(0, 0, Vec3::Zero());
    ok = std::fread(h.id_a.data(), sizeof(std::uint64_t), m, f) == m &&
         std::fread(h.id_b.data(), sizeof(std::uint64_t), m, f) == m &&
         std::fread(h.spring.data(), sizeof(Vec3), m, f) == m;
  }
  std::fclose(f);
  return ok;
}

}  // namespace

int main(int argc, char** argv) {
  auto arg = [&](int i, long fallback) {
    return argc > i ? std::strtol(argv[i], nullptr, 10) : fallback;
  };
  const long settle = arg(1, 30000), measure = arg(2, 6000);
  const int repeats = static_cast<int>(std::max(1L, arg(3, 3)));
  const int per = static_cast<int>(std::max(1L, arg(4, 1)));
  geometry::Vessel v;
  v.size = Vec3(0.015, 0.15, 0.45);
  particles::ParticleStore p = bed();
  const auto n = static_cast<double>(p.size());
  std::printf("bench_soft: %zu beads, DEM step %.6g s, %d step(s) per call\n", p.size(), kDt, per);
  const std::string state = argc > 5 ? argv[5] : "";
  {
    soft::ContactHistory h;
    if (!state.empty() && load(state, p, h)) {
      std::printf("settled state read from %s\n", state.c_str());
    } else {
      soft::SoftEngine eng(v, params(1));
      const auto t0 = std::chrono::steady_clock::now();
      const std::uint64_t builds = run(eng, p, settle, per);
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::printf(
          "settle: %ld steps in %.2f s (1 thread, %.3g particle-steps/s), %llu list builds\n",
          settle, s, n * static_cast<double>(settle) / s, static_cast<unsigned long long>(builds));
      h = eng.history();
      if (!state.empty()) save(state, p, h);
    }
    double ke = p.kinetic_energy();
    std::printf("settled: kinetic energy %.3g J, %zu springs\n", ke, h.size());
    const long max_threads = arg(6, 2);
    for (int threads : {1, 2}) {
      if (threads > max_threads) break;
      std::vector<double> rate;
      for (int r = 0; r < repeats; ++r) {
        particles::ParticleStore q = p;
        soft::SoftEngine e2(v, params(threads));
        e2.set_history(h);
        const auto t1 = std::chrono::steady_clock::now();
        const std::clock_t c1 = std::clock();
        const std::uint64_t b2 = run(e2, q, measure, per);
        const double cpu = static_cast<double>(std::clock() - c1) / CLOCKS_PER_SEC;
        const double w =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
        rate.push_back(n * static_cast<double>(measure) / w);
        std::printf(
            "  %d thread(s), repeat %d: %ld steps in %.2f s (CPU %.2f s): %.4g particle-steps/s "
            "(%llu builds)\n",
            threads, r, measure, w, cpu, rate.back(), static_cast<unsigned long long>(b2));
      }
      std::sort(rate.begin(), rate.end());
      std::printf("%d thread(s): particle-steps/s min %.4g median %.4g max %.4g\n", threads,
                  rate.front(), rate[rate.size() / 2], rate.back());
    }
  }
  return 0;
}
