// shape_servo: dual-arm cable shape servo, delta_r = lambda L_hat^+ (s* - s) with norm
// saturation (eqs. 4.12-4.13), one decision per rest of the grippers (servo_law.hpp), the
// increment executed as saturated velocity commands (MotionExecutor). It also commands the
// initialisation motions of the interaction matrix (phase INITIALISING). Wiring contract:
// docs/dlo_shape_servo.md; choices: README.md.
//
// Every 1/rate s (deployment clock), and right when a features sample arrives
// (command_on_features: a frame's effect — a hold on a rejected frame, a decision at rest —
// does not wait up to 1/rate for the next tick), a DualGripperCommand goes out:
//   - CONVERGED / FAILED (latched)                     -> zero;
//   - stop engaged on pliant/stop                      -> zero, HOLDING (motion cancelled);
//   - gripper state or features stale (max_age), or the latest features come from a
//     rejected frame (contour_ok false)                -> zero, HOLDING (motion cancelled);
//   - moving                                           -> MotionExecutor velocity (saturated);
//   - at rest: once settle has passed since the stop, the latest features are at least that
//     recent and (when the features are valid) the interaction matrix has processed a rest
//     sample that recent with the same model version (or rest_timeout expired), one
//     ShapeServo::step decides the next motion, CONVERGED or FAILED.
// A ShapeServoStatus goes out with every decision, every phase change and at status_rate.
#include <cmath>
#include <limits>
#include <memory>
#include <string>

#include "actuation/shape_servo/servo_law.hpp"
#include "estimation/shape_features/dlo_conversions.hpp"
#include "pliant/idl/pliant_idl_traits.hpp"
#include "pliant/runtime/main.hpp"

