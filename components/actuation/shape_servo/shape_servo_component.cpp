// shape_servo: dual-arm cable shape servo, delta_r = lambda L_hat^+ (s* - s) with norm
// saturation (eqs. 4.12-4.13), one decision per rest of the grippers (servo_law.hpp), the
// increment executed as saturated velocity commands (MotionExecutor). It also commands the
// initialisation motions of the interaction matrix (phase INITIALISING). Wiring contract:
// docs/dlo_shape_servo.md; choices: README.md.
//
// The orchestration (holds on stale or rejected inputs and on pliant/stop, waiting for a
// target, motions, rests, decisions) is the DDS-free dlo::ServoOrchestrator
// (servo_orchestrator.hpp); this file binds it to ports and parameters. A control step runs
// every 1/rate s (deployment clock) and, with command_on_features, right when a features
// sample arrives (a frame's effect — a hold on a rejected frame, a decision at rest — does not
// wait up to 1/rate for the next tick); each step writes one DualGripperCommand. A
// ShapeServoStatus goes out with every decision, every phase change and at status_rate.
#include <cmath>
#include <memory>
#include <string>

#include "actuation/shape_servo/servo_orchestrator.hpp"
#include "actuation/shape_servo/shape_servo_component.hpp"
#include "estimation/shape_features/dlo_conversions.hpp"
#include "pliant/idl/dlo_traits.hpp"
#include "pliant/idl/shape_servo_traits.hpp"
#include "pliant/idl/system_traits.hpp"

namespace pliant::actuation {

namespace {
ShapeServoPhase to_idl(dlo::OrchestratorPhase p) {
  switch (p) {
    case dlo::OrchestratorPhase::kWaiting: return SHAPE_SERVO_WAITING;
    case dlo::OrchestratorPhase::kInitialising: return SHAPE_SERVO_INITIALISING;
    case dlo::OrchestratorPhase::kServoing: return SHAPE_SERVO_SERVOING;
    case dlo::OrchestratorPhase::kHolding: return SHAPE_SERVO_HOLDING;
    case dlo::OrchestratorPhase::kConverged: return SHAPE_SERVO_CONVERGED;
    case dlo::OrchestratorPhase::kFailed: return SHAPE_SERVO_FAILED;
  }
  return SHAPE_SERVO_WAITING;
}
}  // namespace

class ShapeServoComponent : public runtime::Component, private dlo::OrchestratorSink {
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
    add_periodic("status", status_rate_, [this] { publish_status(orchestrator_->status()); });
  }

 private:
  void on_configure() override {
    dlo::OrchestratorOptions o;
    o.servo.gain = *gain_;
    o.servo.r_max = *r_max_;
    o.servo.length_scale = *length_scale_;
    o.servo.pinv_rcond = *pinv_rcond_;
    o.servo.termination_px = *termination_;
    o.servo.max_iterations = static_cast<int>(*max_iterations_);
    o.servo.init_motions = static_cast<int>(*init_motions_);
    o.servo.max_init_motions = static_cast<int>(*max_init_motions_);
    o.servo.init_translation_fraction = *init_translation_;
    o.servo.init_rotation = *init_rotation_;
    o.servo.max_gripper_distance = *max_distance_;
    o.servo.stall_motion = *stall_motion_;
    o.servo.excitation_fraction = *excitation_;
    o.servo.seed = static_cast<std::uint32_t>(*seed_);
    o.motion.max_linear_speed = *max_lin_;
    o.motion.max_angular_speed = *max_ang_;
    o.motion.time_constant = *time_constant_;
    o.motion.done_fraction = *done_fraction_;
    o.motion.timeout = *motion_timeout_;
    o.motion.length_scale = *length_scale_;
    o.settle = *settle_;
    o.rest_timeout = *rest_timeout_;
    o.max_age = *max_age_;
    std::string why;
    PLIANT_THROW_UNLESS(o.IsValid(&why), runtime::ConfigureError, "{}", why);
    orchestrator_ = std::make_unique<dlo::ServoOrchestrator>(o);
    seen_features_ = seen_target_ = seen_matrix_ = seen_state_ = 0;
    log().info("gain {}, r_max {}, termination {} px, {} initialisation motions (+-{} L, +-{:.1f} deg), limits {} m/s "
               "{} rad/s",
               o.servo.gain, o.servo.r_max, o.servo.termination_px, o.servo.init_motions,
               o.servo.init_translation_fraction, o.servo.init_rotation * 180.0 / M_PI, o.motion.max_linear_speed,
               o.motion.max_angular_speed);
  }

