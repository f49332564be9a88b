// Verification of the event-driven engine against physical laws (issue 3 acceptance,
// docs/verification.md §1–2): conservation of linear and angular momentum (spin included) over many
// rough inelastic collisions; homogeneous cooling of smooth inelastic spheres (Haff's law, per
// collision and in time); an elastic hard-sphere gas conserving energy over 1e6 collisions with its
// collisional pressure on the Carnahan–Starling equation of state; a poured column that comes to
// rest; a size-ratio-10 mixture and growth mid-run. Each test states its tolerance and where it
// comes from; seeds are fixed.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>

#include "engine_fixtures.hpp"

using namespace spoutdem;
using namespace spoutdem::collisions;
using namespace spoutdem::collisions::testing;

namespace {

constexpr double kD = 2.5e-3;  // glass bead diameter, m
constexpr double kPi = std::numbers::pi;

/// Wall-clock of a test body, printed so that the runtime of each physics test is on record.
class Stopwatch {
 public:
  explicit Stopwatch(const char* name) : name_(name), t0_(std::chrono::steady_clock::now()) {}
  ~Stopwatch() {
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
    std::printf("%s: %.2f s\n", name_, s);
  }

 private:
  const char* name_;
  std::chrono::steady_clock::time_point t0_;
};

/// Total angular momentum about the origin, orbital plus spin: Σ m x × v + I ω, I = m d²/10.
Vec3 angular_momentum(const particles::ParticleStore& p) {
  Vec3 l = Vec3::Zero();
  for (std::size_t i = 0; i < p.size(); ++i)
    l += p.mass[i] * p.position[i].cross(p.velocity[i]) +
         0.1 * p.mass[i] * p.diameter[i] * p.diameter[i] * p.angular_velocity[i];
  return l;
}
/// The scale against which round-off in the angular momentum is judged: Σ |m x × v| + |I ω|.
double angular_momentum_scale(const particles::ParticleStore& p) {
  double s = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i)
    s += p.mass[i] * p.position[i].norm() * p.velocity[i].norm() +
         0.1 * p.mass[i] * p.diameter[i] * p.diameter[i] * p.angular_velocity[i].norm();
  return s;
}
double momentum_scale(const particles::ParticleStore& p) {
  double s = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) s += p.mass[i] * p.velocity[i].norm();
  return s;
}

/// Granular temperature k T = (2/3) <translational kinetic energy per sphere> (J).
double temperature(const particles::ParticleStore& p) {
  return 2.0 * translational_energy(p) / (3.0 * static_cast<double>(p.size()));
}

/// Side of a cubic box holding n spheres of diameter d at packing fraction phi.
double box_side(std::size_t n, double d, double phi) {
  return std::cbrt(static_cast<double>(n) * kPi * d * d * d / (6.0 * phi));
}

/// Carnahan–Starling radial distribution at contact, g(σ) = (1 − φ/2)/(1 − φ)³.
double g_contact_cs(double phi) {
  return (1.0 - 0.5 * phi) / std::pow(1.0 - phi, 3);
}

/// Enskog collision frequency per sphere, ω = 4 n σ² g(σ) sqrt(π kT/m) (Chapman & Cowling).
double enskog_frequency(double phi, double d, double kT, double m) {
  const double n = 6.0 * phi / (kPi * d * d * d);
  return 4.0 * n * d * d * g_contact_cs(phi) * std::sqrt(kPi * kT / m);
}

