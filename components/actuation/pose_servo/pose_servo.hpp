#pragma once
// Pose servo of the blind-FEM bundle (seed 002 eqs. 10-11 and the seed code's `simple`
// controller): e = x_d - x_c on one pose of the estimated mesh (object frame), twist
// [v; w] = Lambda e with a diagonal gain (seed: 0.25 1/s on position, 0 on orientation),
// saturated per axis (seed: 1.0 m/s, 0.5 rad/s), zero once every position axis is within
// stop_position (5 mm) and every rotation-error axis within stop_angle (1 deg), checked per axis
// as the seed does. The object-frame twist is rotated into the base frame (Ad_g for a twist
// about the controlled point: v_b = R v_o, w_b = R w_o); the arm's J^+ resolution is the
// arm's (the bench's ee_cmd_vel interface). Invalid or non-finite input: zero twist (hold).
// Units: m, rad, s. Thread-safety: plain value.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <string>

namespace pliant::pose_servo {

using Vector6 = Eigen::Matrix<double, 6, 1>;

struct ServoOptions {
  Vector6 gain = (Vector6() << 0.25, 0.25, 0.25, 0.0, 0.0, 0.0).finished();  // 1/s
  Eigen::Vector3d max_linear = Eigen::Vector3d::Constant(1.0);               // m/s per axis
  Eigen::Vector3d max_angular = Eigen::Vector3d::Constant(0.5);              // rad/s per axis
  double stop_position = 0.005;                                              // m per axis
  double stop_angle = 1.0 * 3.14159265358979323846 / 180.0;                  // rad per axis
  /// Hysteresis: once stopped, servo again only when an axis leaves this band (m per axis,
  /// >= stop_position; 0: stop_position, no hysteresis). A noisy estimate at the band's edge
  /// otherwise starts and stops the arm at the noise's rate.
  double resume_position = 0.0;
  /// Throws std::invalid_argument naming the bad field (negative gain or limit, ...).
  void validate() const;
};

struct ServoCommand {
  Vector6 twist_object = Vector6::Zero();  // [v (m/s); w (rad/s)], object frame
  Vector6 twist_base = Vector6::Zero();    // the same in the base frame
  Vector6 error = Vector6::Zero();         // [e_p (m); e_rot (rad, rotation vector)], object frame
  bool within_tolerance = false;
  bool holding = false;                    // input invalid: zero twist
  bool saturated = false;
};

/// One control update. `current` / `target`: poses in the object frame; `base_R_object`: the
/// object frame's orientation in the arm's base frame. `valid` false or any non-finite input
/// gives a zero twist with holding = true.
ServoCommand servo_update(const Eigen::Vector3d& current_position, const Eigen::Quaterniond& current_orientation,
                          const Eigen::Vector3d& target_position, const Eigen::Quaterniond& target_orientation,
                          const Eigen::Quaterniond& base_R_object, bool valid, const ServoOptions& options,
                          bool was_within_tolerance = false);

}  // namespace pliant::pose_servo
