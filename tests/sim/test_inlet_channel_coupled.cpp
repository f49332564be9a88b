// The inlet channel in the coupled step (issue 31, item 4; docs/model.md §5): beads resting
// around the slot over a 4-cell channel, the jet on from the start. The particles stay above the
// floor (a wall for them everywhere, over the channel too) and are mapped to the grid above it
// (eps_f = 1 in the channel: the gas stores nothing there), the slot's inflow is exact in every
// step and leaves the channel through the floor plane to the pressure tolerance, and a run
// continued from a mid-run state (what a checkpoint holds) ends bit for bit where the
// uninterrupted run ends; two threads repeat their bits.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "spoutdem/config/manifest.hpp"
#include "spoutdem/sim/simulation.hpp"
#include "testutil/same_state.hpp"
#include "testutil/testutil.hpp"

using namespace spoutdem;

namespace {

config::ParsedManifest channel_manifest() {
  return config::load_manifest(testutil::source_dir() / "tests/data/coupled/inlet_channel.json");
}

}  // namespace

TEST(InletChannelCoupled, BeadsStayAboveTheFloorAndTheInflowLeavesTheChannelExactly) {
  const auto m = channel_manifest();
  sim::Simulation sim(m.config, sim::initial_state(m.config));
  ASSERT_NE(sim.gas_solver(), nullptr);
  const grid::StaggeredGrid& g = sim.gas_solver()->grid();
  ASSERT_EQ(g.channel_cells(), 4);  // 24 mm of 6 mm cells
  EXPECT_EQ(g.n(2), 34);
  EXPECT_EQ(sim.gas_above_floor()->grid.cells(), (std::array<int, 3>{10, 2, 30}));
  EXPECT_EQ(sim.gas_void_fraction()->interior(), (std::array<int, 3>{10, 2, 30}));
  const auto& gas = *m.config.gas;
  const double slot = 0.012 * 0.012, floor = 0.06 * 0.012;
  const double exact = gas.density_kg_m3 * (gas.spout_velocity_m_s * slot +
                                            gas.background_velocity_m_s * (floor - slot));
  double worst_inflow = 0.0, worst_floor = 0.0, lowest = 1.0;
  while (!sim.finished()) {
    sim.step();
    const gas::GasStepStats& st = *sim.last_gas_stats();
    ASSERT_TRUE(st.pressure.converged);
    worst_inflow = std::max(worst_inflow, std::abs(st.inflow_kg_s - exact) / exact);
    worst_floor = std::max(worst_floor, std::abs(st.floor_kg_s - st.inflow_kg_s) / exact);
    const auto& p = sim.state().particles;
    for (std::size_t i = 0; i < p.size(); ++i)
      lowest = std::min(lowest, p.position[i].z() - 0.5 * p.diameter[i]);
  }
  const double min_eps = [&] {
    double e = 1.0;
    const grid::Field& f = *sim.gas_void_fraction();
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 10; ++i) e = std::min(e, f(i, j, 0));
    return e;
  }();
  std::printf(
      "inlet channel, coupled: |inflow - exact|/exact %.2e, |floor plane - inflow|/inflow %.2e; "
      "lowest bead bottom %.3g m; bottom layer's smallest eps_f %.3f\n",
      worst_inflow, worst_floor, lowest, min_eps);
  EXPECT_LT(worst_inflow, 1e-13);
  EXPECT_LT(worst_floor, 1e-6);
  EXPECT_GE(lowest, -1e-12);  // no bead below the floor
  EXPECT_LT(min_eps, 0.99);   // the beads are mapped to the layer above the floor
}

TEST(InletChannelCoupled, ContinuingFromAMidRunStateIsBitForBit) {
  auto m = channel_manifest();
  m.config.run.end_time_s = 0.04;
  sim::Simulation whole(m.config, sim::initial_state(m.config));
  while (!whole.finished()) whole.step();

  sim::Simulation first(m.config, sim::initial_state(m.config));
  while (first.state().step < 100) first.step();
  const sim::SimState half = first.state();  // what a checkpoint holds
  ASSERT_FALSE(half.gas_p.empty());
  sim::Simulation rest(m.config, half);
  while (!rest.finished()) rest.step();

  testutil::expect_same_state(whole.state(), rest.state());  // every scalar, store and array
}

TEST(InletChannelCoupled, TwoThreadsRepeatTheirBits) {
  // The channel's stages (its ghosts, faces and solid unknowns) are serial; the rest of the gas
  // step splits into fixed per-thread chunks: the same count gives the same bits.
  auto m = channel_manifest();
  m.config.run.end_time_s = 0.01;
  m.config.numerics.threads = 2;
  sim::Simulation a(m.config, sim::initial_state(m.config));
  sim::Simulation b(m.config, sim::initial_state(m.config));
  while (!a.finished()) a.step();
  while (!b.finished()) b.step();
  ASSERT_FALSE(a.state().gas_p.empty());
  testutil::expect_same_state(a.state(), b.state());
}
