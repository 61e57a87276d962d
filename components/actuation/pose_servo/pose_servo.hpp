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

#include <deque>
#include <limits>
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
  /// Once stopped, the stop is kept this long whatever the error (s; 0: off), and only then is
  /// the resume band checked. The blind-FEM estimate catches up with a stop over the force
  /// average's window: a resume decided on it before then chatters.
  double settle_time = 0.0;
  /// Acceleration limit per linear axis (m/s^2; 0: none): the commanded velocity changes by at
  /// most this per second. The 4.3 kg hand's inertia is in the wrist sensor's reading; a step in
  /// velocity is a force spike the payload compensation has to remove sample for sample.
  double max_linear_acceleration = 0.0;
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
/// gives a zero twist with holding = true. `was_within_tolerance`: the previous update stopped,
/// `stopped_for` s ago (the stop is kept while stopped_for < options.settle_time; then the
/// resume band decides).
ServoCommand servo_update(const Eigen::Vector3d& current_position, const Eigen::Quaterniond& current_orientation,
                          const Eigen::Vector3d& target_position, const Eigen::Quaterniond& target_orientation,
                          const Eigen::Quaterniond& base_R_object, bool valid, const ServoOptions& options,
                          bool was_within_tolerance = false,
                          double stopped_for = std::numeric_limits<double>::infinity());

/// Rate limit of `desired` against the previous command `previous` over `dt` s (object-frame
/// twist, options.max_linear_acceleration on the linear part; 0: `desired` unchanged). A holding
/// command (invalid input) is never shaped: zero at once is the safe answer. The base-frame twist
/// is rotated again from the shaped object-frame twist.
ServoCommand limit_acceleration(const ServoCommand& desired, const Vector6& previous_object, double dt,
                                const Eigen::Quaterniond& base_R_object, const ServoOptions& options);

/// Lag compensation (a Smith predictor) for an estimate of a time-averaged input. The blind-FEM
/// pose at stamp s answers the contact force averaged over [s - W/2, s + W/2] (the force
/// observer's moving average is stamped at its window centre), so while the arm moves it trails
/// the grasp by what the arm did since. The servo knows what it commanded: p(t), the integral of
/// its own object-frame velocity, and correction(now, s) = p(now) - mean of p over that window is
/// the motion the estimate cannot yet show. The controlled pose is estimate + correction: the
/// correction is bounded by the last W s of commands and is exactly zero once the servo has
/// commanded nothing over the window, so every stop the servo keeps is decided on the
/// force-based estimate alone. Times in s on one clock; positions in m.
class CommandHistory {
 public:
  /// `window`: W (> 0); history older than `keep` s before the newest command is dropped.
  explicit CommandHistory(double window, double keep = 5.0);
  /// The velocity commanded from t on (t non-decreasing; an earlier t is ignored).
  void add(double t, const Eigen::Vector3d& velocity);
  /// The displacement commanded since the first add() up to t (0 before it).
  Eigen::Vector3d position(double t) const;
  /// p(now) - mean of p over [stamp - W/2, stamp + W/2] (the part after `now` counts as p(now)).
  Eigen::Vector3d correction(double now, double stamp) const;
  double window() const { return window_; }

 private:
  struct Segment {
    double t;
    Eigen::Vector3d p, v;  // position at t, velocity from t
  };
  Eigen::Vector3d mean(double a, double b, double now) const;  // of p - p(now) over [a, b]
  double window_, keep_;
  std::deque<Segment> seg_;
};

}  // namespace pliant::pose_servo
