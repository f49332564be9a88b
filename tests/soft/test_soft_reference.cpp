// The half-list engine against the engine it replaced (reference_engine.cpp, the full lists of
// commit 158f55f, each pair computed from both sides): the same bits of every position,
// velocity and spin after every flow step, the same stats (contacts, deepest overlap and its
// sphere, list builds, the walls' exact load sums) and the same exported springs, for Hertz and
// linear laws, rolling resistance on and off, walls and periodic axes, an all-pairs periodic box,
// polydisperse spheres, ids out of store order, the `accel` argument, a history handed to fresh
// engines, and 1 and 2 threads. Seeds are fixed.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include "reference_engine.hpp"
#include "soft_fixtures.hpp"

using namespace spoutdem;
using namespace spoutdem::soft;
using namespace spoutdem::soft::testing;

namespace {

constexpr double kD = 2.5e-3, kRho = 2500.0;

struct Case {
  geometry::Vessel vessel;
  SoftParams params;
  particles::ParticleStore p;
  bool use_accel = false;
};

/// n spheres on a loose cubic lattice (spacing 1.05 × the largest diameter, nx × ny a layer)
/// from the origin, diameters d × [1 − spread, 1 + spread], random velocities (sd) and spins.
particles::ParticleStore lattice(int nx, int ny, std::size_t n, double spread, double sd,
                                 std::uint64_t seed) {
  particles::ParticleStore p;
  const double a = 1.05 * kD * (1.0 + spread);
  for (std::size_t s = 0; p.size() < n; ++s) {
    const std::size_t col = s % static_cast<std::size_t>(nx);
    const std::size_t row = (s / static_cast<std::size_t>(nx)) % static_cast<std::size_t>(ny);
    const std::size_t layer = s / static_cast<std::size_t>(nx * ny);
    const auto ix = static_cast<double>(col), iy = static_cast<double>(row),
               iz = static_cast<double>(layer);
    CounterRng rng(seed, RngStream::test, s);
    Vec3 x((ix + 0.5) * a, (iy + 0.5) * a, (iz + 0.5) * a);
    for (int k = 0; k < 3; ++k) x[k] += 0.02 * kD * (2.0 * rng.uniform() - 1.0);
    const double d = kD * (1.0 + spread * (2.0 * rng.uniform() - 1.0));
    add_sphere(p, x, sd * Vec3(rng.normal(), rng.normal(), rng.normal()), d, kRho);
    p.angular_velocity.back() = (sd / kD) * Vec3(rng.normal(), rng.normal(), rng.normal());
  }
  return p;
}

/// The ids a random permutation of the store indices (the export's order and signs by id).
void shuffle_ids(particles::ParticleStore& p, std::uint64_t seed) {
  CounterRng rng(seed, RngStream::test, 0);
  for (std::size_t i = p.size(); i > 1; --i) {
    const auto j = static_cast<std::size_t>(rng.uniform() * static_cast<double>(i)) % i;
    std::swap(p.id[i - 1], p.id[j]);
  }
}

/// The poured bed of test_soft_engine.cpp: 2000 beads falling onto the floor of a walled box
/// 10 × 10 × 40 d, rough (μ 0.3), e 0.9.
Case poured(NormalLaw law, bool rolling) {
  Case c;
  c.vessel = box(10 * kD, 10 * kD, 40 * kD, false);
  c.params = hertz(1e7, 0.25, 0.9, 0.3, 5e-6);
  if (law == NormalLaw::linear) {
    c.params.normal_law = NormalLaw::linear;
    c.params.normal_stiffness_N_m = 2e3;
    c.params.tangential_stiffness_ratio = 2.0 / 7.0;
  }
  if (rolling) {
    c.params.rolling = RollingModel::constant_torque;
    c.params.particle.rolling_friction = c.params.wall.rolling_friction = 0.05;
  }
  c.p = lattice(8, 8, 2000, 0.0, 0.02, 11);
  return c;
}

std::vector<Vec3> accel_of(const particles::ParticleStore& p) {
  std::vector<Vec3> a(p.size());
  for (std::size_t i = 0; i < p.size(); ++i)
    a[i] = Vec3(0.3 * std::sin(0.7 * static_cast<double>(i)), 0.0, -9.81);
  return a;
}

/// Runs `steps` flow steps of 1e-4 s (gravity a kick per step, or `accel` with use_accel).
template <class Engine>
std::vector<SoftStats> run(Engine& eng, Case& c, particles::ParticleStore& p, int from, int steps) {
  const double dt = 1e-4;
  std::vector<SoftStats> out;
  const std::vector<Vec3> acc = c.use_accel ? accel_of(p) : std::vector<Vec3>{};
  for (int k = from; k < from + steps; ++k) {
    if (!c.use_accel)
      for (auto& v : p.velocity) v.z() -= 9.81 * dt;
    out.push_back(eng.advance(p, k * dt, dt, acc));
  }
  return out;
}

bool same_bits(const particles::ParticleStore& a, const particles::ParticleStore& b) {
  return a.size() == b.size() &&
         std::memcmp(a.position.data(), b.position.data(), a.size() * sizeof(Vec3)) == 0 &&
         std::memcmp(a.velocity.data(), b.velocity.data(), a.size() * sizeof(Vec3)) == 0 &&
         std::memcmp(a.angular_velocity.data(), b.angular_velocity.data(),
                     a.size() * sizeof(Vec3)) == 0;
}

bool same_sum(const collisions::ExactSum& a, const collisions::ExactSum& b) {
  const double x = a.value(), y = b.value();
  return std::memcmp(&x, &y, sizeof x) == 0;
}

void expect_same_stats(const std::vector<SoftStats>& a, const std::vector<SoftStats>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    SCOPED_TRACE("flow step " + std::to_string(k));
    EXPECT_EQ(a[k].substeps, b[k].substeps);
    EXPECT_EQ(a[k].list_builds, b[k].list_builds);
    EXPECT_EQ(a[k].pair_contacts, b[k].pair_contacts);
    EXPECT_EQ(a[k].wall_contacts, b[k].wall_contacts);
    EXPECT_EQ(a[k].max_overlap_fraction, b[k].max_overlap_fraction);
    EXPECT_EQ(a[k].deepest_particle, b[k].deepest_particle);
    EXPECT_EQ(a[k].overlap_exceeded, b[k].overlap_exceeded);
    EXPECT_EQ(a[k].non_finite, b[k].non_finite);
    for (std::size_t w = 0; w < 6; ++w) {
      const auto &x = a[k].walls[w], &y = b[k].walls[w];
      EXPECT_EQ(x.collisions, y.collisions);
      EXPECT_TRUE(same_sum(x.normal_impulse_N_s, y.normal_impulse_N_s));
      EXPECT_TRUE(same_sum(x.tangential_impulse_N_s, y.tangential_impulse_N_s));
      for (std::size_t i = 0; i < 3; ++i) EXPECT_TRUE(same_sum(x.impulse_N_s[i], y.impulse_N_s[i]));
    }
  }
}

