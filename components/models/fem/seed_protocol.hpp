#pragma once
// The seed's evaluation protocol (seed 002 §4.1, Figs. 7-8) as data, shared by the bench's
// scripted motion (foam_motion `pose`) and the experiment driver (tools/foam_eval): one table,
// so the deployment's `pose:=K` and foam_eval's pose K are the same displacement.
//
// Sensing poses: grasp displacement from rest in the OBJECT frame (x along the bar / across the
// block, y across the bar, z up), m. Bars: 6 poses in the robot XZ plane (Fig. 7), blocks: 3
// along Z (Fig. 8). The figures give no numbers; the values are the project's reading, sized to
// the bar's 0.5 m and the block's 0.4 m (docs/blind_fem.md): +-30 mm across, +-15 mm along the
// bar; the block 10 / 20 mm down and 10 mm up. Header-only, no dependencies beyond Eigen.

#include <Eigen/Core>

#include <stdexcept>
#include <string>
#include <vector>

namespace pliant::fem {

/// The sensing poses of `object` ("bar" | "block"), in the order pose 1..N. Throws
/// std::invalid_argument for another object.
inline std::vector<Eigen::Vector3d> seed_sensing_poses(const std::string& object) {
  if (object == "bar")
    return {{0.0, 0.0, 0.030},  {0.0, 0.0, -0.030}, {0.015, 0.0, 0.030},
            {-0.015, 0.0, 0.030}, {0.015, 0.0, -0.030}, {-0.015, 0.0, -0.030}};
  if (object == "block") return {{0.0, 0.0, -0.010}, {0.0, 0.0, -0.020}, {0.0, 0.0, 0.010}};
  throw std::invalid_argument("seed_sensing_poses: object '" + object + "' is not bar or block");
}

/// Pose K (1-based) of `object`; throws std::invalid_argument naming K and the valid range.
inline Eigen::Vector3d seed_sensing_pose(const std::string& object, int k) {
  const auto p = seed_sensing_poses(object);
  if (k < 1 || k > static_cast<int>(p.size()))
    throw std::invalid_argument("pose " + std::to_string(k) + ": the " + object + " has poses 1.." +
                                std::to_string(p.size()));
  return p[static_cast<std::size_t>(k - 1)];
}

/// The rig holds the object yawed +90 deg about the base z axis (foam_bench; pose_servo's
/// base_R_object): base = Rz(90) object = (-y, x, z).
inline Eigen::Vector3d rig_object_to_base(const Eigen::Vector3d& v) { return {-v.y(), v.x(), v.z()}; }

}  // namespace pliant::fem