namespace pliant::actuation {

namespace {
ShapeServoPhase to_idl(dlo::ServoPhase p) {
  switch (p) {
    case dlo::ServoPhase::kWaiting: return SHAPE_SERVO_WAITING;
    case dlo::ServoPhase::kInitialising: return SHAPE_SERVO_INITIALISING;
    case dlo::ServoPhase::kServoing: return SHAPE_SERVO_SERVOING;
    case dlo::ServoPhase::kConverged: return SHAPE_SERVO_CONVERGED;
    case dlo::ServoPhase::kFailed: return SHAPE_SERVO_FAILED;
  }
  return SHAPE_SERVO_WAITING;
}
const char* phase_name(ShapeServoPhase p) {
  switch (p) {
    case SHAPE_SERVO_WAITING: return "WAITING";
    case SHAPE_SERVO_INITIALISING: return "INITIALISING";
    case SHAPE_SERVO_SERVOING: return "SERVOING";
    case SHAPE_SERVO_HOLDING: return "HOLDING";
    case SHAPE_SERVO_CONVERGED: return "CONVERGED";
    case SHAPE_SERVO_FAILED: return "FAILED";
  }
  return "?";
}
}  // namespace

class ShapeServoComponent : public runtime::Component {
 public:
  ShapeServoComponent() {
    const dlo::ShapeServoOptions d;
    const dlo::MotionOptions m;
    features_ = &declare_input<estimation::ShapeFeatures>("features", "dlo/features", "current shape features");
    target_ = &declare_input<estimation::ShapeFeatures>("target_features", "dlo/target_features",
                                                        "target shape features (same model)", "latched");
    matrix_ = &declare_input<estimation::InteractionMatrix>("matrix", "dlo/interaction_matrix", "estimated L_hat");
    state_ = &declare_input<DualGripperState>("gripper_state", "dlo/gripper_state", "gripper readback (poses)");
    command_ = &declare_output<DualGripperCommand>("command", "dlo/command", "gripper velocities (6 DOF)");
    status_ = &declare_output<ShapeServoStatus>("status", "dlo/servo_status", "phase, errors, iterations");

    gain_ = declare_parameter("gain", d.gain, "lambda of delta_r = lambda L^+ (s* - s)").range(1e-3, 2.0);
    r_max_ = declare_parameter("r_max", d.r_max, "max scaled increment norm per iteration (eq. 4.13)").range(1e-6, 10.0);
    length_scale_ = declare_parameter("length_scale", d.length_scale, "translation scale (the cable length)")
                        .range(1e-3, 100.0)
                        .unit("m");
    pinv_rcond_ = declare_parameter("pinv_rcond", d.pinv_rcond, "pseudo-inverse truncation sigma_j/sigma_1")
                      .range(1e-12, 0.5);
    termination_ = declare_parameter("termination", d.termination_px, "stop at average shape error <= this")
                       .range(1e-3, 1000.0)
                       .unit("px");
    max_iterations_ = declare_parameter("max_iterations", d.max_iterations, "servo iterations before FAILED")
                          .range(1, 100000);
    init_motions_ = declare_parameter("init_motions", d.init_motions, "random initialisation motions").range(0, 1000);
    max_init_motions_ = declare_parameter("max_init_motions", d.max_init_motions,
                                          "initialisation motions before FAILED if L_hat stays invalid")
                            .range(0, 10000);
    init_translation_ = declare_parameter("init_translation", d.init_translation_fraction,
                                          "initialisation: +- this fraction of length_scale per axis")
                            .range(0.0, 0.5);
    init_rotation_ = declare_parameter("init_rotation", d.init_rotation, "initialisation: +- this rotation")
                         .range(0.0, 1.0)
                         .unit("rad");
    max_distance_ = declare_parameter("max_gripper_distance", d.max_gripper_distance,
                                      "increments are shortened to keep the grippers this close (0: off)")
                        .range(0.0, 100.0)
                        .unit("m");
    stall_motion_ = declare_parameter("stall_motion", d.stall_motion,
                                      "scaled increment below which an excitation motion is made (0: off)")
                        .range(0.0, 1.0);
    excitation_ = declare_parameter("excitation_fraction", d.excitation_fraction,
                                    "excitation amplitude / initialisation amplitude")
                      .range(0.0, 1.0);
    seed_ = declare_parameter("seed", 1, "initialisation motions' random seed").range(0, 4294967295.0);
    max_lin_ = declare_parameter("max_linear_speed", m.max_linear_speed, "per-gripper |(vx, vy)| limit")
                   .range(1e-6, 10.0)
                   .unit("m/s");
    max_ang_ = declare_parameter("max_angular_speed", m.max_angular_speed, "per-gripper |vtheta| limit")
                   .range(1e-6, 100.0)
                   .unit("rad/s");
    time_constant_ = declare_parameter("time_constant", m.time_constant, "motion: v = error / time_constant")
                         .range(1e-3, 10.0)
                         .unit("s");
    done_fraction_ = declare_parameter("done_fraction", m.done_fraction,
                                       "motion done when the remaining error <= this fraction of the increment")
                         .range(0.0, 0.99);
    motion_timeout_ = declare_parameter("motion_timeout", m.timeout, "give up a motion after this long")
                          .range(0.01, 1000.0)
                          .unit("s");
    settle_ = declare_parameter("settle", 0.15, "rest: wait this long after a motion before deciding")
                  .range(0.0, 10.0)
                  .unit("s");
    rest_timeout_ = declare_parameter("rest_timeout", 2.0,
                                      "rest: decide without a fresh interaction matrix after this long")
                        .range(0.01, 100.0)
                        .unit("s");
    max_age_ = declare_parameter("max_age", 0.5, "features / gripper state older than this are stale: hold")
                   .range(1e-3, 60.0)
                   .unit("s");
    rate_ = declare_parameter("rate", 100.0, "command rate").range(1.0, 1000.0).unit("Hz");
    status_rate_ = declare_parameter("status_rate", 5.0, "status heartbeat rate").range(0.1, 1000.0).unit("Hz");
    command_on_features_ = declare_parameter("command_on_features", true,
                                             "also run the control step (and command) on each features sample");
    add_periodic("control", rate_, [this] { tick(); });
    add_on_sample("features", *features_, [this](const estimation::ShapeFeatures&) {
      if (*command_on_features_) tick();
    });
    add_periodic("status", status_rate_, [this] { publish_status(); });
  }

 private:
  enum class Mode { kIdle, kMoving, kRest };