EngineParams smooth(double e) {
  const ContactParams c{.restitution = e, .tangential_restitution = -1.0, .friction = 0.0};
  return engine_params([&](EngineParams& ep_) {
    ep_.particle = c;
    ep_.wall = c;
  });
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// 1. Momentum conservation.

TEST(Physics, LinearAndAngularMomentumConservedInRoughInelasticCloud) {
  Stopwatch sw("LinearAndAngularMomentumConservedInRoughInelasticCloud");
  // A dense cloud of 20³ = 8000 rough inelastic spheres (e_n 0.9, β0 0.3, μ 0.2: sticking and
  // sliding contacts) that implodes (radial velocity −300/s × r), spins about z at 200 rad/s,
  // drifts, and sits off the origin, in a closed box so large that no sphere reaches a wall in
  // the run (asserted). With no external force and no wall impulse, P = Σ m v and L = Σ m x × v +
  // I ω about the origin are exact invariants: every pair impulse acts at the contact point, so
  // each collision conserves both, and free flight conserves m x × v. (In a periodic box L is not
  // conserved: a collision across the boundary has its lever arm off by a box length.)
  const double side = 0.15, a = 1.1 * kD;
  const geometry::Vessel v = box(side, side, side, false);
  const int ns = 20;
  particles::ParticleStore p =
      lattice_gas(box(ns * a, ns * a, ns * a, false), ns * ns * ns, kD, a, 1.0, 7);
  const Vec3 centre = Vec3(0.41, 0.47, 0.53) * side, spin(0.0, 0.0, 200.0), drift(0.3, -0.2, 0.1);
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3 rel = p.position[i] - Vec3(0.5 * ns * a, 0.5 * ns * a, 0.5 * ns * a);
    p.position[i] = centre + rel;
    p.velocity[i] += spin.cross(rel) + drift - 300.0 * rel;  // rim: ~8 m/s inwards, ~6 m/s around
  }
  const ContactParams cp{.restitution = 0.9, .tangential_restitution = 0.3, .friction = 0.2};
  // TC against inelastic collapse in the imploding core; elastic collisions conserve P, L too.
  EventEngine engine(v, engine_params([&](EngineParams& ep_) {
                       ep_.particle = cp;
                       ep_.wall = cp;
                       ep_.tc_s = 1e-6;
                     }));
  const Vec3 p0 = momentum(p), l0 = angular_momentum(p);
  const double ps = momentum_scale(p), ls = angular_momentum_scale(p);
  std::uint64_t pairs = 0, inelastic = 0;
  const double dt = 1e-4;
  for (int k = 0; k < 40; ++k) {
    const StepStats s = engine.advance(p, k * dt, dt);
    ASSERT_EQ(s.wall_events, 0u) << "the cloud reached a wall: the test premise fails";
    ASSERT_EQ(s.cap_hits, 0u);  // a frozen sphere would act as an external body
    ASSERT_EQ(s.overlaps, 0u);
    pairs += s.pair_events;
    inelastic += s.pair_events - s.elastic_events;
  }
  Vec3 l_spin = Vec3::Zero();
  for (std::size_t i = 0; i < p.size(); ++i)
    l_spin += 0.1 * p.mass[i] * p.diameter[i] * p.diameter[i] * p.angular_velocity[i];
  const double dp = (momentum(p) - p0).norm() / ps, dl = (angular_momentum(p) - l0).norm() / ls;
  std::printf(
      "pair collisions %llu (inelastic %llu): |ΔP|/Σ|p| %.3g, |ΔL|/Σ|l| %.3g, spin "
      "part |Σ I ω|/Σ|l| %.3g\n",
      static_cast<unsigned long long>(pairs), static_cast<unsigned long long>(inelastic), dp, dl,
      l_spin.norm() / ls);
  EXPECT_GT(pairs, 200000u);
  EXPECT_GT(inelastic, pairs / 2);
  // The spin took up a share of L that a wrong spin update or lever arm would leave unbalanced,
  // orders of magnitude above the tolerance below (the test discriminates).
  EXPECT_GT(l_spin.norm() / ls, 1e-6);
  // Round-off: each collision changes P and L by ~1e-16 of its two spheres' share, accumulating
  // as a random walk over ~60 collisions per sphere (measured: ~2e-16 of the scale). 1e-12
  // leaves four orders for other compilers and flags, and is far below any missing term.
  EXPECT_LT(dp, 1e-12);
  EXPECT_LT(dl, 1e-12);
}

