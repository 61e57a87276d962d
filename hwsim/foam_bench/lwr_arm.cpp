#include "hwsim/foam_bench/lwr_arm.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include <cmath>
#include <stdexcept>

namespace pliant::hwsim {

namespace {
constexpr double kDeg = M_PI / 180.0;
constexpr std::array<double, 7> kAlpha{{M_PI / 2, -M_PI / 2, -M_PI / 2, M_PI / 2, M_PI / 2, -M_PI / 2, 0.0}};
constexpr std::array<double, 7> kD{{0.3105, 0.0, 0.4, 0.0, 0.39, 0.0, 0.078}};

Eigen::Isometry3d dh(double theta, double d, double alpha) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  const double ct = std::cos(theta), st = std::sin(theta), ca = std::cos(alpha), sa = std::sin(alpha);
  T.matrix() << ct, -st * ca, st * sa, 0.0, st, ct * ca, -ct * sa, 0.0, 0.0, sa, ca, d, 0, 0, 0, 1;
  return T;
}

Eigen::Vector3d rotation_error(const Eigen::Matrix3d& R_des, const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R_des * R.transpose());
  return aa.angle() * aa.axis();
}
}  // namespace

LwrArmOptions::LwrArmOptions() {
  q_max << 170, 120, 170, 120, 170, 120, 170;
  q_max *= kDeg;
  q_min = -q_max;
  qdot_max << 110, 110, 128, 128, 204, 184, 184;
  qdot_max *= kDeg;
}

bool LwrArmOptions::IsValid(std::string* why) const {
  auto fail = [&](const char* s) {
    if (why) *why = s;
    return false;
  };
  if (!((q_max - q_min).array() > 0).all()) return fail("q_max must exceed q_min");
  if (!(qdot_max.array() > 0).all()) return fail("qdot_max must be > 0");
  if (!(servo_time_constant > 0)) return fail("servo_time_constant must be > 0");
  if (!(damping >= 0) || !(null_space_gain >= 0) || !(command_timeout > 0)) return fail("bad damping/gain/timeout");
  return true;
}

LwrArm::LwrArm(const LwrArmOptions& o) : o_(o) {
  std::string why;
  if (!o_.IsValid(&why)) throw std::invalid_argument("LwrArm: " + why);
}

Eigen::Isometry3d LwrArm::flange_pose(const Vector7d& q) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 7; ++i) T = T * dh(q(i), kD[i], kAlpha[i]);
  return T;
}

Matrix67d LwrArm::jacobian(const Vector7d& q, const Eigen::Vector3d& p_flange) {
  std::array<Eigen::Vector3d, 7> z, o;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 7; ++i) {
    z[i] = T.linear().col(2);
    o[i] = T.translation();
    T = T * dh(q(i), kD[i], kAlpha[i]);
  }
  const Eigen::Vector3d p = T * p_flange;
  Matrix67d J;
  for (int i = 0; i < 7; ++i) {
    J.block<3, 1>(0, i) = z[i].cross(p - o[i]);
    J.block<3, 1>(3, i) = z[i];
  }
  return J;
}

