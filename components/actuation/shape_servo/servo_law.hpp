#pragma once
// Dual-arm cable shape servoing (seed 001 ch. 4.3-4.4, eqs. 3.5, 4.12-4.13): decisions taken
// at each rest of the grippers, plus the motion executor that turns an increment delta_r into
// saturated velocity commands. Pure Eigen, no DDS.
//
// Poses and increments are r = [x1 y1 theta1 x2 y2 theta2] (m, m, rad; 1 = left, 2 = right).
// Scaled coordinates r~ = D^-1 r, D = diag(l, l, 1, l, l, 1), l = length_scale (m), make
// translations (fractions of the cable length) and rotations (rad) commensurate; the norm
// limit r_max and the pseudo-inverse act in them.
//
// Control law (eq. 4.12 with the gain of eq. 3.5, saturation of eq. 4.13):
//   delta_r~ = gain * pinv(L~) (s* - s),  L~ = L_hat D,
//   delta_r~ <- r_max delta_r~ / |delta_r~|  if |delta_r~| >= r_max,
// pinv truncating singular values below pinv_rcond * sigma_1 (an ill-conditioned L_hat must not
// produce huge steps along its weakest direction). The increment is then shortened (halved up
// to 20 times) until the grippers' distance stays <= max_gripper_distance (an inextensible
// cable cannot be stretched; 0 disables the check).
//
// Phases (ShapeServo::step):
//   INITIALISING: `init_motions` random motions to poses start + u_k, u_k uniform in
//     +-init_translation_fraction * l (x, y) and +-init_rotation (theta) for both grippers
//     (Fig. 5.4's "10 random motions within +-5 % of the length and +-5 deg"; relative to the
//     start pose so they cannot drift). If L_hat is still invalid after them (the learned model
//     needs its own samples first), more random motions, up to max_init_motions, else FAILED.
//   SERVOING: at each rest, average shape error <= termination_px -> CONVERGED; iterations ==
//     max_iterations -> FAILED; else the control law above. Stall: when the law's increment is
//     shorter than stall_motion (scaled) the feature error has no component the estimate can
//     act on (e.g. the learned subspace misses the remaining error); then a random excitation
//     motion of excitation_fraction times the initialisation amplitudes is executed instead,
//     which gives the estimators (and the learned subspace) new data. It counts as an iteration.
//   CONVERGED / FAILED are latched until reset().
//
// Thread-safety: plain values; one per thread.

#include <Eigen/Core>

#include <cstdint>
#include <random>
#include <string>

namespace pliant::dlo {

using Pose6 = Eigen::Matrix<double, 6, 1>;

enum class ServoPhase { kWaiting, kInitialising, kServoing, kConverged, kFailed };
const char* to_string(ServoPhase phase);

struct ShapeServoOptions {
  double gain = 1.0;                    // lambda of eq. 3.5, (0, 2]
  double r_max = 0.05;                  // max |delta_r~| per iteration (eq. 4.13), > 0
  double length_scale = 0.5;            // m, l of D (use the cable length), > 0
  double pinv_rcond = 1e-3;             // truncation of pinv(L~), (0, 1)
  double termination_px = 1.0;          // average shape error to stop at, px, > 0
  int max_iterations = 200;             // servo iterations before FAILED, >= 1
  int init_motions = 10;                // random initialisation motions, >= 0
  int max_init_motions = 30;            // >= init_motions
  double init_translation_fraction = 0.05;  // of length_scale, >= 0
  double init_rotation = 5.0 * M_PI / 180.0;  // rad, >= 0
  double max_gripper_distance = 0.0;    // m, >= 0 (0: no feasibility check)
  double stall_motion = 1e-3;           // scaled; increments shorter than this excite instead (0: off)
  double excitation_fraction = 0.2;     // of the initialisation amplitudes, [0, 1]
  std::uint32_t seed = 1;               // initialisation motions' random seed
  bool IsValid(std::string* why = nullptr) const;
};

/// Eqs. 4.12-4.13 in isolation: increment (SI) for feature error e = s* - s and L_hat (m x 6,
/// px/m and px/rad). Throws std::invalid_argument on size mismatch or non-finite input.
Pose6 servo_increment(const Eigen::MatrixXd& L, const Eigen::VectorXd& e, const ShapeServoOptions& o,
                      bool* saturated = nullptr);

struct ServoStep {
  ServoPhase phase = ServoPhase::kWaiting;
  Pose6 increment = Pose6::Zero();  // m, rad: motion to execute now (zero if none)
  bool saturated = false;           // r_max or the distance limit shortened it
  double feature_error = 0.0;       // px, |s* - s|
  std::string reason;               // set on phase changes
};

class ShapeServo {
 public:
  /// Throws std::invalid_argument if !options.IsValid().
  explicit ShapeServo(const ShapeServoOptions& options = {});
  /// Starts a new task from the current gripper pose (phase INITIALISING, or SERVOING if
  /// init_motions is 0).
  void reset(const Pose6& start_pose);

