#pragma once
// Force-observer algorithms (seed 002 §2.1, eqs. 1-5) without DDS or sockets:
//   F_meas^s = F_nc^s + F_c^s + b     (sensor frame s, b: sensor bias)
// The non-contact wrench F_nc of the hand (payload) is a rigid-body model identified from a
// motion without contact (PayloadIdentifier, linear least squares), then evaluated from the
// specific force and the angular velocity/acceleration at the sensor (from the wrist IMU and
// the arm's kinematics, aligned in time by TimedBuffer). MovingAverage is the seed's 50-sample
// filter; to_object_frame is eq. (5), F^o = Ad_g^T F^s.
//
// Payload model (m: mass, h = m c: first moment, c: centre of mass in s). With f the specific
// force (a - g) of the sensor origin, w and dw the angular velocity and acceleration, all in s:
//   force  = -m f - dw x h - w x (w x h)
//   torque = f x h                           (about the sensor origin)
// The torque keeps the first moment only: the hand's rotational inertia (I dw + w x I w) is
// below the sensor's noise at the wrist rates of these tasks (docs/foam_bench.md) and the FEM
// uses the force only. The unknowns theta = [m, h, b_force, b_torque] (10) enter linearly.
//
// Signs: a wrench "measured" is what the tool side applies to the sensor (ATI's convention);
// the contact part F_c is what the object applies to the hand; the observer publishes its
// negative, the wrench the hand applies to the object (what the FEM's grasp nodes receive).
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <deque>
#include <string>
#include <vector>

namespace pliant::force_observer {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

/// Kinematic state of the sensor frame at one instant, in the sensor frame.
struct SensorMotion {
  Eigen::Vector3d specific_force = Eigen::Vector3d::Zero();  // m/s^2, a - g of the sensor origin
  Eigen::Vector3d omega = Eigen::Vector3d::Zero();           // rad/s
  Eigen::Vector3d alpha = Eigen::Vector3d::Zero();           // rad/s^2
};

struct Payload {
  double mass = 0.0;                                  // kg
  Eigen::Vector3d com = Eigen::Vector3d::Zero();      // m, in the sensor frame
  Vector6d bias = Vector6d::Zero();                   // N, N*m: sensor offset at identification
  Eigen::Matrix<double, 10, 10> covariance = Eigen::Matrix<double, 10, 10>::Zero();  // of theta
  double residual_force_rms = 0.0;                    // N
  double residual_torque_rms = 0.0;                   // N*m
  std::size_t samples = 0;
  /// Non-contact wrench (without bias) for a motion.
  Vector6d wrench(const SensorMotion& m) const;
  /// Jacobian of wrench(m) + bias w.r.t. theta (6 x 10).
  Eigen::Matrix<double, 6, 10> regressor(const SensorMotion& m) const;
};

/// Rows of the linear model for one sample: wrench = A(motion) * theta.
Eigen::Matrix<double, 6, 10> payload_regressor(const SensorMotion& m);

struct PayloadIdentifierOptions {
  double torque_weight = 10.0;         // 1/m: torque rows weighted so N and N*m rows balance
  double min_gravity_spread = 0.3;     // rad: the motion must tilt the gravity direction this much
  std::size_t min_samples = 200;
  bool IsValid(std::string* why = nullptr) const;
};

/// Accumulates normal equations (constant memory), then solves. Thread-compatible.
class PayloadIdentifier {
 public:
  explicit PayloadIdentifier(const PayloadIdentifierOptions& o = {});
  void add(const SensorMotion& motion, const Vector6d& measured);
  std::size_t samples() const { return n_; }
  void clear();
  /// Throws std::runtime_error naming the cause: too few samples, a motion that does not tilt
  /// the gravity direction enough to separate mass from bias, or a singular system.
  Payload solve() const;

 private:
  PayloadIdentifierOptions o_;
  // Normal equations of the force rows [0] and the (weighted) torque rows [1].
  Eigen::Matrix<double, 10, 10> ata_[2];
  Eigen::Matrix<double, 10, 1> atb_[2];
  double btb_[2] = {0.0, 0.0};
  std::size_t n_ = 0;
  Eigen::Matrix3d dir_scatter_ = Eigen::Matrix3d::Zero();  // sum of d d^T, d = unit specific force
};

/// Specific force of the sensor origin from an accelerometer at r (sensor frame) whose axes
/// are R_s_imu in s: f_s = R f_imu - dw x r - w x (w x r).
Eigen::Vector3d specific_force_at_sensor(const Eigen::Vector3d& f_imu, const Eigen::Matrix3d& R_s_imu,
                                         const Eigen::Vector3d& r_imu_s, const Eigen::Vector3d& omega_s,
                                         const Eigen::Vector3d& alpha_s);

/// eq. (5): a wrench given in frame s (torque about s's origin) expressed in frame o (torque
/// about o's origin), T_os = pose of s in o. [F^o; t^o] = [R 0; [p]x R R] [F^s; t^s].
Matrix6d wrench_adjoint_transpose(const Eigen::Isometry3d& T_os);

/// Moving average over the last n samples of a 6-vector; also their sample covariance.
class MovingAverage {
 public:
  explicit MovingAverage(std::size_t n = 50);
  void push(const Vector6d& x);
  bool full() const { return buf_.size() == n_; }
  std::size_t size() const { return buf_.size(); }
  void clear();
  Vector6d mean() const;
  /// Sample covariance of the window's samples (zero with fewer than 2).
  Matrix6d sample_covariance() const;

 private:
  std::size_t n_;
  std::deque<Vector6d> buf_;
  Vector6d sum_ = Vector6d::Zero();
  std::size_t pushes_since_resum_ = 0;
};

/// Time-indexed samples with linear interpolation (vectors of a fixed dimension), for delay
/// alignment of the IMU and the arm state against the F/T stream. Samples must come in
/// increasing time; an older one is dropped and counted.
class TimedBuffer {
 public:
  explicit TimedBuffer(double horizon_s = 1.0) : horizon_s_(horizon_s) {}
  /// False (counted) when t is not after the newest sample or x is not finite.
  bool push(double t, const Eigen::VectorXd& x);
  bool empty() const { return t_.empty(); }
  double newest() const { return t_.empty() ? -1e300 : t_.back(); }
  double oldest() const { return t_.empty() ? 1e300 : t_.front(); }
  /// Interpolated at t; false when t is outside [oldest, newest].
  bool at(double t, Eigen::VectorXd* out) const;
  std::uint64_t rejected() const { return rejected_; }
  void clear() {
    t_.clear();
    x_.clear();
  }

 private:
  double horizon_s_;
  std::deque<double> t_;
  std::deque<Eigen::VectorXd> x_;
  std::uint64_t rejected_ = 0;
};

}  // namespace pliant::force_observer
