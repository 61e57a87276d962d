#include "actuation/shape_servo/servo_orchestrator.hpp"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

namespace pliant::dlo {

namespace {
OrchestratorPhase from_servo(ServoPhase p) {
  switch (p) {
    case ServoPhase::kWaiting: return OrchestratorPhase::kWaiting;
    case ServoPhase::kInitialising: return OrchestratorPhase::kInitialising;
    case ServoPhase::kServoing: return OrchestratorPhase::kServoing;
    case ServoPhase::kConverged: return OrchestratorPhase::kConverged;
    case ServoPhase::kFailed: return OrchestratorPhase::kFailed;
  }
  return OrchestratorPhase::kWaiting;
}
std::int64_t to_ns(double s) { return static_cast<std::int64_t>(s * 1e9); }
const OrchestratorOptions& checked(const OrchestratorOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw std::invalid_argument("OrchestratorOptions: " + why);
  return o;
}
}  // namespace

const char* to_string(OrchestratorPhase phase) {
  switch (phase) {
    case OrchestratorPhase::kWaiting: return "WAITING";
    case OrchestratorPhase::kInitialising: return "INITIALISING";
    case OrchestratorPhase::kServoing: return "SERVOING";
    case OrchestratorPhase::kHolding: return "HOLDING";
    case OrchestratorPhase::kConverged: return "CONVERGED";
    case OrchestratorPhase::kFailed: return "FAILED";
  }
  return "?";
}

bool OrchestratorOptions::IsValid(std::string* why) const {
  std::string w;
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!servo.IsValid(&w)) return fail("servo options: " + w);
  if (!motion.IsValid(&w)) return fail("motion options: " + w);
  if (!(settle >= 0.0 && std::isfinite(settle))) return fail("settle must be >= 0 s");
  if (!(rest_timeout > 0.0 && std::isfinite(rest_timeout))) return fail("rest_timeout must be > 0 s");
  if (!(max_age > 0.0 && std::isfinite(max_age))) return fail("max_age must be > 0 s");
  return true;
}

ServoOrchestrator::ServoOrchestrator(const OrchestratorOptions& options)
    : options_(checked(options)), servo_(options_.servo), motion_(options_.motion) {}

void ServoOrchestrator::observe_features(const FeatureObservation& features, std::int64_t arrival_ns) {
  features_ = features;
  features_arrival_ns_ = arrival_ns;
}
void ServoOrchestrator::observe_target(const FeatureObservation& target) { target_ = target; }
void ServoOrchestrator::observe_matrix(const MatrixObservation& matrix) { matrix_ = matrix; }
void ServoOrchestrator::observe_gripper_pose(const Pose6& pose, std::int64_t arrival_ns) {
  pose_ = pose;
  pose_arrival_ns_ = arrival_ns;
}

OrchestratorStatus ServoOrchestrator::status() const {
  OrchestratorStatus s;
  s.phase = phase_;
  s.shape_error_px = last_ase_;
  s.feature_error = last_feature_error_;
  s.iterations = servo_.iterations();
  s.initialisation_motions = servo_.initialisation_motions();
  s.saturated = saturated_;
  s.increment = last_increment_;
  s.reason = reason_;
  return s;
}

bool ServoOrchestrator::features_fresh(std::int64_t now_ns) const {
  if (!features_ || static_cast<double>(now_ns - features_arrival_ns_) * 1e-9 > options_.max_age) return false;
  const std::int64_t stamp = features_->stamp_ns;
  return stamp <= 0 || static_cast<double>(now_ns - stamp) * 1e-9 <= options_.max_age;
}

bool ServoOrchestrator::learned_pending() const {
  return features_ && features_->contour_ok && features_->learned && !features_->valid;
}

OrchestratorPhase ServoOrchestrator::servo_phase() const { return from_servo(servo_.phase()); }

void ServoOrchestrator::enter_rest(std::int64_t now_ns) {
  mode_ = Mode::kRest;
  rest_since_ns_ = now_ns;
}

