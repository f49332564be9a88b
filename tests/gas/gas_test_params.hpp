// The gas tests' solver parameters: the manifest's defaults (config::GasConfig{} under the
// manifest's default gravity) written out as the gas module's own type, so that the gas tests need
// neither the manifest layer nor the assembly; edited by each test. That they still equal what the
// assembly makes of the defaults is tested where the assembly is
// (tests/sim/test_fixture_defaults.cpp).
#pragma once

#include "spoutdem/gas/gas_solver.hpp"
#include "spoutdem/geometry/vessel.hpp"

namespace spoutdem::gas::test {

inline GasParams manifest_defaults() {
  return GasParams{.density_model = DensityModel::constant,
                   .density_kg_m3 = 1.2,
                   .viscosity_Pa_s = 1.8e-5,
                   .outlet_pressure_Pa = 101325.0,
                   .background_velocity_m_s = 0.0,
                   .spout_velocity_m_s = 0.0,
                   .start_time_s = 0.0,
                   .ramp_time_s = 0.0,
                   .convection = ConvectionScheme::tvd,
                   .walls = WallCondition::no_slip,
                   .pressure_tolerance = 1e-8,
                   .pressure_max_iterations = 500,
                   .temperature_K = 293.15,
                   .molar_mass_kg_mol = 0.028964,
                   .gravity_m_s2 = Vec3(0.0, 0.0, -9.81)};
}

/// The defaults with `edit` applied.
template <class Edit>
GasParams gas_params(Edit&& edit) {
  GasParams p = manifest_defaults();
  edit(p);
  return p;
}

/// A box vessel lx x ly x lz with walls and a spout slot of width x depth on the floor, centred
/// at x = centre_x and in the depth (what the assembly makes of /vessel/spout).
inline geometry::Vessel vessel_with_spout(double lx, double ly, double lz, double width,
                                          double depth, double centre_x) {
  geometry::Vessel v;
  v.size = Vec3(lx, ly, lz);
  v.has_spout = true;
  v.spout_x_min_m = centre_x - 0.5 * width;
  v.spout_x_max_m = centre_x + 0.5 * width;
  v.spout_y_min_m = 0.5 * (ly - depth);
  v.spout_y_max_m = 0.5 * (ly + depth);
  return v;
}

}  // namespace spoutdem::gas::test
