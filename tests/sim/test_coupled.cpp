// The coupled step with a gas phase (issue 5): a 1.5 mm glass sphere in an upward air stream at
// its Koch–Hill terminal velocity hovers (drag, buoyancy through −V_p ∇p, gravity and the exact
// relaxation together), also in the compressed ideal gas, whose drag takes the local density,
// and a coupled run stopped half-way and continued from its state (as a resume from a
// checkpoint does) ends bit for bit where the uninterrupted run ends.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "spoutdem/closures/drag.hpp"
#include "spoutdem/config/manifest.hpp"
#include "spoutdem/grid/field.hpp"
#include "spoutdem/sim/simulation.hpp"
#include "testutil/same_state.hpp"
#include "testutil/testutil.hpp"

using namespace spoutdem;

namespace {

config::ParsedManifest hover_manifest() {
  return config::load_manifest(testutil::source_dir() / "tests/data/coupled/hover.json");
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

}  // namespace

TEST(Coupled, SphereHoversInAStreamAtItsTerminalVelocity) {
  // The manifest's background velocity is the closed form u_t (6.0301 m/s). A relative drag
  // error δ would accelerate the sphere towards a slip of (1 − δ) u_t: after 2 s ≈ 3.3 response
  // times (τ ≈ u_t/g) its speed would be ≈ 0.96 δ u_t; the bound 0.002 u_t catches δ ≥ 0.2 %.
  // The sphere's own volume in a 4 cm cell (smooth kernel, ε_p ~ 1e-6) raises F0 by ~0.2 % of
  // that (3 sqrt(ε_p/2)).
  const auto m = hover_manifest();
  const double ut =
      closures::terminal_velocity_koch_hill_closed_form(0.0015, 2505.0, 1.2, 1.8e-5, 9.81);
  ASSERT_NEAR(m.config.gas->background_velocity_m_s, ut, 1e-6 * ut);  // the stream is u_t
  sim::Simulation sim(m.config, sim::initial_state(m.config));
  const double z0 = sim.state().particles.position[0].z();
  while (!sim.finished()) sim.step();
  const Vec3 v = sim.state().particles.velocity[0];
  EXPECT_LT(v.norm(), 0.002 * ut) << v.transpose();
  EXPECT_LT(std::abs(sim.state().particles.position[0].z() - z0), 0.01);  // stayed within 1 cm
  ASSERT_NE(sim.last_gas_stats(), nullptr);
  EXPECT_TRUE(sim.last_gas_stats()->pressure.converged);
  EXPECT_LT(std::abs(sim.last_gas_stats()->global_imbalance_kg_s), 1e-9);
  EXPECT_EQ(sim.clipped_cells(), 0);
}

TEST(Coupled, SphereHoversInCompressedIdealGasAtTheLocalTerminalVelocity) {
  // The same sphere in the isothermal ideal gas at 4 atm: ρ_f = p M/(R T) = 4.8163 kg/m³ while
  // /gas/density_kg_m3 stays 1.2 (the reference, used only for the start). The stream is the
  // Koch–Hill terminal velocity at the local density, 3.035 m/s; with the reference density the
  // drag would balance the weight only at 6.03 m/s and the sphere would fall to the floor, 0.2 m
  // below, within the run (measured: 0.19 m down, 0.18 m/s, when the drag takes 1.2). The
  // hydrostatic variation of ρ_f between the floor and the sphere is 2e-5 of it (ρ g z / p), and
  // the start's pressure field (hydrostatic at 1.2 kg/m³) relaxes within the first steps; the
  // bound is the one of SphereHoversInAStreamAtItsTerminalVelocity.
  auto m = hover_manifest();
  auto& gas = *m.config.gas;
  gas.density_model = config::DensityModel::ideal_gas;
  gas.outlet_pressure_Pa = 4.0 * 101325.0;
  const double rho_local =
      gas.outlet_pressure_Pa * gas.molar_mass_kg_mol / (8.314462618 * gas.temperature_K);
  ASSERT_NEAR(rho_local, 4.8163, 1e-4);
  ASSERT_EQ(gas.density_kg_m3, 1.2);
  const double ut =
      closures::terminal_velocity_koch_hill_closed_form(0.0015, 2505.0, rho_local, 1.8e-5, 9.81);
  ASSERT_NEAR(ut, 3.03, 0.01);
  gas.background_velocity_m_s = ut;
  sim::Simulation sim(m.config, sim::initial_state(m.config));
  const double z0 = sim.state().particles.position[0].z();
  while (!sim.finished()) sim.step();
  const Vec3 v = sim.state().particles.velocity[0];
  EXPECT_LT(v.norm(), 0.002 * ut) << v.transpose();
  EXPECT_LT(std::abs(sim.state().particles.position[0].z() - z0), 0.01);
  ASSERT_NE(sim.last_gas_stats(), nullptr);
  EXPECT_TRUE(sim.last_gas_stats()->pressure.converged);
}

TEST(Coupled, ContinuingFromAMidRunStateIsBitForBit) {
  auto m = hover_manifest();
  m.config.run.end_time_s = 0.4;
  sim::Simulation whole(m.config, sim::initial_state(m.config));
  while (!whole.finished()) whole.step();

  sim::Simulation first(m.config, sim::initial_state(m.config));
  while (first.state().step < 150) first.step();
  const sim::SimState half = first.state();  // what a checkpoint holds
  ASSERT_FALSE(half.gas_p.empty());
  sim::Simulation rest(m.config, half);
  while (!rest.finished()) rest.step();

  const auto& a = whole.state();
  const auto& b = rest.state();
  EXPECT_EQ(std::memcmp(&a.time_s, &b.time_s, sizeof(double)), 0);
  a.for_each_array([&](const char* name, const std::vector<double>& va) {
    b.for_each_array([&](const char* nb, const std::vector<double>& vb) {
      if (std::string(name) == nb) {
        EXPECT_TRUE(same_bits(va, vb)) << name;
      }
    });
  });
  EXPECT_EQ(std::memcmp(a.particles.velocity.data(), b.particles.velocity.data(), sizeof(Vec3)), 0);
  EXPECT_EQ(std::memcmp(a.particles.position.data(), b.particles.position.data(), sizeof(Vec3)), 0);
}

TEST(Coupled, SettlingSphereFollowsTheDragLawTransient) {
  // jobs/settling.json: a 2.5 mm glass sphere released at rest in still air. Reference: the
  // equation of motion m dv/dt = −(ρ_p − ρ_f) V g − 3π μ d F(Re) v with the dilute Koch–Hill
  // F = 1 + ½ F3(0) Re, written out here and integrated by RK4 at 1e-5 s (independent of the
  // closures module and of the exact-relaxation integrator). After 0.4 s (v ≈ −3.6 m/s) the
  // coupled run agrees within 0.5 %: the sphere's own ε_p ~ 3e-4 in its cells changes F by
  // ~0.1 % at Re ~ 600, and the drag is evaluated at the start-of-step slip (1e-4 s steps).
  const auto m = config::load_manifest(testutil::source_dir() / "jobs/settling.json");
  sim::Simulation sim(m.config, sim::initial_state(m.config));
  while (!sim.finished()) sim.step();
  const double d = 0.0025, rp = 2505.0, rf = 1.2, mu = 1.8e-5, g = 9.81;
  const double mass = rp * M_PI / 6.0 * d * d * d, vol = M_PI / 6.0 * d * d * d;
  auto accel = [&](double v) {
    const double re = rf * std::abs(v) * d / mu;
    const double f = 1.0 + 0.5 * (0.0673 + 0.0232) * re;
    return -(rp - rf) * vol * g / mass - 3.0 * M_PI * mu * d * f * v / mass;
  };
  double v = 0.0;
  const double h = 1e-5;
  for (int i = 0; i < 40000; ++i) {
    const double k1 = accel(v), k2 = accel(v + 0.5 * h * k1), k3 = accel(v + 0.5 * h * k2),
                 k4 = accel(v + h * k3);
    v += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  const Vec3 got = sim.state().particles.velocity[0];
  EXPECT_NEAR(got.z() / v, 1.0, 5e-3) << "coupled " << got.z() << " reference " << v;
  EXPECT_LT(std::hypot(got.x(), got.y()), 1e-3 * std::abs(v));
}

TEST(Coupled, AdaptiveStepFollowsTheGasLimitAndContinuesBitForBit) {
  // /numerics/adaptive_dt with a generous maximum (0.01 s): every step is the gas limit
  // min(CFL 0.5 h/u, viscous) ≈ 0.5 × 0.04 m / 6.03 m/s = 3.3 ms, the last one clipped to land on
  // end_time exactly; the step depends only on the state, so continuing from a mid-run state
  // takes the same steps.
  auto m = hover_manifest();
  m.config.run.end_time_s = 0.4;
  m.config.numerics.adaptive_dt = true;
  m.config.numerics.flow_dt_s = 0.01;
  sim::Simulation whole(m.config, sim::initial_state(m.config));
  std::uint64_t steps = 0;
  while (!whole.finished()) {
    const double before = whole.state().time_s;
    whole.step();
    ++steps;
    const double dt = whole.state().time_s - before;
    EXPECT_LE(dt, 0.5 * 0.04 / 6.03 * 1.001) << "step " << steps;
  }
  EXPECT_EQ(whole.state().time_s, 0.4);
  EXPECT_GE(steps, 120u);  // 0.4 s / 3.3 ms
  EXPECT_LE(steps, 125u);
  EXPECT_LT(whole.state().particles.velocity[0].norm(), 0.002 * 6.03);

  sim::Simulation first(m.config, sim::initial_state(m.config));
  while (first.state().step < 50) first.step();
  sim::Simulation rest(m.config, first.state());
  while (!rest.finished()) rest.step();
  EXPECT_EQ(rest.state().step, whole.state().step);
  EXPECT_TRUE(same_bits(rest.state().gas_p, whole.state().gas_p));
  EXPECT_EQ(std::memcmp(rest.state().particles.velocity.data(),
                        whole.state().particles.velocity.data(), sizeof(Vec3)),
            0);
}

namespace {

/// A job of `count` glass beads of diameter d in a closed box (no gas), and its store with the
/// beads' diameters and masses set and everything else at rest (positions to be placed).
struct Beads {
  config::JobConfig job;
  sim::SimState state;
};
Beads glass_beads(const char* id, std::size_t count, double d, const Vec3& box) {
  Beads b;
  b.job.id = id;
  b.job.vessel.width_m = box.x();
  b.job.vessel.depth_m = box.y();
  b.job.vessel.height_m = box.z();
  b.job.particles.count = count;
  b.job.particles.size = config::ListPsd{{d}};
  b.state.particles.resize(count);
  for (std::size_t i = 0; i < count; ++i) {
    b.state.particles.id[i] = i;
    b.state.particles.diameter[i] = d;
    b.state.particles.mass[i] = 2500 * M_PI / 6 * d * d * d;
    b.state.particles.last_collision_time[i] = -INFINITY;
  }
  return b;
}

/// A bed of 900 beads (2.5 mm, restitution
/// 0.97, friction 0.1: the manifest's contact defaults) dropped from a loose lattice onto the
/// floor and left to settle for 0.15 s in flow steps of 1e-4 s, with the manifest's TC default
/// or with tc_s given: its cap hits and overlaps.
struct Settled {
  std::uint64_t cap_hits = 0;
  std::uint64_t overlaps = 0;
};
Settled settle_bed(const double* tc_s) {
  const double d = 2.5e-3;
  Beads b = glass_beads("bed", 900, d, Vec3(0.025, 0.025, 0.2));
  config::JobConfig& job = b.job;
  job.run.end_time_s = 0.15;
  if (tc_s != nullptr) job.collisions.tc_s = *tc_s;
  job.collisions.max_events_per_particle_per_step = 100;  // bounds the collapsing run's cost
  job.numerics.flow_dt_s = 1e-4;
  sim::SimState& s = b.state;
  for (std::size_t i = 0; i < 900; ++i) {
    const double a = 1.1 * d;
    const std::size_t x = i % 9, y = (i / 9) % 9, z = i / 81;
    s.particles.position[i] = Vec3((x + 0.6) * a, (y + 0.6) * a, (z + 0.6) * a);
    s.particles.velocity[i] = Vec3(0.01 * std::sin(1.0 * i), 0.01 * std::cos(1.3 * i), 0.0);
  }
  sim::Simulation sim(job, s);
  Settled out;
  while (!sim.finished()) {
    sim.step();
    out.overlaps += sim.last_step_stats().overlaps;
  }
  out.cap_hits = sim.state().event_cap_hits;
  return out;
}

}  // namespace

TEST(Defaults, ASettlingBedWithTheDefaultTcModelNeverReachesTheEventCap) {
  // Issue 13: a bed at rest with restitution 0.97 and the TC model off collapses inelastically
  // (spheres at the event cap step after step); the manifest's default tc_s (1e-5 s) is what
  // keeps a new user's bed from it. The same bed with tc_s = 0 shows the collapse, so the test
  // can tell the two apart.
  EXPECT_EQ(config::JobConfig{}.collisions.tc_s, 1e-5);
  const Settled with_default = settle_bed(nullptr);
  EXPECT_EQ(with_default.cap_hits, 0u);
  EXPECT_EQ(with_default.overlaps, 0u);
  const double off = 0.0;
  const Settled without = settle_bed(&off);
  EXPECT_GT(without.cap_hits, 0u);
}

TEST(Guards, ANonFiniteParticleStateStopsTheStepNamingTheParticle) {
  // Issue 13 item 3: a NaN must stop the run with what and where instead of reaching a
  // checkpoint. One particle with a NaN spin (nothing in a wall-free flight reads it) in free
  // fall: the step throws a GuardError, naming the particle and the field, and the state is the
  // one at the start of the step, bit for bit (what the worker writes as the last good state).
  Beads b = glass_beads("nan", 2, 2.5e-3, Vec3(0.1, 0.1, 0.1));
  config::JobConfig& job = b.job;
  job.run.end_time_s = 0.01;
  job.collisions.particle_particle = false;
  job.numerics.flow_dt_s = 1e-3;
  sim::SimState& s = b.state;
  for (std::size_t i = 0; i < 2; ++i) {
    s.particles.id[i] = 6 + i;
    s.particles.position[i] = Vec3(0.03 + 0.04 * i, 0.05, 0.05);
  }
  s.particles.angular_velocity[1] = Vec3(0.0, std::nan(""), 0.0);
  sim::Simulation sim(job, s);
  try {
    sim.step();
    FAIL() << "a NaN passed the step";
  } catch (const sim::GuardError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("particle 7 has a non-finite angular velocity after step 1"),
              std::string::npos)
        << what;
  }
  EXPECT_TRUE(sim.failed());
  EXPECT_EQ(sim.state().step, 0u);
  testutil::expect_same_state(sim.state(), s);
}

TEST(Guards, ANonFiniteGasStateStopsTheStepNamingTheCell) {
  // An infinite pressure in cell (1, 1, 6) of the hover scene's 3 x 3 x 12 grid at the start of
  // step 2: the pressure solve fails on it (a NaN residual), and the step throws a GuardError
  // naming the value, the cell and its centre instead of the solver's bare non-convergence; the
  // state is the one at the start of the step.
  const auto m = hover_manifest();
  sim::Simulation first(m.config, sim::initial_state(m.config));
  first.step();
  sim::SimState s = first.state();
  const grid::Field cells(std::array<int, 3>{3, 3, 12});  // the layout of SimState::gas_p
  ASSERT_EQ(s.gas_p.size(), cells.data().size());
  s.gas_p[cells.index(1, 1, 6)] = std::numeric_limits<double>::infinity();
  sim::Simulation sim(m.config, s);
  try {
    sim.step();
    FAIL() << "an infinite pressure passed the step";
  } catch (const sim::GuardError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("the gas solution diverged in step 2 (t = "), std::string::npos) << what;
    EXPECT_NE(what.find("): pressure = inf at cell (1, 1, 6), ("), std::string::npos) << what;
    EXPECT_NE(what.find("pressure solve did not converge"), std::string::npos) << what;
  }
  testutil::expect_same_state(sim.state(), s);
}