/// The same pairs in the same order with the same springs: bit for bit but for the sign of an
/// exactly zero component of a spring exported from its higher store index (the full lists kept
/// that copy by its own arithmetic, the half lists export the negation of the lower index's:
/// −0 against +0, which no later sub-step can tell apart). Returns the springs.
std::size_t expect_same_history(const ContactHistory& a, const ContactHistory& b) {
  EXPECT_EQ(a.size(), b.size());
  if (a.size() != b.size()) return 0;
  std::size_t bits = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a.id_a[k], b.id_a[k]);
    EXPECT_EQ(a.id_b[k], b.id_b[k]);
    for (int c = 0; c < 3; ++c) EXPECT_EQ(a.spring[k][c], b.spring[k][c]);
    bits += std::memcmp(a.spring[k].data(), b.spring[k].data(), sizeof(Vec3)) == 0;
  }
  std::printf("history: %zu springs, %zu bit for bit\n", a.size(), bits);
  return a.size();
}

/// The case on the reference (1 thread) and on the engine with 1 and 2 threads: the same bits
/// after every flow step, the same stats and springs.
void compare(Case c, int steps, std::size_t min_springs) {
  particles::ParticleStore pr = c.p, p1 = c.p, p2 = c.p;
  reference::FullListEngine ref(c.vessel, c.params);
  SoftParams two = c.params;
  two.threads = 2;
  SoftEngine e1(c.vessel, c.params), e2(c.vessel, two);
  std::vector<SoftStats> sr, s1, s2;
  std::uint64_t builds = 0, pairs = 0;
  for (int k = 0; k < steps; ++k) {
    const auto a = run(ref, c, pr, k, 1), b = run(e1, c, p1, k, 1), d = run(e2, c, p2, k, 1);
    sr.push_back(a[0]);
    s1.push_back(b[0]);
    s2.push_back(d[0]);
    builds += a[0].list_builds;
    pairs = a[0].pair_contacts;
    ASSERT_TRUE(same_bits(pr, p1)) << "1 thread, flow step " << k;
    ASSERT_TRUE(same_bits(pr, p2)) << "2 threads, flow step " << k;
  }
  std::printf("%d flow steps: %llu list builds, %llu pairs touching at the end\n", steps,
              static_cast<unsigned long long>(builds), static_cast<unsigned long long>(pairs));
  EXPECT_GT(builds, 1u);  // rebuilds within and between calls were crossed
  expect_same_stats(sr, s1);
  expect_same_stats(sr, s2);
  const ContactHistory hr = ref.history();
  EXPECT_GE(expect_same_history(hr, e1.history()), min_springs);
  expect_same_history(hr, e2.history());

  // Fresh engines given the reference's springs continue with the reference's bits.
  reference::FullListEngine ref2(c.vessel, c.params);
  SoftEngine e3(c.vessel, two);
  ref2.set_history(hr);
  e3.set_history(hr);
  particles::ParticleStore q = pr;
  const auto a = run(ref2, c, pr, steps, 10);
  const auto b = run(e3, c, q, steps, 10);
  EXPECT_TRUE(same_bits(pr, q));
  expect_same_stats(a, b);
  expect_same_history(ref2.history(), e3.history());
}

}  // namespace

