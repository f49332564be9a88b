// The time-averaged bed pressure drop of a fluidized bed against its buoyant weight per area, for
// the pressure-drop tests of either contact model (test_momentum.cpp, test_soft_coupled.cpp):
// (p(floor) − p_out − ρ_f g (H − h/2)) averaged over the first layer of cells, from t_from to the
// end in blocks of `block_steps` flow steps; the buoyant weight (ρ_p − ρ_f) V_p g / A.
#pragma once

#include <array>
#include <cmath>
#include <numbers>
#include <vector>

#include "spoutdem/config/manifest.hpp"
#include "spoutdem/grid/field.hpp"
#include "spoutdem/sim/simulation.hpp"

namespace spoutdem::testutil {

struct BedPressureDrop {
  std::vector<double> blocks;  ///< block means (Pa)
  double mean_Pa = 0.0, standard_error_Pa = 0.0;
  double buoyant_weight_per_area_Pa = 0.0;
};

inline BedPressureDrop fluidized_bed_pressure_drop(const config::JobConfig& job, double t_from,
                                                   int block_steps) {
  sim::Simulation sim(job, sim::initial_state(job));
  const auto& vc = job.vessel;
  const auto& gc = *job.gas;
  const double area = vc.width_m * vc.depth_m;
  const double g = std::abs(job.gravity_m_s2.z());
  BedPressureDrop out;
  double buoyant = 0.0;
  for (std::size_t i = 0; i < sim.state().particles.size(); ++i) {
    const double d = sim.state().particles.diameter[i];
    buoyant +=
        (job.particles.density_kg_m3 - gc.density_kg_m3) * std::numbers::pi / 6.0 * d * d * d * g;
  }
  out.buoyant_weight_per_area_Pa = buoyant / area;
  const std::array<int, 3> n = {gc.grid.nx, gc.grid.ny, gc.grid.nz};
  grid::Field p(n);
  const double h = vc.height_m / n[2];
  double block = 0.0;
  int in_block = 0;
  while (!sim.finished()) {
    sim.step();
    if (sim.state().time_s < t_from + 1e-9) continue;
    p.data() = sim.state().gas_p;
    double floor = 0.0;
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) floor += p(i, j, 0);
    floor /= n[0] * n[1];
    // The first cells' centres are h/2 above the floor; the gas column's own head removed.
    block += floor - gc.outlet_pressure_Pa - gc.density_kg_m3 * g * (vc.height_m - 0.5 * h);
    if (++in_block == block_steps) {
      out.blocks.push_back(block / in_block);
      block = 0.0;
      in_block = 0;
    }
  }
  const auto nb = static_cast<double>(out.blocks.size());
  double var = 0.0;
  for (double b : out.blocks) out.mean_Pa += b / nb;
  for (double b : out.blocks) var += (b - out.mean_Pa) * (b - out.mean_Pa) / (nb - 1.0);
  out.standard_error_Pa = std::sqrt(var / nb);
  return out;
}

}  // namespace spoutdem::testutil