namespace {

/// Three beads at rest in a closed box without gravity, pair collisions on: beads 6 and 7 side by
/// side `pair_depth` diameters closer than contact, bead 8 `wall_depth` diameters into the floor.
/// At rest nothing approaches, so the overlaps stay as placed through the flight.
struct Overlapping {
  Beads b = glass_beads("overlap", 3, 2.5e-3, Vec3(0.05, 0.05, 0.05));
  Overlapping(double pair_depth, double wall_depth) {
    const double d = 2.5e-3;
    b.job.gravity_m_s2 = Vec3::Zero();
    b.job.run.end_time_s = 0.01;
    b.job.numerics.flow_dt_s = 1e-3;
    auto& p = b.state.particles;
    for (std::size_t i = 0; i < 3; ++i) p.id[i] = 6 + i;
    p.position[0] = Vec3(0.02, 0.025, 0.025);
    p.position[1] = Vec3(0.02 + d * (1.0 - pair_depth), 0.025, 0.025);
    p.position[2] = Vec3(0.04, 0.025, 0.5 * d - wall_depth * d);
  }
};

/// The GuardError of the first step of `o`, or "" if the step passes.
std::string first_step_error(const Overlapping& o, sim::SimState* after = nullptr) {
  sim::Simulation sim(o.b.job, o.b.state);
  try {
    sim.step();
  } catch (const sim::GuardError& e) {
    EXPECT_TRUE(sim.failed());
    testutil::expect_same_state(sim.state(), o.b.state);  // the state at the step's start
    return e.what();
  }
  if (after != nullptr) *after = sim.state();
  return "";
}

}  // namespace