  void on_deactivate() override { send(dlo::Pose6::Zero()); }

  void on_finalize() override {
    if (!orchestrator_) return;  // never configured
    const auto& servo = orchestrator_->servo();
    log().info("finalized: phase {}, {} iterations, {} initialisation motions, {} excitations, {} holds, {} rest "
               "timeouts, {} motion timeouts",
               dlo::to_string(orchestrator_->phase()), servo.iterations(), servo.initialisation_motions(),
               servo.excitations(), orchestrator_->holds(), orchestrator_->rest_timeouts(),
               orchestrator_->motion_timeouts());
  }

  void tick() {
    forward_new_samples();
    orchestrator_->tick(now_ns(), stop_engaged(), *this);
  }

  /// Hands the orchestration each port's newest sample once (received() counts takes).
  void forward_new_samples() {
    if (features_->received() != seen_features_) {
      seen_features_ = features_->received();
      orchestrator_->observe_features(observation(features_->latest()), features_->latest_arrival_ns());
    }
    if (target_->received() != seen_target_) {
      seen_target_ = target_->received();
      orchestrator_->observe_target(observation(target_->latest()));
    }
    if (matrix_->received() != seen_matrix_) {
      seen_matrix_ = matrix_->received();
      const auto& m = matrix_->latest();
      dlo::MatrixObservation obs;
      obs.stamp_ns = m.header().stamp_ns();
      obs.model_version = m.model_version();
      obs.L = dlo::matrix_from_msg(m);
      orchestrator_->observe_matrix(obs);
    }
    if (state_->received() != seen_state_) {
      seen_state_ = state_->received();
      orchestrator_->observe_gripper_pose(dlo::pose_from_msg(state_->latest()), state_->latest_arrival_ns());
    }
  }

  static dlo::FeatureObservation observation(const estimation::ShapeFeatures& f) {
    dlo::FeatureObservation o;
    o.stamp_ns = f.header().stamp_ns();
    o.contour_ok = f.contour_ok();
    o.valid = f.valid();
    o.learned = f.kind() == estimation::SHAPE_FEATURES_LEARNED;
    o.model_version = f.model_version();
    o.values = dlo::vector_from(f.values());
    o.shape_error_px = f.shape_error_px();
    o.reason = f.reason();
    return o;
  }

  // dlo::OrchestratorSink
  void command(const dlo::Pose6& velocity) override { send(velocity); }
  void status(const dlo::OrchestratorStatus& status) override { publish_status(status); }
  void log(dlo::OrchestratorLog level, const std::string& message) override {
    if (level == dlo::OrchestratorLog::kWarn) log().warn("{}", message);
    else log().info("{}", message);
  }
  using runtime::Component::log;

  void send(const dlo::Pose6& v) {
    DualGripperCommand cmd;
    cmd.header(make_header("bench"));
    dlo::fill_command(v, &cmd);
    command_->write(cmd);
  }

  void publish_status(const dlo::OrchestratorStatus& s) {
    if (!status_->is_open()) return;
    ShapeServoStatus st;
    st.header(make_header("bench"));
    st.phase(to_idl(s.phase));
    st.shape_error_px(s.shape_error_px);
    st.feature_error(s.feature_error);
    st.iterations(static_cast<std::uint32_t>(s.iterations));
    st.initialisation_motions(static_cast<std::uint32_t>(s.initialisation_motions));
    st.saturated(s.saturated);
    st.increment(dlo::to_std(s.increment));
    st.reason(s.reason);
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

  std::unique_ptr<dlo::ServoOrchestrator> orchestrator_;
  std::uint64_t seen_features_ = 0, seen_target_ = 0, seen_matrix_ = 0, seen_state_ = 0;
};

std::unique_ptr<runtime::Component> make_shape_servo() { return std::make_unique<ShapeServoComponent>(); }

}  // namespace pliant::actuation