TEST(Physics, PairRuleConservesMomentaForRandomCollisions) {
  Stopwatch sw("PairRuleConservesMomentaForRandomCollisions");
  // The rule alone, over 10⁴ random unequal pairs with spins and both friction regimes: P and L
  // about an arbitrary origin are conserved per collision, and the energy change is never
  // positive and equals ΔKE_n + ΔKE_t for sticking contacts (docs/verification.md §1).
  const ContactParams cp{.restitution = 0.7, .tangential_restitution = 0.35, .friction = 0.4};
  int sticking = 0, sliding = 0;
  double worst_p = 0.0, worst_l = 0.0, worst_e = 0.0;
  for (std::uint64_t s = 0; s < 10000; ++s) {
    CounterRng rng(5, RngStream::test, s);
    auto vec = [&](double sd) -> Vec3 {
      return sd * Vec3(rng.normal(), rng.normal(), rng.normal());
    };
    const double ra = 1e-3 * (0.5 + rng.uniform()), rb = 1e-3 * (0.5 + 5 * rng.uniform());
    Body a{vec(1.0), vec(500.0), 2500 * 4.0 / 3.0 * kPi * ra * ra * ra, ra};
    Body b{vec(1.0), vec(500.0), 2500 * 4.0 / 3.0 * kPi * rb * rb * rb, rb};
    const Vec3 n = vec(1.0).normalized();
    const Vec3 xb = vec(0.1), xa = xb + (ra + rb) * n;
    const Vec3 vab = (a.v - b.v) - (ra * a.omega + rb * b.omega).cross(n);
    if (n.dot(vab) >= 0.0) continue;  // not approaching
    auto L = [&](const Body& x, const Vec3& r) -> Vec3 {
      return x.mass * r.cross(x.v) + 0.4 * x.mass * x.radius * x.radius * x.omega;
    };
    auto E = [&](const Body& x) {
      return 0.5 * x.mass * x.v.squaredNorm() +
             0.2 * x.mass * x.radius * x.radius * x.omega.squaredNorm();
    };
    const Vec3 p0 = a.mass * a.v + b.mass * b.v, l0 = L(a, xa) + L(b, xb);
    const double e0 = E(a) + E(b);
    const double m_ab = a.mass * b.mass / (a.mass + b.mass);
    const double vn0 = n.dot(vab), vt0 = (vab - vn0 * n).norm();
    const Impulse imp = collide_pair(a, b, n, cp);
    (imp.sticking ? sticking : sliding)++;
    const double ps = a.mass * a.v.norm() + b.mass * b.v.norm() + p0.norm();
    worst_p = std::max(worst_p, (a.mass * a.v + b.mass * b.v - p0).norm() / ps);
    worst_l = std::max(worst_l, (L(a, xa) + L(b, xb) - l0).norm() /
                                    (L(a, xa).norm() + L(b, xb).norm() + l0.norm()));
    const double de = E(a) + E(b) - e0;
    EXPECT_LE(de, 1e-12 * e0);
    if (imp.sticking) {
      const double expected = -0.5 * m_ab * (1 - 0.49) * vn0 * vn0 -
                              0.5 * (2.0 / 7.0) * m_ab * (1 - 0.35 * 0.35) * vt0 * vt0;
      worst_e = std::max(worst_e, std::abs(de - expected) / e0);
    }
  }
  std::printf("sticking %d, sliding %d: worst ΔP %.3g, ΔL %.3g, ΔE vs formula %.3g\n", sticking,
              sliding, worst_p, worst_l, worst_e);
  EXPECT_GT(sticking, 1000);
  EXPECT_GT(sliding, 1000);
  // Round-off of O(10) operations on O(1) quantities: 1e-14 relative.
  EXPECT_LT(worst_p, 1e-14);
  EXPECT_LT(worst_l, 1e-14);
  EXPECT_LT(worst_e, 1e-13);
}

TEST(Physics, WallRuleEnergyLossAndSwitch) {
  Stopwatch sw("WallRuleEnergyLossAndSwitch");
  // A wall is the pair rule with m_b, R_b → ∞: ΔKE_n = −½ m (1 − e_w²) v_n² and, when sticking,
  // ΔKE_t = −½ (2/7) m (1 − β0_w²) v_t²; the switch is at (2/7)(1 + β0)|v_t| = μ (1 + e)|v_n|.
  const double e = 0.6, beta0 = 0.2;
  const double mu_star = (2.0 / 7.0) * (1 + beta0) * 1.0 / ((1 + e) * 2.0);  // v_t 1, v_n −2
  for (double mu : {0.95 * mu_star, 1.05 * mu_star}) {
    const ContactParams cp{.restitution = e, .tangential_restitution = beta0, .friction = mu};
    const double m = 1e-5, r = 1e-3;
    Body a{Vec3(1.0, 0.0, -2.0), Vec3::Zero(), m, r};
    auto E = [&](const Body& x) {
      return 0.5 * x.mass * x.v.squaredNorm() +
             0.2 * x.mass * x.radius * x.radius * x.omega.squaredNorm();
    };
    const double e0 = E(a);
    const Impulse imp = collide_wall(a, Vec3(0, 0, 1), cp);
    EXPECT_EQ(imp.sticking, mu > mu_star);
    EXPECT_NEAR(a.v.z(), e * 2.0, 1e-14);
    const double normal = -0.5 * m * (1 - e * e) * 4.0;
    if (imp.sticking) {
      EXPECT_NEAR(E(a) - e0, normal - 0.5 * (2.0 / 7.0) * m * (1 - beta0 * beta0), 1e-14 * e0);
      // The contact point reverses its slip: v_t' = −β0 v_t.
      const Vec3 vc = a.v - (r * a.omega).cross(Vec3(0, 0, 1));
      EXPECT_NEAR(vc.x(), -beta0, 1e-14);
    } else {
      EXPECT_NEAR(std::abs(imp.j.x()), mu * std::abs(imp.j.z()), 1e-14 * m);
      EXPECT_LT(E(a) - e0, normal);  // sliding loses more than the normal part alone
    }
  }
}

