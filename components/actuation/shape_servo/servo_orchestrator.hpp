#pragma once
// The shape servo's orchestration (what the `shape_servo` component does at each control
// step), apart from DDS: when to hold, when to start, when a motion is done, when the grippers
// have rested long enough for ShapeServo::step to decide, and what goes out. Pure Eigen + fmt;
// the component feeds it the newest input samples and forwards what it emits to its ports.
//
// At each tick (every 1/rate s, and on each features sample with command_on_features) exactly
// one command goes out through Sink::command:
//   - CONVERGED / FAILED (latched)                        -> zero;
//   - stop engaged                                        -> zero, HOLDING (motion cancelled);
//   - gripper state missing or older than max_age (arrival, deployment clock); features
//     missing, older than max_age by arrival or by stamp; features from a rejected frame
//     (contour_ok false); non-finite gripper pose        -> zero, HOLDING (motion cancelled);
//   - no motion yet and no valid target (unless learned features are still being learned)
//                                                         -> zero, WAITING;
//   - moving                                              -> MotionExecutor velocity (saturated);
//   - at rest: once `settle` has passed since the rest began, the newest features are stamped
//     at least that late and (valid features) a target of the same model version and size and
//     an interaction matrix stamped that late with the same model version are there — or
//     `rest_timeout` has expired after the settle — one ShapeServo::step decides the next
//     motion, CONVERGED or FAILED. A refused decision (no target for the feature model,
//     invalid features, a step that throws on garbage such as non-finite values or mismatched
//     sizes) keeps the grippers at rest and waits another settle period; it is counted as a hold.
// When a hold clears the servo re-decides from the pose reached (a cancelled motion is still a
// valid pair: the interaction matrix uses measured poses). Sink::status goes out at every
// phase change and after every decision; Sink::log carries what the component logs.
//
// Thread-safety: plain values; one per thread (the component calls it under its lock).

#include "actuation/shape_servo/servo_law.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <limits>
#include <optional>
#include <string>

namespace pliant::dlo {

/// Phases as the status reports them: ServoPhase plus HOLDING (an input refuses motion now).
enum class OrchestratorPhase { kWaiting, kInitialising, kServoing, kHolding, kConverged, kFailed };
/// "WAITING", "INITIALISING", "SERVOING", "HOLDING", "CONVERGED", "FAILED".
const char* to_string(OrchestratorPhase phase);

struct OrchestratorOptions {
  ShapeServoOptions servo;
  MotionOptions motion;
  double settle = 0.15;       // s, >= 0: rest this long after a motion before deciding
  double rest_timeout = 2.0;  // s, > 0: after the settle, decide without a fresh matrix after this long
  double max_age = 0.5;       // s, > 0: older features / gripper state are stale (hold)
  /// Checks every field; *why names the first bad one ("servo options: ...", "motion options: ...").
  bool IsValid(std::string* why = nullptr) const;
};

/// A ShapeFeatures sample (target or current), as the orchestration reads it.
struct FeatureObservation {
  std::int64_t stamp_ns = 0;        // of the source frame, deployment clock; <= 0: unstamped
  bool contour_ok = false;          // false: the frame was rejected (reason says why)
  bool valid = false;               // false: no usable features (values empty)
  bool learned = false;             // learned features (the model may still be being learned)
  std::uint32_t model_version = 0;
  Eigen::VectorXd values;           // px, s
  double shape_error_px = 0.0;      // px, average contour distance to the target; NaN without target
  std::string reason;               // why contour_ok / valid is false
};

/// An InteractionMatrix sample.
struct MatrixObservation {
  std::int64_t stamp_ns = 0;        // of the newest rest features it processed
  std::uint32_t model_version = 0;
  Eigen::MatrixXd L;                // px/m, px/rad, rows x 6; empty when the estimate is not valid
};

/// What the status reports (the ShapeServoStatus fields besides the header).
struct OrchestratorStatus {
  OrchestratorPhase phase = OrchestratorPhase::kWaiting;
  double shape_error_px = 0.0;      // px, at the last decision (NaN before)
  double feature_error = 0.0;       // px, |s* - s| at the last decision
  int iterations = 0;
  int initialisation_motions = 0;
  bool saturated = false;
  Pose6 increment = Pose6::Zero();  // m, rad: the last decided increment
  std::string reason;
};

enum class OrchestratorLog { kInfo, kWarn };

/// Where the orchestration's outputs go, in the order it emits them.
class OrchestratorSink {
 public:
  virtual ~OrchestratorSink() = default;
  /// One velocity command (m/s, rad/s, [x1 y1 theta1 x2 y2 theta2]) per tick.
  virtual void command(const Pose6& velocity) = 0;
  virtual void status(const OrchestratorStatus& status) = 0;
  virtual void log(OrchestratorLog level, const std::string& message) = 0;
};

class ServoOrchestrator {
 public:
  /// Throws std::invalid_argument if !options.IsValid().
  explicit ServoOrchestrator(const OrchestratorOptions& options);