TEST(Guards, AnOverlapBeyondTheToleranceStopsTheStepNamingThePairOrTheWall) {
  // Hard spheres touch to round-off: an overlap left after the flight deeper than
  // kOverlapStopFraction (1e-6) of the smaller diameter stops the step, naming the pair (or the
  // sphere and the wall), with the depth, the positions, the step and the time; the state stays
  // the one at the start of the step. One between the overlap count's 1e-9 and the guard's 1e-6
  // is counted and the run goes on.
  ASSERT_EQ(sim::kOverlapStopFraction, 1e-6);
  const std::string pair = first_step_error(Overlapping(1e-3, 0.0));
  EXPECT_NE(
      pair.find("particles 6 and 7 overlap by 0.001 of the smaller diameter (depth 2.5e-06 m"),
      std::string::npos)
      << pair;
  EXPECT_NE(pair.find("after step 1 (t = 0.001 s, at (0.02, 0.025, 0.025) m and (0.0224975, 0.025, "
                      "0.025) m)"),
            std::string::npos)
      << pair;
  const std::string wall = first_step_error(Overlapping(0.0, 1e-3));
  EXPECT_NE(wall.find("particle 8 reaches 0.001 of its diameter into the wall z = 0 m (depth "
                      "2.5e-06 m"),
            std::string::npos)
      << wall;
  // Below the guard, above the count: counted, the step taken.
  sim::SimState after;
  EXPECT_EQ(first_step_error(Overlapping(1e-7, 0.0), &after), "");
  EXPECT_EQ(after.step, 1u);
  EXPECT_EQ(after.overlaps_detected, 1u);
}