void ServoOrchestrator::tick(std::int64_t now_ns, bool stop_engaged, OrchestratorSink& sink) {
  if (phase_ == OrchestratorPhase::kConverged || phase_ == OrchestratorPhase::kFailed) {
    sink.command(Pose6::Zero());
    return;
  }
  std::string hold_reason;
  if (stop_engaged) hold_reason = "stop engaged";
  else if (!pose_ || static_cast<double>(now_ns - pose_arrival_ns_) * 1e-9 > options_.max_age)
    hold_reason = fmt::format("gripper state missing or stale (> {} s)", options_.max_age);
  else if (!features_fresh(now_ns)) hold_reason = fmt::format("features missing or stale (> {} s)", options_.max_age);
  else if (!features_->contour_ok)
    hold_reason = features_->reason;  // "contour rejected: <the extractor's reason>"
  if (!hold_reason.empty()) {
    hold(hold_reason, now_ns, sink);
    return;
  }
  const Pose6 pose = *pose_;
  if (!pose.allFinite()) {
    hold("non-finite gripper pose", now_ns, sink);
    return;
  }
  if (holding_) {
    holding_ = false;
    sink.log(OrchestratorLog::kInfo, "hold released");
    if (mode_ != Mode::kIdle) {
      enter_rest(now_ns);  // re-decide from the pose reached
      set_phase(servo_phase(), "hold released", sink);
    } else {
      set_phase(OrchestratorPhase::kWaiting, "hold released", sink);
    }
  }
  if (mode_ == Mode::kIdle) {
    if ((!target_ || !target_->valid) && (!target_ || !learned_pending())) {
      set_phase(OrchestratorPhase::kWaiting, "waiting for target features", sink);
      sink.command(Pose6::Zero());
      return;
    }
    servo_.reset(pose);
    start_ns_ = now_ns;
    enter_rest(now_ns);
    set_phase(servo_phase(), "started", sink);
  }
  if (mode_ == Mode::kMoving) {
    const Pose6 v = motion_.velocity(pose, static_cast<double>(now_ns) * 1e-9);
    if (motion_.saturated()) saturated_ = true;
    if (!motion_.active()) {
      if (motion_.timed_out()) {
        ++motion_timeouts_;
        sink.log(OrchestratorLog::kWarn,
                 fmt::format("motion timed out after {} s (limits or the bench refused it): deciding from here",
                             options_.motion.timeout));
      }
      sink.command(Pose6::Zero());
      enter_rest(now_ns);
      return;
    }
    sink.command(v);
    return;
  }
  sink.command(Pose6::Zero());
  decide_if_ready(pose, now_ns, sink);
}

