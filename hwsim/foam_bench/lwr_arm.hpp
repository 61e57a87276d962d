#pragma once
// KUKA LWR 4+ (7 DOF) kinematic model under an end-effector twist interface, as the seed's
// joint-velocity controller with its ee_cmd_vel input: the commanded twist of the tool frame
// (grasp frame) in the base frame is resolved to joint velocities by a damped pseudo-inverse
// J^+ (with a null-space pull towards the joint centres), scaled down as a whole to the joint
// velocity limits, followed by the joint servo's first-order lag, integrated and held inside
// the joint position limits (braking towards them). No DDS, not thread-safe.
//
// Standard DH (a = 0 for every joint), the published LWR 4+ parameters:
//   alpha = [pi/2, -pi/2, -pi/2, pi/2, pi/2, -pi/2, 0], d = [0.3105, 0, 0.4, 0, 0.39, 0, 0.078] m
// Limits (LWR 4+ data sheet): |q| <= 170 deg for A1 A3 A5 A7, 120 deg for A2 A4 A6; |qdot| <= 110,
// 110, 128, 128, 204, 184, 184 deg/s.
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <string>

namespace pliant::hwsim {

using Vector7d = Eigen::Matrix<double, 7, 1>;
using Matrix67d = Eigen::Matrix<double, 6, 7>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

struct LwrArmOptions {
  Eigen::Isometry3d tool_in_flange = Eigen::Isometry3d::Identity();  // grasp frame on the flange
  Vector7d q_min, q_max, qdot_max;   // rad, rad/s (defaults: the data sheet's)
  double servo_time_constant = 0.02; // s, joint velocity servo lag
  double brake_accel = 5.0;          // rad/s^2, the speed towards a joint limit allows braking at this
  double damping = 1e-3;             // DLS damping (m, rad scale) near singularities
  double null_space_gain = 0.5;      // 1/s, pull towards the joint range centres
  double command_timeout = 0.2;      // s without a command: the twist command is zeroed
  LwrArmOptions();
  bool IsValid(std::string* why = nullptr) const;
};

class LwrArm {
 public:
  explicit LwrArm(const LwrArmOptions& o = {});

  /// Flange pose for joint angles q (base frame).
  static Eigen::Isometry3d flange_pose(const Vector7d& q);
  /// Geometric Jacobian (base frame) of a point attached to the flange at p_flange: rows
  /// [linear velocity of that point; angular velocity].
  static Matrix67d jacobian(const Vector7d& q, const Eigen::Vector3d& p_flange);

  /// Damped least-squares IK for the tool pose from q_start (position and orientation);
  /// throws std::runtime_error if it does not reach 1e-6 m / 1e-6 rad in 1000 iterations or
  /// the solution leaves the joint limits.
  Vector7d inverse_kinematics(const Eigen::Isometry3d& tool_pose, const Vector7d& q_start) const;

  void set_joint_positions(const Vector7d& q);
  /// Tool twist command [v; w] (base frame) at time t_s; non-finite values are refused (false).
  bool command(const Vector6d& twist, double t_s);
  void stop() { twist_cmd_.setZero(); }
  void step(double dt, double t_s);

  const Vector7d& q() const { return q_; }
  const Vector7d& qdot() const { return qdot_; }
  Eigen::Isometry3d flange() const { return flange_pose(q_); }
  Eigen::Isometry3d tool() const { return flange_pose(q_) * o_.tool_in_flange; }
  /// [v; w] of a point fixed to the flange (p in the flange frame), base frame.
  Vector6d point_twist(const Eigen::Vector3d& p_flange) const { return jacobian(q_, p_flange) * qdot_; }
  bool limited() const { return limited_; }
  std::uint64_t refused_commands() const { return refused_; }
  std::uint64_t timeouts() const { return timeouts_; }
  const LwrArmOptions& options() const { return o_; }

 private:
  LwrArmOptions o_;
  Vector7d q_ = Vector7d::Zero(), qdot_ = Vector7d::Zero();
  Vector6d twist_cmd_ = Vector6d::Zero();
  double last_cmd_t_ = -1e300;
  bool timed_out_ = true, limited_ = false;
  std::uint64_t refused_ = 0, timeouts_ = 0;
};

}  // namespace pliant::hwsim