// ---------------------------------------------------------------------------------------------
// 2. Homogeneous cooling (Haff 1983).

TEST(Physics, HomogeneousCoolingFollowsHaffsLaw) {
  Stopwatch sw("HomogeneousCoolingFollowsHaffsLaw");
  // Smooth spheres (β0 = −1, μ = 0: no tangential impulse, no spin), e = 0.9, φ = 0.03, fully
  // periodic, N = 24³ = 13824 from a lattice with Maxwellian velocities. Each pair collision
  // loses (1 − e²) m_ab (g·n)² / 2; averaged over collisions of a Maxwellian gas (⟨(g·n)²⟩_coll =
  // 4 kT/m) that is (1 − e²) kT, so per collision per sphere c = 2 (pair events)/N:
  //   T(c) = T0 exp(−(1 − e²) c/3),
  // independent of density in Enskog theory (χ enters frequency and loss alike). Time form:
  // T(t) = T0/(1 + t/τ)², 1/τ = (1 − e²) ω0/6, ω0 the Enskog collision frequency at T0.
  const std::size_t side_n = 24, n = side_n * side_n * side_n;
  const double phi = 0.03, e = 0.9;
  const double side = box_side(n, kD, phi);
  const geometry::Vessel v = box(side, side, side, true);
  particles::ParticleStore p = lattice_gas(v, n, kD, side / (side_n + 1e-6), 1.0, 3);
  EventEngine engine(v, smooth(e));
  const double t0 = temperature(p), m = p.mass[0];
  const double omega0 = enskog_frequency(phi, kD, t0, m);
  const double tau = 6.0 / ((1 - e * e) * omega0);
  std::uint64_t pairs = 0;
  double worst_c = 0.0, worst_t = 0.0, c = 0.0;
  const double dt = 1e-3;
  int k = 0;
  for (; c < 10.0 && k < 1000; ++k) {
    const StepStats s = engine.advance(p, k * dt, dt);
    ASSERT_EQ(s.overlaps, 0u);
    ASSERT_EQ(s.cap_hits, 0u);
    pairs += s.pair_events;
    c = 2.0 * static_cast<double>(pairs) / static_cast<double>(n);
    const double t = (k + 1) * dt;
    const double ratio = temperature(p) / t0;
    const double haff_c = std::exp(-(1 - e * e) * c / 3.0);
    const double haff_t = 1.0 / ((1 + t / tau) * (1 + t / tau));
    worst_c = std::max(worst_c, std::abs(ratio / haff_c - 1));
    worst_t = std::max(worst_t, std::abs(ratio / haff_t - 1));
    if (k % 10 == 0 || c >= 10.0)
      std::printf("t %.3f s c %.2f: T/T0 %.5f, exp(-(1-e²)c/3) %.5f, 1/(1+t/τ)² %.5f\n", t, c,
                  ratio, haff_c, haff_t);
  }
  std::printf(
      "Haff: %d steps, T/T0 = %.4f at c = %.2f; worst deviation per collision %.4f, in "
      "time %.4f\n",
      k, temperature(p) / t0, c, worst_c, worst_t);
  ASSERT_GE(c, 10.0);
  // Per collision: the homogeneous cooling state is not Maxwellian (Sonine a2 ≈ −0.015 at e 0.9,
  // van Noije & Ernst 1998), which changes the loss per collision by ~a2/4 ≈ 0.4 %; the lattice
  // start biases the first collisions towards fast-approaching neighbours (measured: 0.4 % extra
  // loss by c ≈ 2, shrinking later); the collision-by-collision noise of the cumulative loss is
  // ~1/sqrt(7e4 collisions) of the 47 % lost ≈ 0.2 %; velocity correlations at φ = 0.03 and
  // the onset of clustering by c = 10 are below 1 %. 1.5 % bounds the sum.
  EXPECT_LT(worst_c, 0.015);
  // In time: also the Enskog frequency with Carnahan–Starling g(σ) at φ = 0.03 (good to ~1 %
  // at low density), a2's effect on the frequency (a2/16), and the lattice start, which has no
  // pair near contact until the positions randomise (a lag of ~1 % here); 3 %.
  EXPECT_LT(worst_t, 0.03);
}

// ---------------------------------------------------------------------------------------------
// 3. Elastic hard-sphere gas: energy and the Carnahan–Starling equation of state.