void ServoOrchestrator::decide_if_ready(const Pose6& pose, std::int64_t now_ns, OrchestratorSink& sink) {
  const std::int64_t ready_ns = rest_since_ns_ + to_ns(options_.settle);
  if (now_ns < ready_ns) return;
  const FeatureObservation& f = *features_;
  if (f.stamp_ns < ready_ns) return;  // wait for a frame of the settled shape
  const bool timed_out = now_ns > ready_ns + to_ns(options_.rest_timeout);
  Eigen::VectorXd s, s_star;
  Eigen::MatrixXd L;
  if (f.valid) {
    s = f.values;
    const bool target_ok = target_ && target_->valid && target_->model_version == f.model_version &&
                           target_->values.size() == f.values.size();
    const bool matrix_fresh = matrix_ && matrix_->stamp_ns >= ready_ns && matrix_->model_version == f.model_version;
    if (!(target_ok && matrix_fresh) && !timed_out) return;
    if (!target_ok) {
      hold_decision("no target features for the current feature model", now_ns, sink);
      return;
    }
    s_star = target_->values;
    if (!matrix_fresh) {
      ++rest_timeouts_;
      sink.log(OrchestratorLog::kWarn,
               fmt::format("no interaction matrix for this rest after {} s: deciding with the last one",
                           options_.rest_timeout));
    }
    if (matrix_ && matrix_->model_version == f.model_version) {
      L = matrix_->L;
      if (L.rows() != s.size()) L.resize(0, 0);
    }
  } else if (servo_.phase() != ServoPhase::kInitialising || !learned_pending()) {
    if (!timed_out) return;
    hold_decision("features not valid: " + f.reason, now_ns, sink);
    return;
  }
  const double ase = f.shape_error_px;
  ServoStep st;
  try {
    st = servo_.step(pose, s, s_star, ase, L);
  } catch (const std::exception& e) {
    hold_decision(std::string("servo step refused: ") + e.what(), now_ns, sink);
    return;
  }
  last_ase_ = ase;
  last_feature_error_ = st.feature_error;
  last_increment_ = st.increment;
  saturated_ = st.saturated;
  if (st.phase == ServoPhase::kConverged || st.phase == ServoPhase::kFailed) {
    set_phase(from_servo(st.phase), st.reason, sink);
    if (st.phase == ServoPhase::kConverged)
      sink.log(OrchestratorLog::kInfo,
               fmt::format("CONVERGED after {} iterations ({} initialisation motions) in {:.2f} s: {}",
                           servo_.iterations(), servo_.initialisation_motions(),
                           static_cast<double>(now_ns - start_ns_) * 1e-9, st.reason));
    else
      sink.log(OrchestratorLog::kWarn, "FAILED: " + st.reason);
    sink.status(status());
    return;
  }
  set_phase(from_servo(st.phase), st.reason.empty() ? reason_ : st.reason, sink);
  if (!st.reason.empty() && st.phase == ServoPhase::kServoing) sink.log(OrchestratorLog::kInfo, st.reason);
  if (st.increment.isZero(0.0)) {
    // No motion possible now (e.g. L_hat not valid yet): try again at the next matrix/frame.
    rest_since_ns_ = now_ns - to_ns(options_.settle);
    sink.status(status());
    return;
  }
  motion_.start(pose, st.increment, static_cast<double>(now_ns) * 1e-9);
  mode_ = Mode::kMoving;
  sink.status(status());
}

void ServoOrchestrator::hold_decision(const std::string& why, std::int64_t now_ns, OrchestratorSink& sink) {
  ++holds_;
  if (holds_ == 1 || holds_ % 20 == 0)
    sink.log(OrchestratorLog::kWarn, fmt::format("no decision at this rest ({}): {}", holds_, why));
  reason_ = why;
  rest_since_ns_ = now_ns;  // wait a settle period and try again
}

void ServoOrchestrator::hold(const std::string& why, std::int64_t now_ns, OrchestratorSink& sink) {
  sink.command(Pose6::Zero());
  if (mode_ == Mode::kMoving) motion_.cancel();
  if (mode_ != Mode::kIdle) mode_ = Mode::kRest;
  if (!holding_) {
    ++holds_;
    holding_ = true;
  }
  // The phase change is logged by set_phase; a new reason within a hold at most every 2 s.
  const double now_s = static_cast<double>(now_ns) * 1e-9;
  if (phase_ == OrchestratorPhase::kHolding && why != reason_ && now_s - last_hold_log_s_ >= 2.0) {
    sink.log(OrchestratorLog::kWarn, "holding: " + why);
    last_hold_log_s_ = now_s;
  }
  set_phase(OrchestratorPhase::kHolding, why, sink);
}

void ServoOrchestrator::set_phase(OrchestratorPhase phase, const std::string& why, OrchestratorSink& sink) {
  if (phase == phase_ && why == reason_) return;
  const bool changed = phase != phase_;
  phase_ = phase;
  reason_ = why;
  if (!changed) return;
  if (phase == OrchestratorPhase::kHolding) sink.log(OrchestratorLog::kWarn, "phase HOLDING: " + why);
  else sink.log(OrchestratorLog::kInfo, fmt::format("phase {}: {}", to_string(phase), why));
  sink.status(status());
}

}  // namespace pliant::dlo
