// The vessel: the box [0, Lx] x [0, Ly] x [0, Lz] (x across the width, y across the depth, z up,
// origin at the bottom-left-front corner), walls on every face that is not periodic, and the spout
// slot in the floor. Lengths in m.
#pragma once

#include <array>

#include "spoutdem/core/vec3.hpp"

namespace spoutdem::geometry {

struct Vessel {
  Vec3 size = Vec3::Zero();  ///< Lx, Ly, Lz
  std::array<bool, 3> periodic = {false, false, false};
  bool has_spout = false;
  double spout_x_min_m = 0.0, spout_x_max_m = 0.0;
  double spout_y_min_m = 0.0, spout_y_max_m = 0.0;

  double volume() const { return size.x() * size.y() * size.z(); }
  /// True if point r lies inside the box (boundaries included).
  bool contains(const Vec3& r) const;
  /// True if (x, y) on the floor lies inside the spout slot.
  bool in_spout(double x, double y) const;
};

}  // namespace spoutdem::geometry