Vector7d LwrArm::inverse_kinematics(const Eigen::Isometry3d& tool_pose, const Vector7d& q_start) const {
  Vector7d q = q_start;
  const Eigen::Vector3d p_tool = o_.tool_in_flange.translation();
  for (int it = 0; it < 1000; ++it) {
    const Eigen::Isometry3d T = flange_pose(q) * o_.tool_in_flange;
    Vector6d e;
    e.head<3>() = tool_pose.translation() - T.translation();
    e.tail<3>() = rotation_error(tool_pose.linear(), T.linear());
    if (e.head<3>().norm() < 1e-6 && e.tail<3>().norm() < 1e-6) {
      if (((q - o_.q_min).array() < 0).any() || ((o_.q_max - q).array() < 0).any())
        throw std::runtime_error("LwrArm IK: the solution leaves the joint limits");
      return q;
    }
    const Matrix67d J = jacobian(q, p_tool);
    const Eigen::Matrix<double, 6, 6> A = J * J.transpose() + 1e-4 * Eigen::Matrix<double, 6, 6>::Identity();
    const Eigen::Matrix<double, 7, 6> Jp = J.transpose() * A.ldlt().solve(Eigen::Matrix<double, 6, 6>::Identity());
    // Task step (at most 0.2 rad per joint) plus a null-space pull back to the start posture.
    Vector7d dq = Jp * e;
    const double m = dq.cwiseAbs().maxCoeff();
    if (m > 0.2) dq *= 0.2 / m;
    if (e.norm() > 1e-4) dq += (Eigen::Matrix<double, 7, 7>::Identity() - Jp * J) * (0.1 * (q_start - q));
    q += dq;
    for (int i = 0; i < 7; ++i) q(i) = std::remainder(q(i), 2.0 * M_PI);
  }
  throw std::runtime_error("LwrArm IK: no convergence for the requested tool pose (out of reach?)");
}

void LwrArm::set_joint_positions(const Vector7d& q) {
  q_ = q.cwiseMax(o_.q_min).cwiseMin(o_.q_max);
  qdot_.setZero();
}

bool LwrArm::command(const Vector6d& twist, double t_s) {
  if (!twist.allFinite()) {
    ++refused_;
    return false;
  }
  twist_cmd_ = twist;
  last_cmd_t_ = t_s;
  timed_out_ = false;
  return true;
}

void LwrArm::step(double dt, double t_s) {
  if (!timed_out_ && t_s - last_cmd_t_ > o_.command_timeout) {
    timed_out_ = true;
    ++timeouts_;
    twist_cmd_.setZero();
  }
  const Matrix67d J = jacobian(q_, o_.tool_in_flange.translation());
  const Eigen::Matrix<double, 6, 6> A =
      J * J.transpose() + o_.damping * o_.damping * Eigen::Matrix<double, 6, 6>::Identity();
  const Eigen::Matrix<double, 7, 6> Jp = J.transpose() * A.ldlt().solve(Eigen::Matrix<double, 6, 6>::Identity());
  Vector7d qd = Jp * twist_cmd_;
  // Null space: drift towards the centre of the joint ranges without moving the tool.
  if (twist_cmd_.squaredNorm() > 0) {
    const Vector7d centre = 0.5 * (o_.q_min + o_.q_max);
    qd += (Eigen::Matrix<double, 7, 7>::Identity() - Jp * J) * (o_.null_space_gain * (centre - q_));
  }
  // Joint position limits: the speed towards a limit is what can still brake before it at
  // brake_accel (no velocity into a limit, no step stop at it).
  limited_ = false;
  for (int i = 0; i < 7; ++i) {
    const double up = std::sqrt(2.0 * o_.brake_accel * std::max(0.0, o_.q_max(i) - q_(i)));
    const double down = std::sqrt(2.0 * o_.brake_accel * std::max(0.0, q_(i) - o_.q_min(i)));
    if (qd(i) > up || qd(i) < -down) {
      qd(i) = std::max(-down, std::min(up, qd(i)));
      limited_ = true;
    }
  }
  // Velocity limits: scale the whole vector (keeps the twist's direction).
  double s = 1.0;
  for (int i = 0; i < 7; ++i) s = std::max(s, std::abs(qd(i)) / o_.qdot_max(i));
  if (s > 1.0) {
    qd /= s;
    limited_ = true;
  }
  const double a = 1.0 - std::exp(-dt / o_.servo_time_constant);
  qdot_ += a * (qd - qdot_);
  q_ += dt * qdot_;
  for (int i = 0; i < 7; ++i) {
    if (q_(i) > o_.q_max(i)) { q_(i) = o_.q_max(i); qdot_(i) = 0.0; }
    if (q_(i) < o_.q_min(i)) { q_(i) = o_.q_min(i); qdot_(i) = 0.0; }
  }
}

}  // namespace pliant::hwsim
