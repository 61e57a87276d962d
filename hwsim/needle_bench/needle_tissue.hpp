#pragma once
// Needle bench physics: a bevel-tip needle in a tissue block, driven by an insertion unit
// (carriage on a lead screw + shaft rotation). Pure model, no DDS: the needle_bench
// component runs it at a fixed step in simulation time and wraps it with ports and the
// Aurora emulator. See hwsim/needle_bench/README.md.
//
// Frames: the task frame is the entry frame of seed 000 ch. VI (origin at the entry point on
// the centre of a 10 x 10 cm face, z = the long axis of the medium = the nominal insertion
// direction). The needle state q = [x y z alpha beta gamma] follows components/models/needle
// (R = Rx(alpha) Ry(beta) Rz(gamma), the tip bends towards its -y axis).
//
// Insertion unit: commanded speeds are sanitised (non-finite -> 0, negative insertion -> 0,
// both counted), clamped to the speed limits, then followed with bounded acceleration. The
// carriage depth (= inserted arc length: no buckling, follow-the-leader shaft) and the
// shaft angle integrate the speeds exactly (trapezoid: exact for constant acceleration).
// Watchdog: with no command for `command_timeout` s the targets drop to zero (the unit
// decelerates at its acceleration limits). Leaving the medium or reaching the carriage
// travel stops the insertion (rotation still allowed) until the next trial reset.
//
// Needle: each step propagates the true tip exactly on SE(3) with the step's dl and dtheta
// (needle::propagate through a depth-indexed CurvatureProfile). The true curvature is drawn
// per trial: r ~ N(radius_mean, radius_sd) (clamped to >= 0.25 radius_mean); with a
// `curvature_profile` (pairs depth_m radius_m, nominal per-layer radii) each layer's radius
// is scaled by r / radius_mean, so one draw moves the whole needle.
//
// Truth curvature statistics: per trial that inserted, the effective radius is
// 1 / (arc-length-weighted mean curvature along its path, entry transient excluded) —
// exactly the drawn r for a uniform medium without effects. radius_stats() gives mean/SD/count over those trials (the current one
// included once it has inserted).
//
// Effects the estimators and the controller do not model (TissueEffects, all on by default,
// each off with its parameter at 0; README "What differs from the estimators' model"):
// torsional wind-up of the shaft (the tip roll lags the base rotation inside a depth-growing
// dead band), a curvature that changes with depth, insertion speed and over the entry
// transient, a lateral drift of the path, and slip between carriage and tip advance.
//
// Thread-safety: none (one owner thread).

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <deque>
#include <random>
#include <string>
#include <vector>

#include "models/needle/needle_model.hpp"