TEST(Physics, ElasticGasConservesEnergyAndMatchesCarnahanStarling) {
  Stopwatch sw("ElasticGasConservesEnergyAndMatchesCarnahanStarling");
  // N = 16³ = 4096 smooth elastic spheres at φ = 0.3 in a periodic box. Pressure from the
  // collision virial: P V = N kT + W/(3 t), W = Σ r_ab · Δp_a over the collisions (positive for
  // hard-sphere repulsion; StepStats::collision_virial_J), so Z = P V/(N kT) = 1 + W/(3 N kT t),
  // against Carnahan & Starling (1969) Z = (1 + φ + φ² − φ³)/(1 − φ)³ = 3.974 at φ = 0.3.
  const std::size_t side_n = 16, n = side_n * side_n * side_n;
  const double phi = 0.3;
  const double side = box_side(n, kD, phi);
  const geometry::Vessel v = box(side, side, side, true);
  particles::ParticleStore p = lattice_gas(v, n, kD, side / (side_n + 1e-6), 1.0, 17);
  EventEngine engine(v, smooth(1.0));
  const double e_start = p.kinetic_energy();
  const double kT = temperature(p);
  const double omega = enskog_frequency(phi, kD, kT, p.mass[0]);
  // dt = 2/ω: ~N pair events, ~2 collisions per sphere, per step. Equilibrate for 25 steps
  // (~50 collisions per sphere), which melts the simple cubic start.
  const double dt = 2.0 / omega;
  int k = 0;
  std::uint64_t collisions = 0;
  for (; k < 25; ++k) {
    const StepStats s = engine.advance(p, k * dt, dt);
    ASSERT_EQ(s.overlaps, 0u);
    collisions += s.pair_events;
  }
  // Measure in 10 blocks of 25 steps (~50 collisions per sphere each, far beyond the pressure's
  // correlation time of a few collisions), for the statistical error of the mean.
  constexpr int kBlocks = 10, kSteps = 25;
  std::vector<double> z(kBlocks);
  for (int b = 0; b < kBlocks; ++b) {
    double w = 0.0;
    for (int s = 0; s < kSteps; ++s, ++k) {
      const StepStats st = engine.advance(p, k * dt, dt);
      ASSERT_EQ(st.overlaps, 0u);
      ASSERT_EQ(st.cap_hits, 0u);
      ASSERT_EQ(st.elastic_events, 0u);  // TC off: nothing made elastic by the TC model
      collisions += st.pair_events;
      w += st.collision_virial_J;
    }
    z[b] = 1.0 + w / (3.0 * static_cast<double>(n) * kT * kSteps * dt);
  }
  double mean = 0.0, var = 0.0;
  for (double x : z) mean += x / kBlocks;
  for (double x : z) var += (x - mean) * (x - mean) / (kBlocks - 1);
  const double err = std::sqrt(var / kBlocks);
  const double z_cs = (1 + phi + phi * phi - phi * phi * phi) / std::pow(1 - phi, 3);
  const double drift = std::abs(p.kinetic_energy() - e_start) / e_start;
  std::printf(
      "elastic gas: %llu collisions, relative energy drift %.3g; Z = %.4f ± %.4f, "
      "Carnahan–Starling %.4f, ratio %.4f\n",
      static_cast<unsigned long long>(collisions), drift, mean, err, z_cs, mean / z_cs);
  EXPECT_GE(collisions, 1000000u);
  // Energy: each elastic collision is exact but for ~1e-16 relative round-off of the two
  // energies; over 1e6 collisions as a random walk that is ~1e-13 of the total. 1e-11.
  EXPECT_LT(drift, 1e-11);
  // The mean is precise: its statistical error must be far below the 2 % criterion.
  EXPECT_LT(err / z_cs, 0.004);
  // Carnahan–Starling is 0.26 % below accurate simulation data at φ = 0.3; the finite-size
  // correction for N = 4096 is O(1/N); 2 % is the criterion.
  EXPECT_NEAR(mean / z_cs, 1.0, 0.02);
  // Sharper: Kolafa, Labík & Malijevský (PCCP 6 (2004) 2335), Z = (1 + φ + φ² − 2/3 φ³ (1 + φ))
  // /(1 − φ)³ = 3.9843, fits the simulation data to better than 0.1 % here: within 0.5 % (≫ the
  // 0.05 % statistical error above plus the O(1/N) finite-size shift) catches a wrong virial
  // factor.
  const double z_klm =
      (1 + phi + phi * phi - 2.0 / 3.0 * phi * phi * phi * (1 + phi)) / std::pow(1 - phi, 3);
  std::printf("Kolafa–Labík–Malijevský %.4f, ratio %.4f\n", z_klm, mean / z_klm);
  EXPECT_NEAR(mean / z_klm, 1.0, 0.005);
}

