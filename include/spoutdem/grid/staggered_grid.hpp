// The staggered (MAC) Cartesian grid over the vessel box [0, Lx] x [0, Ly] x [0, Lz]: pressure,
// eps_f and density at cell centres, velocity component d on the faces normal to axis d (face
// index i_d = 0..n_d, face i_d between cells i_d - 1 and i_d). An axis with one cell is collapsed
// (nz or ny = 1 gives a 2-D run): nothing varies along it and its walls carry no shear. The floor
// is split into inflow regions by the spout slot (area fraction per bottom face). Lengths in m.
#pragma once

#include <array>
#include <vector>

#include "spoutdem/core/vec3.hpp"
#include "spoutdem/geometry/vessel.hpp"
#include "spoutdem/grid/field.hpp"

namespace spoutdem::grid {

struct GridSpec {
  std::array<int, 3> cells = {1, 1, 1};
  Vec3 size_m = Vec3::Ones();
  std::array<bool, 3> periodic = {false, false, false};
};

class StaggeredGrid {
 public:
  explicit StaggeredGrid(const GridSpec& spec);
  /// The grid over a vessel: its box cut into cells (nx, ny, nz; a manifest's /gas/grid), the
  /// spout slot on the floor.
  StaggeredGrid(const geometry::Vessel& vessel, const std::array<int, 3>& cells);

  int n(int a) const { return spec_.cells[a]; }
  const std::array<int, 3>& cells() const { return spec_.cells; }
  double h(int a) const { return h_[a]; }
  const Vec3& size() const { return spec_.size_m; }
  bool periodic(int a) const { return spec_.periodic[a]; }
  bool collapsed(int a) const { return spec_.cells[a] == 1; }
  int cell_count() const { return spec_.cells[0] * spec_.cells[1] * spec_.cells[2]; }
  double cell_volume() const { return h_[0] * h_[1] * h_[2]; }
  /// Compact cell number i + nx (j + ny k) (the pressure unknowns).
  int cell_id(int i, int j, int k) const { return i + spec_.cells[0] * (j + spec_.cells[1] * k); }

  /// Interior extents of the cell block and of face family d.
  std::array<int, 3> cell_extent() const { return spec_.cells; }
  std::array<int, 3> face_extent(int d) const;
  Field make_cell_field(double value = 0.0) const { return Field(cell_extent(), value); }
  Field make_face_field(int d, double value = 0.0) const { return Field(face_extent(d), value); }
  FaceFields make_face_fields(double value = 0.0) const;

  Vec3 cell_centre(int i, int j, int k) const;
  Vec3 face_centre(int d, int i, int j, int k) const;

  /// Fraction of bottom face (i, j) covered by the spout slot (0 outside, 1 inside).
  double spout_fraction(int i, int j) const { return spout_fraction_[i + spec_.cells[0] * j]; }

 private:
  GridSpec spec_;
  std::array<double, 3> h_ = {1, 1, 1};
  std::vector<double> spout_fraction_;
};

}  // namespace spoutdem::grid