namespace pliant::hwsim {

struct InsertionUnitLimits {
  double max_insertion_speed = 0.010;       ///< m/s (u1 >= 0: no retraction)
  double max_rotation_speed = 2.0 * M_PI;   ///< rad/s, |u2|
  double max_insertion_accel = 0.05;        ///< m/s^2
  double max_rotation_accel = 30.0;         ///< rad/s^2
  double travel = 0.200;                    ///< m, carriage travel from the entry point
  double depth_resolution = 1e-6;           ///< m per encoder count (lead screw encoder)
  double angle_resolution = 2.0 * M_PI / 4096.0;  ///< rad per encoder count (shaft)
  bool IsValid(std::string* why = nullptr) const;
};

/// The bench's departures from the unicycle model the chain uses. Each is a documented
/// default (hwsim/needle_bench/README.md, "Bench effects") and 0 switches it off.
struct TissueEffects {
  /// Torsional compliance (Coulomb friction along the inserted shaft winds the shaft up):
  /// the tip roll stays inside a dead band of half-width
  ///   w(l) = torsion_deadband + torsion_windup_per_m * l   (l = inserted tip arc length)
  /// around the base (encoder) angle; it moves only when the base drags it at the band's
  /// edge. Continuous rotation in one direction: the tip lags by w(l); a reversal: the tip
  /// stands still until the base has turned 2 w(l).
  double torsion_deadband = 0.0;          ///< rad at zero depth
  double torsion_windup_per_m = 2.0;      ///< rad of dead band per m inserted (11.5 deg per 100 mm)
  /// Curvature multiplier (1 + depth_gradient * l) * (v / v_ref)^(-speed_exponent) *
  /// (1 - exp(-l / engage_length)), l = inserted arc length, v = carriage speed.
  double curvature_depth_gradient = -0.2; ///< 1/m: -3 % over 150 mm (the shaft in tissue resists)
  double curvature_speed_exponent = 0.03; ///< faster insertion -> straighter (2x speed: -2 %)
  double curvature_reference_speed = 0.001;  ///< m/s where the speed factor is 1
  double curvature_engage_length = 0.002; ///< m: the bevel engages over the first mm
  /// Lateral tissue drift: the tip is displaced sideways (task x, y) by eps * dl, eps an
  /// Ornstein-Uhlenbeck process in arc length (stationary SD drift_slope_sd per axis,
  /// correlation length drift_correlation_length), drawn from its stationary law per trial.
  double drift_slope_sd = 0.004;          ///< rad (0.004 over 120 mm: ~0.4 mm of drift)
  double drift_correlation_length = 0.03; ///< m
  /// The tip advances (1 - slip) of the carriage advance (shaft compression, tissue
  /// dimpling): the encoder depth over-states the inserted arc length.
  double slip = 0.02;
  /// Every effect off: the bench is then the chain's kinematic model with the per-trial
  /// curvature draw (the tests of the base mechanics use this).
  static TissueEffects none();
  bool IsValid(std::string* why = nullptr) const;
};

struct NeedleTissueOptions {
  double radius_mean = 0.121;   ///< m, nominal radius of curvature (seed 000: 12.1 cm)
  double radius_sd = 0.0035;    ///< m, trial-to-trial SD of the radius (0.35 cm)
  /// Empty: uniform medium. Else pairs (depth_m, radius_m), depths strictly increasing:
  /// pair i's (nominal) radius applies from depth_i on (the first also before it).
  std::vector<double> curvature_profile;
  /// Medium (task frame, m): a 10 x 10 x 20 cm block, entry at the centre of a face.
  Eigen::Vector3d medium_min{-0.05, -0.05, 0.0};
  Eigen::Vector3d medium_max{0.05, 0.05, 0.20};
  /// Tip orientation at the entry (alpha, beta, gamma in rad); position is the origin.
  Eigen::Vector3d entry_angles = Eigen::Vector3d::Zero();
  double coil_offset = 0.005;     ///< m, coil centre this far behind the tip along the shaft
  double command_timeout = 0.5;   ///< s without a command -> the unit decelerates to zero
  std::uint64_t seed = 1;
  InsertionUnitLimits unit;
  TissueEffects effects;
  bool IsValid(std::string* why = nullptr) const;
};

/// Encoder readback of the unit (quantised positions; speeds from successive readbacks).
struct UnitReadback {
  double insertion_depth = 0.0;   ///< m
  double insertion_speed = 0.0;   ///< m/s
  double rotation_angle = 0.0;    ///< rad, unwrapped
  double rotation_speed = 0.0;    ///< rad/s
  bool saturated = false;         ///< a speed or acceleration limit is active
  bool at_travel_limit = false;
};

/// Coil pose in the task frame (position m; orientation whose +z is the shaft tangent).
struct CoilPose {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
};

struct RadiusStats {
  double mean = 0.0;     ///< m
  double sd = 0.0;       ///< m (sample SD, 0 for fewer than 2)
  std::uint32_t count = 0;
};

struct NeedleTissueCounters {
  std::uint64_t non_finite_commands = 0;
  std::uint64_t negative_insertion_commands = 0;
  std::uint64_t clamped_commands = 0;      ///< commands beyond a speed limit
  std::uint64_t watchdog_stops = 0;        ///< fresh -> stale transitions
  std::uint64_t medium_exits = 0;
  std::uint64_t trials = 0;                ///< trial resets
};

class NeedleTissueSim {
 public:
  /// Throws std::invalid_argument when the options are invalid (message says why).
  explicit NeedleTissueSim(NeedleTissueOptions options);

  /// Sets the simulation time without stepping (e.g. at activation).
  void set_time(double t_s) { t_ = t_s; }
  double time() const { return t_; }

  /// A command received at the current time. A `trial` different from the current one
  /// resets the needle to the entry and draws a new curvature (if the current trial has
  /// not inserted yet, it is only relabelled: no draw is wasted).
  void command(double insertion_speed, double rotation_speed, std::uint32_t trial);
  /// Emergency stop (pliant/stop): targets zero while engaged.
  void set_stop(bool engaged) { stop_ = engaged; }
  /// Advances by dt > 0 seconds.
  void step(double dt);
  /// Resets to the entry with a fresh curvature draw under the given trial number.
  void reset_trial(std::uint32_t trial);

