// The physics tests' parameters are the manifest's defaults written out as each module's own type
// (tests/gas/gas_test_params.hpp, tests/collisions/engine_fixtures.hpp), so that those tests link
// their module alone. Here, where the assembly is, they are checked against what the assembly
// makes of config::JobConfig{}: a default changed in config/job_config.hpp and not in a fixture
// fails here.
#include <gtest/gtest.h>

#include <utility>

#include "collisions/engine_fixtures.hpp"
#include "gas/gas_test_params.hpp"
#include "spoutdem/config/job_config.hpp"
#include "spoutdem/sim/assemble.hpp"

using namespace spoutdem;

TEST(FixtureDefaults, TheGasTestsStartFromTheManifestDefaults) {
  const gas::GasParams a =
      sim::assemble::gas_params(config::GasConfig{}, config::JobConfig{}.gravity_m_s2);
  const gas::GasParams t = gas::test::manifest_defaults();
  EXPECT_EQ(t.density_model, a.density_model);
  EXPECT_EQ(t.density_kg_m3, a.density_kg_m3);
  EXPECT_EQ(t.viscosity_Pa_s, a.viscosity_Pa_s);
  EXPECT_EQ(t.outlet_pressure_Pa, a.outlet_pressure_Pa);
  EXPECT_EQ(t.background_velocity_m_s, a.background_velocity_m_s);
  EXPECT_EQ(t.spout_velocity_m_s, a.spout_velocity_m_s);
  EXPECT_EQ(t.start_time_s, a.start_time_s);
  EXPECT_EQ(t.ramp_time_s, a.ramp_time_s);
  EXPECT_EQ(t.convection, a.convection);
  EXPECT_EQ(t.walls, a.walls);
  EXPECT_EQ(t.pressure_tolerance, a.pressure_tolerance);
  EXPECT_EQ(t.pressure_max_iterations, a.pressure_max_iterations);
  EXPECT_EQ(t.preconditioner, a.preconditioner);
  EXPECT_EQ(t.smoother, a.smoother);
  EXPECT_EQ(t.temperature_K, a.temperature_K);
  EXPECT_EQ(t.molar_mass_kg_mol, a.molar_mass_kg_mol);
  EXPECT_EQ(t.gravity_m_s2, a.gravity_m_s2);
  EXPECT_EQ(t.conservative_convection, a.conservative_convection);
  EXPECT_EQ(t.momentum_budget, a.momentum_budget);
}

TEST(FixtureDefaults, TheGasTestsSpoutIsTheAssemblysSlot) {
  config::VesselConfig vc{
      .width_m = 0.06,
      .depth_m = 0.01,
      .height_m = 0.12,
      .spout = config::SpoutConfig{.width_m = 0.01, .depth_m = 0.005, .center_x_m = 0.03}};
  const geometry::Vessel a = sim::assemble::vessel(vc);
  const geometry::Vessel t = gas::test::vessel_with_spout(0.06, 0.01, 0.12, 0.01, 0.005, 0.03);
  EXPECT_EQ(t.size, a.size);
  EXPECT_EQ(t.periodic, a.periodic);
  EXPECT_EQ(t.has_spout, a.has_spout);
  EXPECT_EQ(t.spout_x_min_m, a.spout_x_min_m);
  EXPECT_EQ(t.spout_x_max_m, a.spout_x_max_m);
  EXPECT_EQ(t.spout_y_min_m, a.spout_y_min_m);
  EXPECT_EQ(t.spout_y_max_m, a.spout_y_max_m);
}

TEST(FixtureDefaults, TheEngineTestsStartFromTheManifestDefaultsWithoutTheTcModel) {
  collisions::EngineParams a = sim::assemble::engine_params(config::JobConfig{});
  const collisions::EngineParams t = collisions::testing::engine_params();
  EXPECT_EQ(t.tc_s, 0.0);
  EXPECT_GT(a.tc_s, 0.0);  // the manifest's TC model is on; the fixture turns it off
  for (const auto& [tc, ac] : {std::pair{t.particle, a.particle}, std::pair{t.wall, a.wall}}) {
    EXPECT_EQ(tc.restitution, ac.restitution);
    EXPECT_EQ(tc.tangential_restitution, ac.tangential_restitution);
    EXPECT_EQ(tc.friction, ac.friction);
  }
  EXPECT_EQ(t.tc_rule, a.tc_rule);
  EXPECT_EQ(t.max_events_per_particle_per_step, a.max_events_per_particle_per_step);
  EXPECT_EQ(t.queue, a.queue);
  EXPECT_EQ(t.cell_size_m, a.cell_size_m);
  EXPECT_EQ(t.check_overlaps, a.check_overlaps);
  EXPECT_EQ(t.search, a.search);
  EXPECT_EQ(t.skin_fraction, a.skin_fraction);
  EXPECT_EQ(t.threads, a.threads);
  EXPECT_EQ(t.lane_speed_factor, a.lane_speed_factor);
  EXPECT_EQ(t.lane_choice, a.lane_choice);
}
