#include "estimation/fem_deformation/pose_extraction.hpp"

#include <cmath>
#include <stdexcept>

namespace pliant::fem {

TrianglePose extract_pose(const Eigen::Vector3d& p1, const Eigen::Vector3d& p2, const Eigen::Vector3d& p3,
                          const Eigen::Quaterniond& offset) {
  if (!p1.allFinite() || !p2.allFinite() || !p3.allFinite())
    throw std::invalid_argument("extract_pose: non-finite node position");
  const Eigen::Vector3d e1 = p2 - p1, e2 = p3 - p1, n = e1.cross(e2);
  if (!(n.norm() > 1e-12 * e1.norm() * e2.norm()) || !(e1.norm() > 0.0))
    throw std::invalid_argument("extract_pose: degenerate triangle");
  TrianglePose pose;
  pose.position = (p1 + p2 + p3) / 3.0;
  pose.normal = n.normalized();
  Eigen::Matrix3d R;
  R.col(0) = e1.normalized();
  R.col(2) = pose.normal;
  R.col(1) = R.col(2).cross(R.col(0));
  pose.orientation = Eigen::Quaterniond(R) * offset;
  pose.orientation.normalize();
  return pose;
}

Eigen::Quaterniond seed_quaternion(const Eigen::Vector3d& normal, double half_angle) {
  const Eigen::Vector3d u = normal.normalized();
  return Eigen::Quaterniond(std::cos(half_angle), u.x() * std::sin(half_angle), u.y() * std::sin(half_angle),
                            u.z() * std::sin(half_angle));
}

Eigen::Vector3d rotation_error(const Eigen::Quaterniond& target, const Eigen::Quaterniond& current) {
  Eigen::Quaterniond d = target * current.conjugate();
  if (d.w() < 0.0) d.coeffs() = -d.coeffs();  // shortest way round
  const Eigen::AngleAxisd aa(d.normalized());
  return aa.angle() * aa.axis();
}

}  // namespace pliant::fem