// ---------------------------------------------------------------------------------------------
// 4. A poured column comes to rest.

TEST(Physics, PouredColumnComesToRest) {
  Stopwatch sw("PouredColumnComesToRest");
  // 1000 spheres (2.5 mm glass, e_n 0.5, β0 0.33, μ 0.3, walls alike) in a closed box with a
  // 15 d × 15 d floor fall as a loose column (lattice of spacing 1.2 d, 7 layers, 3 d above the
  // floor) and settle into a bed ~4 layers deep. Gravity is a kick g dt before every flow step
  // of dt = 1e-4 s (as sim does); TC model with tc = 1e-4 s against inelastic collapse.
  const double lx = 15 * kD, lz = 40 * kD, dt = 1e-4, g = 9.81;
  const geometry::Vessel v = box(lx, lx, lz, false);
  particles::ParticleStore p = lattice_gas(v, 1000, kD, 1.2 * kD, 0.05, 23);
  for (auto& x : p.position) x.z() += 3 * kD;
  const ContactParams cp{.restitution = 0.5, .tangential_restitution = 0.33, .friction = 0.3};
  EngineParams ep = engine_params([&](EngineParams& ep_) {
    ep_.particle = cp;
    ep_.wall = cp;
    ep_.tc_s = 1e-4;
  });
  EventEngine engine(v, ep);
  const std::size_t n = p.size();
  const double m_total = static_cast<double>(n) * p.mass[0];
  auto centre_height = [&] {
    double z = 0.0;
    for (const auto& x : p.position) z += x.z() / static_cast<double>(n);
    return z;
  };
  const double pe0 = m_total * g * (centre_height() - 0.5 * kD);  // above the resting height
  std::uint32_t worst_events = 0;
  std::uint64_t cap_hits = 0, collisions = 0;
  constexpr int kSteps = 3000;  // 0.3 s: the column lands by ~0.06 s
  double ke_peak = 0.0, z_late = 0.0;
  for (int k = 0; k < kSteps; ++k) {
    for (auto& u : p.velocity) u.z() -= g * dt;
    const StepStats s = engine.advance(p, k * dt, dt);
    ASSERT_EQ(s.overlaps, 0u) << "step " << k;
    worst_events = std::max(worst_events, s.max_particle_events);
    cap_hits += s.cap_hits;
    collisions += s.collisions();
    for (const CapHit& h : s.cap_reports)
      std::printf("step %d: cap hit by sphere %zu (partner %lld)\n", k, h.index,
                  static_cast<long long>(h.partner));
    ke_peak = std::max(ke_peak, p.kinetic_energy());
    if (k == kSteps - 501) z_late = centre_height();
  }
  const double ke = p.kinetic_energy(), zc = centre_height();
  const double v_rms = std::sqrt(2.0 * translational_energy(p) / m_total);
  double zmin = lz;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& x = p.position[i];
    const double r = 0.5 * p.diameter[i];
    zmin = std::min(zmin, x.z() - r);
    for (int k = 0; k < 3; ++k) {  // inside the box, to the overlap diagnostic's 1e-9
      EXPECT_GE(x[k] - r, -1e-9 * r) << i;
      EXPECT_LE(x[k] + r, v.size[k] + 1e-9 * r) << i;
    }
  }
  // Bed height at packing fraction φ: H = N V_p/(A φ); centre of mass ≈ H/2.
  const double vp = kPi * kD * kD * kD / 6.0;
  const double h_loose = static_cast<double>(n) * vp / (lx * lx * 0.50);
  const double h_dense = static_cast<double>(n) * vp / (lx * lx * 0.66);
  std::printf(
      "poured column: %llu collisions, max per sphere per step %u, cap hits %llu; KE "
      "peak/PE0 %.3g, final KE/peak %.3g, v_rms %.2f g dt; centre of mass %.3f d "
      "(packed range %.2f–%.2f d), moved %.2g d in the last 500 steps, lowest %.3g d\n",
      static_cast<unsigned long long>(collisions), worst_events,
      static_cast<unsigned long long>(cap_hits), ke_peak / pe0, ke / ke_peak, v_rms / (g * dt),
      zc / kD, 0.5 * h_dense / kD, 0.5 * h_loose / kD, (zc - z_late) / kD, zmin / kD);
  // Bounded work: no sphere reached the cap (1000 collisions per step); the busiest one stays
  // far below it.
  EXPECT_EQ(cap_hits, 0u);
  EXPECT_LT(worst_events, 100u);
  // Kinetic energy decays: the impact converts ~the whole potential energy into motion, the
  // bed then dissipates it; a thousandth of the peak is left. At rest the scheme's floor is set
  // by the kick: every step each sphere gains g dt, undone by collisions along contact chains
  // ~4 spheres deep, and with tc = dt most of those collisions are elastic (measured: 97 %),
  // so residual speeds are a few g dt (~5 mm/s, settling to ~4 g dt by 0.6 s); 10 g dt (1 cm/s,
  // 0.4 µm per step) is rest next to the ~0.4 m/s impact.
  EXPECT_GT(ke_peak, 0.2 * pe0);
  EXPECT_LT(ke, 1e-3 * ke_peak);
  EXPECT_LT(v_rms, 10 * g * dt);
  // Neither sinks nor stalls: the bed stays on the floor (no sphere below it, asserted above),
  // all steps ran, and its height holds still over the last 0.05 s: within 1e-2 d (measured
  // 5e-3 d of slow compaction under the kicks; a bed sinking through the floor or through
  // itself would move by diameters).
  EXPECT_GE(zmin, -1e-9 * kD);
  EXPECT_LT(std::abs(zc - z_late), 1e-2 * kD);
  // A poured random packing of monodisperse frictional spheres lies between random loose (~0.55)
  // and random close (0.64) packing, looser near the walls of a 15 d box: φ ∈ [0.50, 0.66] is
  // the generous bound on the centre-of-mass height H/2.
  EXPECT_GT(zc, 0.5 * h_dense);
  EXPECT_LT(zc, 0.5 * h_loose);
}

