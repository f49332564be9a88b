// The gas fields of one snapshot, at the cell centres of the staggered grid and without its ghost
// layers: pressure (Pa), void fraction eps_f (-) and the gas velocity (m/s), each cell's component
// d the mean of the two face values of family d that bound it (the faces i_d and i_d + 1). Written
// by write_snapshot as snapshots/gas_<k>.h5, indexed by snapshots/gas.xdmf (a 3DCoRectMesh per
// snapshot with cell-centred attributes, which ParaView opens beside particles.xdmf):
//   /pressure_Pa   (nz, ny, nx)     Pa, the solver's cell pressure (absolute)
//   /eps_f         (nz, ny, nx)     -, the void fraction the last gas step used
//   /velocity_m_s  (nz, ny, nx, 3)  m/s, (u_x, u_y, u_z) at the cell centre
//   /x_m (nx), /y_m (ny), /z_m (nz) m, the cell-centre coordinates
// C order: element [k][j][i] is cell (i, j, k), centred at ((i + 1/2) h_x, (j + 1/2) h_y,
// (k + 1/2) h_z). Root attributes: time_s, index, cells (nx, ny, nz), origin_m (0, 0, 0: the
// vessel's bottom-left-front corner, a corner of cell (0, 0, 0)), spacing_m (h_x, h_y, h_z),
// outlet_pressure_Pa (prescribed at the top face z = L_z) and layout (this description in words);
// every dataset carries units and description.
#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include "spoutdem/core/vec3.hpp"
#include "spoutdem/grid/field.hpp"
#include "spoutdem/grid/staggered_grid.hpp"

namespace spoutdem::output {

struct GasSnapshot {
  std::array<int, 3> cells = {0, 0, 0};  ///< nx, ny, nz
  Vec3 spacing_m = Vec3::Ones();         ///< h_x, h_y, h_z
  double outlet_pressure_Pa = 0.0;
  /// One value per cell, i fastest: cell (i, j, k) at i + nx (j + ny k).
  std::vector<double> pressure_Pa;
  std::vector<double> eps_f;
  std::vector<Vec3> velocity_m_s;

  std::size_t cell_count() const {
    return static_cast<std::size_t>(cells[0]) * static_cast<std::size_t>(cells[1]) *
           static_cast<std::size_t>(cells[2]);
  }
};

/// The interior cells of the solver's fields: pressure and eps_f (cell fields of `grid`) copied,
/// the face velocities u averaged to the cell centres.
GasSnapshot sample_gas(const grid::StaggeredGrid& grid, const grid::FaceFields& u,
                       const grid::Field& pressure, const grid::Field& eps_f,
                       double outlet_pressure_Pa);

}  // namespace spoutdem::output
