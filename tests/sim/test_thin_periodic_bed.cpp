// A bed periodic in x and y whose depth is five diameters (issue 34 item 6): 2000 beads of 2 mm in
// a 2 x 1 cm column. The hard-sphere engine's neighbour lists need four cells of (diameter + skin)
// = 4 x 2.5 mm = 10 mm (plus round-off) across a periodic axis and do not fit; the cell crossings
// need four cells of a diameter (8 mm) and do. The default automatic search must take them; the
// explicit neighbour_lists choice is refused naming the axis.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "spoutdem/config/manifest.hpp"
#include "spoutdem/sim/simulation.hpp"

using namespace spoutdem;

namespace {

const char* const kThinBed = R"({
  "id": "thin-periodic-bed",
  "run": {"end_time_s": 0.003, "seed": 3},
  "vessel": {"width_m": 0.02, "depth_m": 0.01, "height_m": 0.15,
             "periodic": {"x": true, "y": true}},
  "particles": {
    "count": 2000,
    "density_kg_m3": 2500.0,
    "size_distribution": {"kind": "mono", "diameter_m": 0.002},
    "insertion": {"region": {"min_m": [0.0, 0.0, 0.0], "max_m": [0.02, 0.01, 0.15]},
                  "velocity_sd_m_s": 0.1}
  },
  "collisions": {"particle_particle": true},
  "numerics": {"flow_dt_s": 1e-3},
  "output": {"checkpoint_interval_s": 0.001, "psd_sample_interval_s": 0.001}
})";

}  // namespace

TEST(ThinPeriodicBed, TheAutomaticSearchTakesTheCellCrossingsAndRuns) {
  const config::ParsedManifest m = config::parse_manifest(kThinBed, "thin bed");
  ASSERT_EQ(m.config.collisions.neighbour_search, config::NeighbourSearch::automatic);
  sim::check_supported(m.config);
  sim::Simulation sim(m.config, sim::initial_state(m.config));
  ASSERT_EQ(sim.state().particles.size(), 2000u);
  while (!sim.finished()) {
    sim.step();
    EXPECT_STREQ(sim.last_search(), "cell_crossings") << "step " << sim.state().step;
  }
  EXPECT_EQ(sim.state().step, 3u);
  EXPECT_EQ(sim.state().particles.size(), 2000u);
  EXPECT_GT(sim.state().pair_collisions, 0u);  // the beads met across the 0.04 mm gaps
  EXPECT_EQ(sim.state().overlaps_detected, 0u);
}

TEST(ThinPeriodicBed, TheExplicitNeighbourListsAreRefusedNamingTheShortAxis) {
  try {
    (void)config::parse_manifest(kThinBed, "thin bed",
                                 {{"/collisions/neighbour_search", "\"neighbour_lists\""}});
    FAIL() << "a 1 cm periodic depth was accepted for neighbour lists of 2 mm beads";
  } catch (const config::ManifestError& e) {
    ASSERT_EQ(e.issues().size(), 1u) << e.what();
    EXPECT_EQ(e.issues()[0].pointer, "/vessel/periodic/y");
    EXPECT_NE(e.issues()[0].rule.find("4 x (1 + skin_fraction) x the largest diameter"),
              std::string::npos)
        << e.what();
    EXPECT_NE(e.issues()[0].rule.find("neighbour_lists"), std::string::npos) << e.what();
  }
}
