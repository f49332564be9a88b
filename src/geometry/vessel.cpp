#include "spoutdem/geometry/vessel.hpp"

namespace spoutdem::geometry {

bool Vessel::contains(const Vec3& r) const {
  for (int k = 0; k < 3; ++k)
    if (r[k] < 0.0 || r[k] > size[k]) return false;
  return true;
}

bool Vessel::in_spout(double x, double y) const {
  return has_spout && x >= spout_x_min_m && x <= spout_x_max_m && y >= spout_y_min_m &&
         y <= spout_y_max_m;
}

}  // namespace spoutdem::geometry