  // The newest input samples (the component forwards each as it is taken). arrival_ns: the
  // deployment-clock time it was taken, the basis of max_age.
  void observe_features(const FeatureObservation& features, std::int64_t arrival_ns);
  void observe_target(const FeatureObservation& target);
  void observe_matrix(const MatrixObservation& matrix);
  void observe_gripper_pose(const Pose6& pose, std::int64_t arrival_ns);

  /// One control step at now_ns (deployment clock): emits exactly one command, and the status
  /// and log lines the step causes.
  void tick(std::int64_t now_ns, bool stop_engaged, OrchestratorSink& sink);

  OrchestratorStatus status() const;
  OrchestratorPhase phase() const { return phase_; }
  const std::string& reason() const { return reason_; }
  bool moving() const { return mode_ == Mode::kMoving; }
  /// Holds: times an input forced HOLDING plus decisions refused at a rest.
  std::uint64_t holds() const { return holds_; }
  std::uint64_t rest_timeouts() const { return rest_timeouts_; }
  std::uint64_t motion_timeouts() const { return motion_timeouts_; }
  const ShapeServo& servo() const { return servo_; }

 private:
  enum class Mode { kIdle, kMoving, kRest };

  bool features_fresh(std::int64_t now_ns) const;
  bool learned_pending() const;
  OrchestratorPhase servo_phase() const;
  void enter_rest(std::int64_t now_ns);
  void decide_if_ready(const Pose6& pose, std::int64_t now_ns, OrchestratorSink& sink);
  void hold_decision(const std::string& why, std::int64_t now_ns, OrchestratorSink& sink);
  void hold(const std::string& why, std::int64_t now_ns, OrchestratorSink& sink);
  void set_phase(OrchestratorPhase phase, const std::string& why, OrchestratorSink& sink);

  OrchestratorOptions options_;
  ShapeServo servo_;
  MotionExecutor motion_;

  std::optional<FeatureObservation> features_, target_;
  std::optional<MatrixObservation> matrix_;
  std::optional<Pose6> pose_;
  std::int64_t features_arrival_ns_ = 0, pose_arrival_ns_ = 0;

  Mode mode_ = Mode::kIdle;
  OrchestratorPhase phase_ = OrchestratorPhase::kWaiting;
  std::string reason_;
  bool holding_ = false, saturated_ = false;
  std::int64_t rest_since_ns_ = 0, start_ns_ = 0;
  double last_ase_ = std::numeric_limits<double>::quiet_NaN(), last_feature_error_ = 0.0, last_hold_log_s_ = -1e9;
  Pose6 last_increment_ = Pose6::Zero();
  std::uint64_t holds_ = 0, rest_timeouts_ = 0, motion_timeouts_ = 0;
};

}  // namespace pliant::dlo