  void on_configure() override {
    dlo::ShapeServoOptions o;
    o.gain = *gain_;
    o.r_max = *r_max_;
    o.length_scale = *length_scale_;
    o.pinv_rcond = *pinv_rcond_;
    o.termination_px = *termination_;
    o.max_iterations = static_cast<int>(*max_iterations_);
    o.init_motions = static_cast<int>(*init_motions_);
    o.max_init_motions = static_cast<int>(*max_init_motions_);
    o.init_translation_fraction = *init_translation_;
    o.init_rotation = *init_rotation_;
    o.max_gripper_distance = *max_distance_;
    o.stall_motion = *stall_motion_;
    o.excitation_fraction = *excitation_;
    o.seed = static_cast<std::uint32_t>(*seed_);
    std::string why;
    PLIANT_THROW_UNLESS(o.IsValid(&why), runtime::ConfigureError, "servo options: {}", why);
    dlo::MotionOptions mo;
    mo.max_linear_speed = *max_lin_;
    mo.max_angular_speed = *max_ang_;
    mo.time_constant = *time_constant_;
    mo.done_fraction = *done_fraction_;
    mo.timeout = *motion_timeout_;
    mo.length_scale = *length_scale_;
    PLIANT_THROW_UNLESS(mo.IsValid(&why), runtime::ConfigureError, "motion options: {}", why);
    servo_ = std::make_unique<dlo::ShapeServo>(o);
    motion_ = std::make_unique<dlo::MotionExecutor>(mo);
    log().info("gain {}, r_max {}, termination {} px, {} initialisation motions (+-{} L, +-{:.1f} deg), limits {} m/s "
               "{} rad/s",
               o.gain, o.r_max, o.termination_px, o.init_motions, o.init_translation_fraction,
               o.init_rotation * 180.0 / M_PI, mo.max_linear_speed, mo.max_angular_speed);
  }

  void on_deactivate() override { send(dlo::Pose6::Zero()); }

  void on_finalize() override {
    log().info("finalized: phase {}, {} iterations, {} initialisation motions, {} excitations, {} holds, {} rest "
               "timeouts, {} motion timeouts",
               phase_name(phase_), servo_->iterations(), servo_->initialisation_motions(), servo_->excitations(), holds_,
               rest_timeouts_, motion_timeouts_);
  }

  bool features_fresh() const {
    if (!features_->has_sample() || features_->stale(*max_age_)) return false;
    const auto stamp = features_->latest().header().stamp_ns();
    return stamp <= 0 || static_cast<double>(now_ns() - stamp) * 1e-9 <= *max_age_;
  }

  void tick() {
    if (phase_ == SHAPE_SERVO_CONVERGED || phase_ == SHAPE_SERVO_FAILED) {
      send(dlo::Pose6::Zero());
      return;
    }
    std::string hold_reason;
    if (stop_engaged()) hold_reason = "stop engaged";
    else if (!state_->has_sample() || state_->stale(*max_age_))
      hold_reason = fmt::format("gripper state missing or stale (> {} s)", *max_age_);
    else if (!features_fresh()) hold_reason = fmt::format("features missing or stale (> {} s)", *max_age_);
    else if (!features_->latest().contour_ok())
      hold_reason = features_->latest().reason();  // "contour rejected: <the extractor's reason>"
    if (!hold_reason.empty()) {
      hold(hold_reason);
      return;
    }
    const dlo::Pose6 pose = dlo::pose_from_msg(state_->latest());
    if (!pose.allFinite()) {
      hold("non-finite gripper pose");
      return;
    }
    if (holding_) {
      holding_ = false;
      log().info("hold released");
      if (mode_ != Mode::kIdle) {
        enter_rest();  // re-decide from the pose reached
        set_phase(servo_phase(), "hold released");
      } else {
        set_phase(SHAPE_SERVO_WAITING, "hold released");
      }
    }
    if (mode_ == Mode::kIdle) {
      if (!target_->has_sample() || !target_->latest().valid()) {
        if (!target_->has_sample() || !learned_pending()) {
          set_phase(SHAPE_SERVO_WAITING, "waiting for target features");
          send(dlo::Pose6::Zero());
          return;
        }
      }
      servo_->reset(pose);
      start_ns_ = now_ns();
      enter_rest();
      set_phase(servo_phase(), "started");
    }
    if (mode_ == Mode::kMoving) {
      const dlo::Pose6 v = motion_->velocity(pose, now_s());
      if (motion_->saturated()) saturated_ = true;
      if (!motion_->active()) {
        if (motion_->timed_out()) {
          ++motion_timeouts_;
          log().warn("motion timed out after {} s (limits or the bench refused it): deciding from here",
                     *motion_timeout_);
        }
        send(dlo::Pose6::Zero());
        enter_rest();
        return;
      }
      send(v);
      return;
    }
    send(dlo::Pose6::Zero());
    decide_if_ready(pose);
  }