// ---------------------------------------------------------------------------------------------
// 5. Size ratio 10 and growth.

namespace {

/// Periodic box of side 40 d: four spheres of 10 d and small spheres of d on a lattice of
/// spacing 1.6 d wherever clear of the large ones; Gaussian velocities, zero total momentum.
particles::ParticleStore bidisperse(const geometry::Vessel& v) {
  particles::ParticleStore p;
  const double big = 10 * kD, side = v.size.x();
  const Vec3 centres[4] = {Vec3(0.25, 0.25, 0.25) * side, Vec3(0.75, 0.75, 0.25) * side,
                           Vec3(0.75, 0.25, 0.75) * side, Vec3(0.25, 0.75, 0.75) * side};
  for (int k = 0; k < 4; ++k) {
    CounterRng rng(41, RngStream::test, 100000 + k);
    add_sphere(p, centres[k], 0.1 * Vec3(rng.normal(), rng.normal(), rng.normal()), big);
  }
  const double a = 1.6 * kD;
  const int n = static_cast<int>(side / a);
  std::uint64_t s = 0;
  for (int iz = 0; iz < n; ++iz)
    for (int iy = 0; iy < n; ++iy)
      for (int ix = 0; ix < n; ++ix, ++s) {
        const Vec3 x((ix + 0.5) * a, (iy + 0.5) * a, (iz + 0.5) * a);
        bool clear = true;
        for (const Vec3& c : centres) clear = clear && (x - c).norm() > 0.5 * (big + kD) + 0.1 * kD;
        if (!clear) continue;
        CounterRng rng(41, RngStream::test, s);
        add_sphere(p, x, Vec3(rng.normal(), rng.normal(), rng.normal()), kD);
      }
  const Vec3 mom = momentum(p);
  double m = 0.0;
  for (double x : p.mass) m += x;
  for (auto& u : p.velocity) u -= mom / m;
  return p;
}

/// Overlaps of sphere i with the others (minimum image) if its diameter were d.
int overlaps_if(const particles::ParticleStore& p, const geometry::Vessel& v, std::size_t i,
                double d) {
  int count = 0;
  for (std::size_t j = 0; j < p.size(); ++j) {
    if (j == i) continue;
    Vec3 r = p.position[i] - p.position[j];
    for (int k = 0; k < 3; ++k)
      if (v.periodic[k]) r[k] = min_image(r[k], v.size[k]);
    if (r.norm() < 0.5 * (d + p.diameter[j])) ++count;
  }
  return count;
}

}  // namespace

