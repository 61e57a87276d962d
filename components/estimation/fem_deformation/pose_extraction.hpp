#pragma once
// The controlled pose on the mesh from three nodes (seed 002 eqs. 6-9), with the
// half-angle ambiguity of eq. 8 resolved.
//
//   c = (p1 + p2 + p3) / 3                                   (eq. 6)
//   n = (p2 - p1) x (p3 - p1)                                (eq. 7)
//   eq. 8 as printed: s = cos(pi/2) = 0, v = n sin(pi/2)/|n|: a 180 deg rotation about n;
//   the seed's code uses s = cos(pi/4), v = n sin(pi/4)/|n|: a 90 deg rotation about n.
//
// Either quaternion depends on n alone, so it cannot see a rotation of the triangle about its
// own normal, and it is not the frame of the triangle (a rotation *about* n is not a frame
// *aligned with* n). We therefore define the orientation as the triangle's own frame
//   z = n / |n|,  x = (p2 - p1) / |p2 - p1|,  y = z x x
// times a constant offset R_offset (the seed's fixed Euler offset that makes the extracted
// pose coincide with the grasp frame before deformation): R = [x y z] R_offset. Both
// readings of eq. 8 are kept (`seed_quaternion`) for comparison; they are not used.
// Units: m. Thread-safety: pure functions.

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace pliant::fem {

struct TrianglePose {
  Eigen::Vector3d position;        // m, centroid (eq. 6)
  Eigen::Quaterniond orientation;  // triangle frame times offset
  Eigen::Vector3d normal;          // unit normal n / |n| (eq. 7)
};

/// Throws std::invalid_argument when the triangle is degenerate (|n| <= 1e-12 |p2-p1||p3-p1|)
/// or a point is not finite.
TrianglePose extract_pose(const Eigen::Vector3d& p1, const Eigen::Vector3d& p2, const Eigen::Vector3d& p3,
                          const Eigen::Quaterniond& offset = Eigen::Quaterniond::Identity());

/// Eq. 8 read with half angle `half_angle` (rad) about the unit normal: (cos h, n sin h).
/// half_angle = pi/2 is the equation as printed (180 deg), pi/4 the seed code (90 deg).
Eigen::Quaterniond seed_quaternion(const Eigen::Vector3d& normal, double half_angle);

/// Rotation error as a rotation vector (rad, in the parent frame of both): log(target *
/// current^-1), the shorter way round (angle in [0, pi]).
Eigen::Vector3d rotation_error(const Eigen::Quaterniond& target, const Eigen::Quaterniond& current);

}  // namespace pliant::fem
