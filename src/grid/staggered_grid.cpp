#include "spoutdem/grid/staggered_grid.hpp"

#include <algorithm>
#include <string>

#include "spoutdem/core/error.hpp"

namespace spoutdem::grid {

StaggeredGrid::StaggeredGrid(const GridSpec& spec) : spec_(spec) {
  for (int a = 0; a < 3; ++a) {
    if (spec.cells[a] < 1)
      throw InputError("/gas/grid", std::to_string(spec.cells[a]), "at least one cell per axis");
    if (!(spec.size_m[a] > 0.0))
      throw InputError("/vessel", std::to_string(spec.size_m[a]), "grid box must be positive");
    h_[a] = spec.size_m[a] / spec.cells[a];
  }
  spout_fraction_.assign(static_cast<std::size_t>(spec.cells[0]) * spec.cells[1], 0.0);
}

StaggeredGrid::StaggeredGrid(const geometry::Vessel& vessel, const std::array<int, 3>& cells)
    : StaggeredGrid(GridSpec{.cells = cells, .size_m = vessel.size, .periodic = vessel.periodic}) {
  if (!vessel.has_spout) return;
  // Exact overlap of each bottom face with the slot rectangle, so that the inflow through the
  // floor is the slot area times u_sp whatever the resolution.
  for (int j = 0; j < n(1); ++j) {
    const double y0 = j * h_[1], y1 = y0 + h_[1];
    const double oy =
        std::max(0.0, std::min(y1, vessel.spout_y_max_m) - std::max(y0, vessel.spout_y_min_m));
    for (int i = 0; i < n(0); ++i) {
      const double x0 = i * h_[0], x1 = x0 + h_[0];
      const double ox =
          std::max(0.0, std::min(x1, vessel.spout_x_max_m) - std::max(x0, vessel.spout_x_min_m));
      spout_fraction_[i + n(0) * j] = (ox * oy) / (h_[0] * h_[1]);
    }
  }
}

std::array<int, 3> StaggeredGrid::face_extent(int d) const {
  std::array<int, 3> e = spec_.cells;
  e[d] += 1;
  return e;
}

FaceFields StaggeredGrid::make_face_fields(double value) const {
  return {make_face_field(0, value), make_face_field(1, value), make_face_field(2, value)};
}

Vec3 StaggeredGrid::cell_centre(int i, int j, int k) const {
  return Vec3((i + 0.5) * h_[0], (j + 0.5) * h_[1], (k + 0.5) * h_[2]);
}

Vec3 StaggeredGrid::face_centre(int d, int i, int j, int k) const {
  Vec3 r = cell_centre(i, j, k);
  r[d] -= 0.5 * h_[d];
  return r;
}

}  // namespace spoutdem::grid