TEST(Physics, BidisperseSizeRatioTenAndGrowthRunClean) {
  Stopwatch sw("BidisperseSizeRatioTenAndGrowthRunClean");
  // Four 25 mm spheres among 14889 2.5 mm spheres (size ratio 10, mass ratio 1000), rough and
  // inelastic (e 0.9, β0 0.3, μ 0.2), fully periodic (so momentum is conserved), no gravity.
  const double side = 40 * kD;
  const geometry::Vessel v = box(side, side, side, true);
  particles::ParticleStore p = bidisperse(v);
  EngineParams ep = engine_params([&](EngineParams& ep_) {
    ep_.particle = {.restitution = 0.9, .tangential_restitution = 0.3, .friction = 0.2};
    ep_.tc_s = 1e-6;
  });
  EventEngine engine(v, ep);
  const Vec3 p0 = momentum(p);
  const double ps = momentum_scale(p);
  double e_prev = p.kinetic_energy();
  std::uint64_t collisions = 0, with_large = 0;
  std::vector<EventRecord> log;
  engine.record_events(&log);
  const double dt = 1e-3;
  int k = 0;
  auto run = [&](int steps) {
    for (int s = 0; s < steps; ++s, ++k) {
      log.clear();
      const StepStats st = engine.advance(p, k * dt, dt);
      ASSERT_EQ(st.overlaps, 0u) << "step " << k;
      ASSERT_EQ(st.cap_hits, 0u) << "step " << k;
      ASSERT_EQ(engine.count_overlaps(p), 0u) << "step " << k;
      collisions += st.collisions();
      for (const EventRecord& r : log)
        if (r.kind == EventKind::pair && (r.i < 4 || r.j < 4)) ++with_large;
      // No kick: the energy never grows (inelastic collisions; round-off 1e-12).
      const double e = p.kinetic_energy();
      ASSERT_LE(e, e_prev * (1 + 1e-12)) << "step " << k;
      e_prev = e;
    }
  };
  run(20);
  if (HasFatalFailure()) return;
  // Momentum is conserved while no growth changes a mass: round-off as in the cloud test.
  const double dp0 = (momentum(p) - p0).norm() / ps;
  EXPECT_LT(dp0, 1e-12);

  // Grow a small sphere by 50 % where that creates contact: the small sphere with the most
  // neighbours within 1.5 d (checked below to overlap after growth).
  std::size_t small = 4;
  int best = 0;
  for (std::size_t i = 4; i < std::min<std::size_t>(p.size(), 2000); ++i) {
    const int c = overlaps_if(p, v, i, 1.5 * kD);
    if (c > best) {
      best = c;
      small = i;
    }
  }
  ASSERT_GT(best, 0) << "no small sphere where growth creates contact";
  const GrowthResult g1 = engine.set_diameter(p, small, 1.5 * kD, 1.5 * 1.5 * 1.5 * p.mass[small]);
  EXPECT_FALSE(g1.shrunk);
  EXPECT_EQ(g1.diameter_m, 1.5 * kD);
  EXPECT_EQ(overlaps_if(p, v, small, 1.5 * kD), 0);
  EXPECT_EQ(engine.count_overlaps(p), 0u);
  // The grown sphere is moved at most by its growth in radius (0.25 d): clearing contacts is a
  // local repair, not a relocation.
  EXPECT_LE(g1.displacement_m, 0.25 * kD);
  // Grow a large sphere by 50 % (10 d → 15 d): it now overlaps many small spheres.
  const int covered = overlaps_if(p, v, 0, 15 * kD);
  EXPECT_GT(covered, 5);
  const GrowthResult g2 = engine.set_diameter(p, 0, 15 * kD, 1.5 * 1.5 * 1.5 * p.mass[0]);
  EXPECT_FALSE(g2.shrunk);  // a gas at φ ≈ 0.15 has room: the small spheres are pushed aside
  EXPECT_EQ(g2.diameter_m, 15 * kD);
  EXPECT_EQ(overlaps_if(p, v, 0, 15 * kD), 0);
  EXPECT_EQ(engine.count_overlaps(p), 0u);
  // At most its growth in radius, 2.5 d (before the fix in growth.cpp the overlap-weighted sum
  // of its ~370 contact normals threw it 17 d across the box).
  EXPECT_LE(g2.displacement_m, 2.5 * kD);
  std::printf(
      "growth: small sphere with %d new contacts, %d passes, moved %.3g d; large sphere "
      "with %d new contacts, %d passes, moved %.3g d, shrunk %d, d %.4g d\n",
      best, g1.passes, g1.displacement_m / kD, covered, g2.passes, g2.displacement_m / kD,
      static_cast<int>(g2.shrunk), g2.diameter_m / kD);
  e_prev = p.kinetic_energy();
  const Vec3 p1 = momentum(p);
  run(20);
  if (HasFatalFailure()) return;
  const double dp1 = (momentum(p) - p1).norm() / momentum_scale(p);
  EXPECT_LT(dp1, 1e-12);
  std::printf(
      "bidisperse: %zu spheres, %llu collisions, %llu with a large sphere; momentum "
      "change %.3g before and %.3g after growth\n",
      p.size(), static_cast<unsigned long long>(collisions),
      static_cast<unsigned long long>(with_large), dp0, dp1);
  EXPECT_GT(with_large, 100u);
}
