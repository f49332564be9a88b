#include "spoutdem/grid/staggered_grid.hpp"

#include <algorithm>
#include <string>

#include "spoutdem/core/error.hpp"

namespace spoutdem::grid {

namespace {
/// A bottom face's slot fraction below this is round-off of an edge on the face, not a column of
/// the inlet channel.
constexpr double kSliver = 1e-9;
}  // namespace

StaggeredGrid::StaggeredGrid(const GridSpec& spec) : spec_(spec) {
  for (int a = 0; a < 3; ++a) {
    if (spec.cells[a] < 1)
      throw InputError("/gas/grid", std::to_string(spec.cells[a]), "at least one cell per axis");
    if (!(spec.size_m[a] > 0.0))
      throw InputError("/vessel", std::to_string(spec.size_m[a]), "grid box must be positive");
    h_[a] = spec.size_m[a] / spec.cells[a];
  }
  spout_fraction_.assign(static_cast<std::size_t>(spec.cells[0]) * spec.cells[1], 0.0);
  fluid_cells_ = cell_count();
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

StaggeredGrid::StaggeredGrid(const geometry::Vessel& vessel, const std::array<int, 3>& cells,
                             int channel_cells)
    : StaggeredGrid(vessel, cells) {
  const char* key = "/gas/inlet_channel_length_m";
  if (channel_cells < 1)
    throw InputError(key, std::to_string(channel_cells) + " cells",
                     "a channel has a cell at least");
  if (!vessel.has_spout)
    throw InputError(key, std::to_string(channel_cells) + " cells",
                     "an inlet channel lies under the spout slot: the vessel needs /vessel/spout");
  for (int a = 0; a < 3; ++a)
    if (spec_.periodic[a])
      throw InputError(key, std::to_string(channel_cells) + " cells",
                       "an inlet channel needs walls on every axis (/vessel/periodic)");
  // The footprint: every column whose bottom face the slot overlaps (a rectangle of cells), but
  // for slivers of round-off where a slot edge lies on a face (their inflow, if any, stays the
  // floor's: the flux is exact either way).
  channel_lo_ = {n(0), n(1)};
  channel_hi_ = {0, 0};
  for (int j = 0; j < n(1); ++j)
    for (int i = 0; i < n(0); ++i)
      if (spout_fraction_[i + n(0) * j] > kSliver) {
        channel_lo_ = {std::min(channel_lo_[0], i), std::min(channel_lo_[1], j)};
        channel_hi_ = {std::max(channel_hi_[0], i + 1), std::max(channel_hi_[1], j + 1)};
      }
  if (channel_hi_[0] <= channel_lo_[0] || channel_hi_[1] <= channel_lo_[1])
    throw InputError(key, std::to_string(channel_cells) + " cells",
                     "the spout slot covers no bottom face of the grid");
  // The walls' ghost values mirror two cells of the channel: a walled axis needs two across it.
  for (int a = 0; a < 2; ++a) {
    const bool walled = channel_lo_[a] > 0 || channel_hi_[a] < n(a);
    if (walled && channel_hi_[a] - channel_lo_[a] < 2)
      throw InputError(key, std::to_string(channel_cells) + " cells",
                       std::string("the channel is one cell across ") + "xy"[a] +
                           ": it needs two at least; refine /gas/grid or widen the slot");
  }
  channel_cells_ = channel_cells;
  height_above_floor_ = spec_.size_m[2];
  spec_.cells[2] = cells[2] + channel_cells;
  // h_z stays L_z / n_z (the grid above the floor's own), the box grows by whole cells.
  spec_.size_m[2] = h_[2] * spec_.cells[2];
  origin_z_ = -h_[2] * channel_cells;
  const int footprint = (channel_hi_[0] - channel_lo_[0]) * (channel_hi_[1] - channel_lo_[1]);
  fluid_cells_ = n(0) * n(1) * cells[2] + footprint * channel_cells;
}

StaggeredGrid StaggeredGrid::above_floor() const {
  if (channel_cells_ == 0) return *this;
  StaggeredGrid g = *this;
  g.spec_.cells[2] -= channel_cells_;
  g.spec_.size_m[2] = height_above_floor_;
  g.channel_cells_ = 0;
  g.origin_z_ = 0.0;
  g.channel_lo_ = g.channel_hi_ = {0, 0};
  g.fluid_cells_ = g.cell_count();
  return g;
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
  return Vec3((i + 0.5) * h_[0], (j + 0.5) * h_[1], origin_z_ + (k + 0.5) * h_[2]);
}

Vec3 StaggeredGrid::face_centre(int d, int i, int j, int k) const {
  Vec3 r = cell_centre(i, j, k);
  r[d] -= 0.5 * h_[d];
  return r;
}

}  // namespace spoutdem::grid
