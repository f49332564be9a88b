// The bed pressure drop of a gas scene, from the gas pressure field of one instant:
//   bed_pressure_drop_Pa = (1 / (nx ny)) sum_{i,j} p(i, j, 0) - p_outlet,
// the mean gas pressure of the bottom layer of cells (centres at z = h_z / 2, just above the floor)
// minus the pressure prescribed at the outlet (the top face z = L_z). It includes the weight of
// the gas column over that height, rho_g g (L_z - h_z / 2) (about 12 Pa per metre of air), which
// is not subtracted: the number is the pressure difference itself, whatever the density model.
// Nor is the drop across the lower half of the bottom layer added (no extrapolation to the floor,
// which would amplify the noise of the two bottom layers): a bed H_bed tall loses about
// h_z / (2 H_bed) of its weight from the number. For a fluidized bed many cells tall it
// approaches the bed's buoyant weight per floor area plus the gas term.
#pragma once

#include "spoutdem/grid/field.hpp"

namespace spoutdem::diagnostics {

/// The definition above; `pressure` is the solver's cell pressure field (Pa, ghost layers
/// ignored). Summed in the order i fastest, then j.
double bed_pressure_drop_Pa(const grid::Field& pressure, double outlet_pressure_Pa);

}  // namespace spoutdem::diagnostics