TEST(SoftReference, HertzWithRollingResistanceIsBitForBitTheFullLists) {
  compare(poured(NormalLaw::hertz, true), 150, 100);
}

TEST(SoftReference, HertzWithoutRollingResistanceIsBitForBitTheFullLists) {
  compare(poured(NormalLaw::hertz, false), 150, 100);
}

TEST(SoftReference, LinearWithRollingResistanceIsBitForBitTheFullLists) {
  compare(poured(NormalLaw::linear, true), 150, 100);
}

TEST(SoftReference, PolydisperseShuffledIdsWithAccelIsBitForBitTheFullLists) {
  Case c = poured(NormalLaw::hertz, true);
  c.p = lattice(8, 8, 2000, 0.2, 0.05, 12);
  shuffle_ids(c.p, 3);
  c.use_accel = true;
  compare(c, 150, 100);
}

TEST(SoftReference, PeriodicSidesAreBitForBitTheFullLists) {
  // Periodic in x and y (the minimum image across two faces), walls in z; the lattice fills
  // the periodic cross-section so that pairs touch across it.
  Case c = poured(NormalLaw::hertz, true);
  c.vessel.periodic = {true, true, false};
  c.vessel.size = Vec3(8 * 1.05 * kD, 8 * 1.05 * kD, 40 * kD);
  c.p = lattice(8, 8, 2000, 0.0, 0.2, 13);
  compare(c, 150, 100);
}

TEST(SoftReference, AnAllPairsPeriodicBoxIsBitForBitTheFullLists) {
  // A periodic cube of 3.1 d, under four reaches: every pair is tested, no cells; a dense gas.
  Case c;
  const double side = 3.1 * kD;
  c.vessel = box(side, side, side, true);
  c.params = hertz(1e6, 0.25, 0.5, 0.3, 5e-6);
  c.params.rolling = RollingModel::constant_torque;
  c.params.particle.rolling_friction = 0.05;
  particles::ParticleStore p;
  for (std::size_t s = 0; s < 27; ++s) {
    CounterRng rng(14, RngStream::test, s);
    const std::size_t col = s % 3, row = (s / 3) % 3, layer = s / 9;
    const Vec3 x((static_cast<double>(col) + 0.5) * side / 3.0,
                 (static_cast<double>(row) + 0.5) * side / 3.0,
                 (static_cast<double>(layer) + 0.5) * side / 3.0);
    add_sphere(p, x, 0.2 * Vec3(rng.normal(), rng.normal(), rng.normal()), kD, kRho);
  }
  c.p = p;
  c.use_accel = true;  // no walls: the acceleration only stirs the gas
  compare(c, 200, 5);
}