  /// Learned features not valid yet because the model is still being learned (not a bad frame).
  bool learned_pending() const {
    return features_->has_sample() && features_->latest().contour_ok() &&
           features_->latest().kind() == estimation::SHAPE_FEATURES_LEARNED && !features_->latest().valid();
  }

  ShapeServoPhase servo_phase() const { return to_idl(servo_->phase()); }

  void enter_rest() {
    mode_ = Mode::kRest;
    rest_since_ns_ = now_ns();
  }

  void decide_if_ready(const dlo::Pose6& pose) {
    const std::int64_t ready_ns = rest_since_ns_ + static_cast<std::int64_t>(*settle_ * 1e9);
    if (now_ns() < ready_ns) return;
    const auto& f = features_->latest();
    if (f.header().stamp_ns() < ready_ns) return;  // wait for a frame of the settled shape
    const bool timed_out = now_ns() > ready_ns + static_cast<std::int64_t>(*rest_timeout_ * 1e9);
    Eigen::VectorXd s, s_star;
    Eigen::MatrixXd L;
    if (f.valid()) {
      s = dlo::vector_from(f.values());
      const bool target_ok = target_->has_sample() && target_->latest().valid() &&
                             target_->latest().model_version() == f.model_version() &&
                             target_->latest().values().size() == f.values().size();
      const bool matrix_fresh = matrix_->has_sample() && matrix_->latest().header().stamp_ns() >= ready_ns &&
                                matrix_->latest().model_version() == f.model_version();
      if (!(target_ok && matrix_fresh) && !timed_out) return;
      if (!target_ok) {
        hold_decision("no target features for the current feature model");
        return;
      }
      s_star = dlo::vector_from(target_->latest().values());
      if (!matrix_fresh) {
        ++rest_timeouts_;
        log().warn("no interaction matrix for this rest after {} s: deciding with the last one", *rest_timeout_);
      }
      if (matrix_->has_sample() && matrix_->latest().model_version() == f.model_version()) {
        L = dlo::matrix_from_msg(matrix_->latest());
        if (L.rows() != s.size()) L.resize(0, 0);
      }
    } else if (servo_->phase() != dlo::ServoPhase::kInitialising || !learned_pending()) {
      if (!timed_out) return;
      hold_decision("features not valid: " + f.reason());
      return;
    }
    const double ase = f.shape_error_px();
    dlo::ServoStep st;
    try {
      st = servo_->step(pose, s, s_star, ase, L);
    } catch (const std::exception& e) {
      hold_decision(std::string("servo step refused: ") + e.what());
      return;
    }
    last_ase_ = ase;
    last_feature_error_ = st.feature_error;
    last_increment_ = st.increment;
    saturated_ = st.saturated;
    if (st.phase == dlo::ServoPhase::kConverged || st.phase == dlo::ServoPhase::kFailed) {
      set_phase(to_idl(st.phase), st.reason);
      if (st.phase == dlo::ServoPhase::kConverged)
        log().info("CONVERGED after {} iterations ({} initialisation motions) in {:.2f} s: {}", servo_->iterations(),
                   servo_->initialisation_motions(), static_cast<double>(now_ns() - start_ns_) * 1e-9, st.reason);
      else
        log().warn("FAILED: {}", st.reason);
      publish_status();
      return;
    }
    set_phase(to_idl(st.phase), st.reason.empty() ? reason_ : st.reason);
    if (!st.reason.empty() && st.phase == dlo::ServoPhase::kServoing) log().info("{}", st.reason);
    if (st.increment.isZero(0.0)) {
      // No motion possible now (e.g. L_hat not valid yet): try again at the next matrix/frame.
      rest_since_ns_ = now_ns() - static_cast<std::int64_t>(*settle_ * 1e9);
      publish_status();
      return;
    }
    motion_->start(pose, st.increment, now_s());
    mode_ = Mode::kMoving;
    publish_status();
  }