  // Truth.
  const needle::State& tip_state() const { return q_; }
  Eigen::Vector3d tip_position() const { return q_.head<3>(); }
  /// True curvature at the tip now (profile and every curvature effect).
  double kappa_at_tip() const;
  /// Inserted arc length of the tip (m) = carriage depth * (1 - slip).
  double inserted_length() const { return l_; }
  /// Carriage depth (m): what the insertion encoder measures.
  double carriage_depth() const { return s_; }
  /// Base (encoder side) shaft angle, rad, unwrapped.
  double shaft_angle() const { return theta_; }
  /// Tip roll angle of the shaft (rad, unwrapped; = shaft_angle() without torsion).
  double tip_shaft_angle() const { return theta_tip_; }
  /// Current dead-band half-width of the torsional wind-up (rad).
  double torsion_band() const;
  /// Accumulated lateral drift of the path (task x, y; m) in this trial.
  Eigen::Vector2d lateral_drift() const { return drift_; }
  double insertion_speed() const { return v_; }
  double rotation_speed() const { return w_; }
  bool command_stale() const { return t_ - last_command_t_ > options_.command_timeout; }
  bool out_of_medium() const { return out_of_medium_; }
  bool at_travel_limit() const { return s_ >= options_.unit.travel - 1e-12; }
  bool saturated() const { return saturated_; }
  std::uint32_t trial() const { return trial_; }
  /// Drawn radius (m) of the current trial (the nominal scale with a profile).
  double trial_radius() const { return trial_radius_; }
  const needle::CurvatureProfile& profile() const { return profile_; }
  RadiusStats radius_stats() const;
  CoilPose coil_pose() const;
  const NeedleTissueCounters& counters() const { return counters_; }
  const NeedleTissueOptions& options() const { return options_; }
  bool inside_medium(const Eigen::Vector3d& p) const;

  /// Encoder readback now; speeds are the quantised position differences since the
  /// previous call (0 on the first call after a reset; a second call at the same time
  /// returns the previous readback).
  UnitReadback read_encoders();

 private:
  struct Sample {
    double s;
    Eigen::Vector3d p;
    Eigen::Quaterniond r;
    double theta;  // shaft angle when the tip was here
  };
  needle::CurvatureProfile make_profile(double radius) const;
  double effect_factor(double l, double speed, bool engage) const;
  needle::State entry_state() const;

  NeedleTissueOptions options_;
  std::mt19937_64 rng_;
  needle::CurvatureProfile profile_{1.0};
  needle::State q_;
  double t_ = 0.0;
  double s_ = 0.0, theta_ = 0.0;   // carriage depth, base shaft angle
  double l_ = 0.0, theta_tip_ = 0.0;  // tip arc length, tip roll of the shaft
  Eigen::Vector2d drift_slope_ = Eigen::Vector2d::Zero(), drift_ = Eigen::Vector2d::Zero();
  std::mt19937_64 effects_rng_;    // drift: its own stream, so the curvature draws keep theirs
  double v_ = 0.0, w_ = 0.0;       // actual speeds
  double v_cmd_ = 0.0, w_cmd_ = 0.0;
  double last_command_t_ = -1e300;
  bool was_stale_ = true;
  bool stop_ = false;
  bool out_of_medium_ = false;
  bool saturated_ = false;
  bool command_clamped_ = false;
  std::uint32_t trial_ = 0;
  double trial_radius_ = 0.0;
  double kappa_integral_ = 0.0;    // integral of kappa dl over the current trial
  std::vector<double> finished_radii_;
  std::deque<Sample> history_;     // tip poses along the last coil_offset of shaft
  // Encoder readback state.
  bool have_readback_ = false;
  double last_read_t_ = 0.0, last_read_depth_ = 0.0, last_read_angle_ = 0.0;
  UnitReadback last_readback_;
  NeedleTissueCounters counters_;
};

/// T(x, y, z in mm; roll, pitch, yaw in deg) = Translation(x, y, z / 1000 m) *
/// Rz(yaw) * Ry(pitch) * Rx(roll) — the convention of `entry_in_tracker` (bench) and
/// `registration` (magnetic_tracker). Throws std::invalid_argument unless 6 finite numbers.
Eigen::Isometry3d pose_from_xyz_rpy(const std::vector<double>& xyz_mm_rpy_deg);

}  // namespace pliant::hwsim
