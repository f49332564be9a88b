// Vec3: the three-component vector used for positions (m), velocities (m/s) and angular velocities
// (rad/s) throughout spoutdem. It is Eigen's fixed-size Vector3d, so the arithmetic is Eigen's.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross products

namespace spoutdem {

using Vec3 = Eigen::Vector3d;

}  // namespace spoutdem