  void hold_decision(const std::string& why) {
    ++holds_;
    if (holds_ == 1 || holds_ % 20 == 0) log().warn("no decision at this rest ({}): {}", holds_, why);
    reason_ = why;
    rest_since_ns_ = now_ns();  // wait a settle period and try again
  }

  void hold(const std::string& why) {
    send(dlo::Pose6::Zero());
    if (mode_ == Mode::kMoving) motion_->cancel();
    if (mode_ != Mode::kIdle) mode_ = Mode::kRest;
    if (!holding_) {
      ++holds_;
      holding_ = true;
    }
    // The phase change is logged by set_phase; a new reason within a hold at most every 2 s.
    if (phase_ == SHAPE_SERVO_HOLDING && why != reason_ && now_s() - last_hold_log_s_ >= 2.0) {
      log().warn("holding: {}", why);
      last_hold_log_s_ = now_s();
    }
    set_phase(SHAPE_SERVO_HOLDING, why);
  }

  void set_phase(ShapeServoPhase p, const std::string& why) {
    if (p == phase_ && why == reason_) return;
    const bool changed = p != phase_;
    phase_ = p;
    reason_ = why;
    if (!changed) return;
    if (p == SHAPE_SERVO_HOLDING) log().warn("phase HOLDING: {}", why);
    else log().info("phase {}: {}", phase_name(p), why);
    publish_status();
  }

  void send(const dlo::Pose6& v) {
    DualGripperCommand cmd;
    cmd.header(make_header("bench"));
    dlo::fill_command(v, &cmd);
    command_->write(cmd);
  }

  void publish_status() {
    if (!status_->is_open()) return;
    ShapeServoStatus st;
    st.header(make_header("bench"));
    st.phase(phase_);
    st.shape_error_px(last_ase_);
    st.feature_error(last_feature_error_);
    st.iterations(static_cast<std::uint32_t>(servo_ ? servo_->iterations() : 0));
    st.initialisation_motions(static_cast<std::uint32_t>(servo_ ? servo_->initialisation_motions() : 0));
    st.saturated(saturated_);
    st.increment(dlo::to_std(last_increment_));
    st.reason(reason_);
    status_->write(st);
  }

  runtime::InputPort<estimation::ShapeFeatures>* features_;
  runtime::InputPort<estimation::ShapeFeatures>* target_;
  runtime::InputPort<estimation::InteractionMatrix>* matrix_;
  runtime::InputPort<DualGripperState>* state_;
  runtime::OutputPort<DualGripperCommand>* command_;
  runtime::OutputPort<ShapeServoStatus>* status_;
  runtime::Param<double> gain_, r_max_, length_scale_, pinv_rcond_, termination_, init_translation_, init_rotation_,
      max_distance_, stall_motion_, excitation_, max_lin_, max_ang_, time_constant_, done_fraction_, motion_timeout_,
      settle_, rest_timeout_, max_age_, rate_, status_rate_;
  runtime::Param<std::int64_t> max_iterations_, init_motions_, max_init_motions_, seed_;
  runtime::Param<bool> command_on_features_;

  std::unique_ptr<dlo::ShapeServo> servo_;
  std::unique_ptr<dlo::MotionExecutor> motion_;
  Mode mode_ = Mode::kIdle;
  ShapeServoPhase phase_ = SHAPE_SERVO_WAITING;
  std::string reason_;
  bool holding_ = false, saturated_ = false;
  std::int64_t rest_since_ns_ = 0, start_ns_ = 0;
  double last_ase_ = std::numeric_limits<double>::quiet_NaN(), last_feature_error_ = 0.0, last_hold_log_s_ = -1e9;
  dlo::Pose6 last_increment_ = dlo::Pose6::Zero();
  std::uint64_t holds_ = 0, rest_timeouts_ = 0, motion_timeouts_ = 0;
};

}  // namespace pliant::actuation

PLIANT_REGISTER_COMPONENT(pliant::actuation::ShapeServoComponent, "shape_servo",
                          "Dual-arm cable shape servo: delta_r = lambda L^+ (s* - s), saturated (eqs. 4.12-4.13)")