  /// One decision at a rest. `L` is L_hat (SI) or empty if the estimate is not valid; s and s_star
  /// must have L's row count when L is given. ase_px: average shape error of the current contour
  /// against the target. Throws std::logic_error before reset(), std::invalid_argument on
  /// mismatched sizes.
  ServoStep step(const Pose6& pose, const Eigen::VectorXd& s, const Eigen::VectorXd& s_star, double ase_px,
                 const Eigen::MatrixXd& L);

  ServoPhase phase() const { return phase_; }
  int iterations() const { return iterations_; }
  int excitations() const { return excitations_; }
  int initialisation_motions() const { return init_done_; }
  const ShapeServoOptions& options() const { return options_; }

 private:
  Pose6 limit_distance(const Pose6& pose, const Pose6& inc, bool* shortened) const;
  Pose6 random_offset(double fraction);

  ShapeServoOptions options_;
  std::mt19937 rng_;
  ServoPhase phase_ = ServoPhase::kWaiting;
  Pose6 start_ = Pose6::Zero();
  int iterations_ = 0, init_done_ = 0, excitations_ = 0;
};

/// Turns a pose goal into velocity commands: v = (goal - pose) / time_constant, scaled down
/// uniformly (direction kept) so that |(vx, vy)| <= max_linear_speed and |vtheta| <=
/// max_angular_speed for each gripper (per-axis limits of the bench are then met as well). A motion is done when the remaining error is within
/// done_fraction of the planned increment (component-wise, scaled norm) or within the absolute
/// tolerances, or on timeout (done() then reports timed_out()).
struct MotionOptions {
  double max_linear_speed = 0.05;    // m/s, > 0
  double max_angular_speed = 0.5;    // rad/s, > 0
  double time_constant = 0.1;        // s, > 0
  double done_fraction = 0.05;       // of |planned increment~|, [0, 1)
  double translation_tolerance = 2e-5;  // m, > 0
  double rotation_tolerance = 1e-4;  // rad, > 0
  double timeout = 10.0;             // s, > 0
  double length_scale = 0.5;         // m, for the scaled norm
  bool IsValid(std::string* why = nullptr) const;
};

class MotionExecutor {
 public:
  explicit MotionExecutor(const MotionOptions& options = {});
  /// Starts a motion from `pose` by `increment` at time t (s).
  void start(const Pose6& pose, const Pose6& increment, double t);
  /// Velocity command (m/s, rad/s) for the measured pose at time t; zero once done.
  Pose6 velocity(const Pose6& pose, double t);
  bool active() const { return active_; }
  bool timed_out() const { return timed_out_; }
  /// True if the last velocity() had to be scaled down to respect the speed limits.
  bool saturated() const { return saturated_; }
  const Pose6& goal() const { return goal_; }
  void cancel() { active_ = false; }

 private:
  MotionOptions options_;
  Pose6 goal_ = Pose6::Zero();
  double planned_ = 0.0, t_start_ = 0.0;
  bool active_ = false, timed_out_ = false, saturated_ = false;
};

/// Scales v uniformly so every component respects the per-gripper limits; sets *saturated.
Pose6 saturate_velocity(const Pose6& v, double max_linear, double max_angular, bool* saturated = nullptr);

}  // namespace pliant::dlo
