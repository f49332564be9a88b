#include "spoutdem/geometry/vessel.hpp"

namespace spoutdem::geometry {

Vessel Vessel::from_config(const config::VesselConfig& c) {
  Vessel v;
  v.size = Vec3(c.width_m, c.depth_m, c.height_m);
  v.periodic = c.periodic;
  if (c.spout) {
    v.has_spout = true;
    v.spout_x_min_m = c.spout->center_x_m - 0.5 * c.spout->width_m;
    v.spout_x_max_m = c.spout->center_x_m + 0.5 * c.spout->width_m;
    v.spout_y_min_m = 0.5 * (c.depth_m - c.spout->depth_m);
    v.spout_y_max_m = 0.5 * (c.depth_m + c.spout->depth_m);
  }
  return v;
}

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
