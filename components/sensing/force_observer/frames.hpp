#pragma once
// Mounting poses given as "x y z (m) roll pitch yaw (deg)", T = Trans(xyz) Rz(yaw) Ry(pitch)
// Rx(roll): the sensor, IMU and hand geometry on the flange, shared by the force observer and
// the foam bench (design values of the wrist, not measurements of a run).
#include <Eigen/Geometry>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace pliant::force_observer {

/// Throws std::invalid_argument unless v has 6 finite values.
inline Eigen::Isometry3d pose_from_xyz_rpy_deg(const std::vector<double>& v) {
  if (v.size() != 6) throw std::invalid_argument("a pose needs 6 values x y z (m) roll pitch yaw (deg), got " +
                                                 std::to_string(v.size()));
  for (double x : v)
    if (!std::isfinite(x)) throw std::invalid_argument("a pose value is not finite");
  constexpr double kDeg = M_PI / 180.0;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
  T.linear() = (Eigen::AngleAxisd(v[5] * kDeg, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(v[4] * kDeg, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(v[3] * kDeg, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  return T;
}

}  // namespace pliant::force_observer
