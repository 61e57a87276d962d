// pose_servo: closes the loop on the pose the FEM estimator extracts from the mesh (seed 002
// eqs. 10-11). Every period: e = x_d - x_c (object frame), twist = Lambda e saturated, zero
// within 5 mm / 1 deg per axis, rotated into the arm's base frame, written on ee_cmd_vel (the
// arm resolves it with J^+). The target is `target` (latched PoseStamped, object frame) if one
// arrived, else the first pose received (the rest pose) displaced by `target_offset`.
// Safety: a stale (older than input_timeout) or non-finite pose, or an engaged stop, writes a
// zero twist (hold), logged on each change. With `wait_for_pose` nothing is written until the
// first pose arrives (the arm is someone else's until then: foam_pose_control.xml's scripted
// payload swing and grasp); from then on the rules above. The estimator's mesh state
// (`estimator`, optional) stops the servo while it says the estimate is non-physical
// (FemMeshState.healthy false: fem_deformation refused a step and holds its last good state),
// logged on the change, until a healthy state arrives. Optional (off by default): `lag_window`
// adds the motion the servo commanded that the force average behind the estimate cannot show yet
// (CommandHistory, a Smith predictor on the pose's stamp; `lag_window_samples` gives the window in the
// observer's own samples), `max_acceleration` rate-limits the
// twist, `settle_time` keeps a stop before the resume band applies (all three in ServoOptions /
// CommandHistory, pose_servo.hpp). Wiring contract:
// docs/blind_fem.md.
#include <cmath>
#include <cstdint>
#include <optional>

// The Eigen-using library header first (see curvature_fit_component.cpp).
#include "actuation/pose_servo/pose_servo.hpp"

#include "actuation/pose_servo/pose_servo_component.hpp"
#include "pliant/idl/blind_fem_traits.hpp"
#include "pliant/idl/common_traits.hpp"
#include "pliant/runtime/errors.hpp"

namespace pliant::pose_servo {

class PoseServoComponent : public runtime::Component {
 public:
  PoseServoComponent() {
    const ServoOptions d;
    pose_ = &declare_input<common::PoseStamped>("pose", "foam/pose", "controlled pose on the estimated mesh, object frame");
    target_ = &declare_input<common::PoseStamped>("target", "foam/target", "desired pose, object frame (optional)",
                                                 "latched");
    estimator_ = &declare_input<estimation::FemMeshState>(
        "estimator", "foam/mesh", "the estimator's mesh state (optional): healthy = false stops the servo", "sensor");
    out_ = &declare_output<common::TwistStamped>("ee_cmd_vel", "arm/ee_cmd_vel", "end-effector twist, base frame");
    gain_ = declare_parameter("gain", std::vector<double>(d.gain.data(), d.gain.data() + 6),
                              "diagonal gain on [x y z rx ry rz] (seed: 0.25 on position, 0 on orientation)")
                .unit("1/s");
    max_linear_ = declare_parameter("max_linear", 1.0, "linear speed limit per axis (seed 1.0)").range(1e-6, 10.0).unit("m/s");
    max_angular_ = declare_parameter("max_angular", 0.5, "angular speed limit per axis (seed 0.5)").range(1e-6, 10.0).unit("rad/s");
    stop_position_ = declare_parameter("stop_position", d.stop_position, "stop when every axis is within").range(0.0, 1.0).unit("m");
    resume_position_ = declare_parameter("resume_position", 0.0,
                                         "once stopped, servo again only when an axis error exceeds this (0: "
                                         "stop_position, no hysteresis)")
                           .range(0.0, 1.0)
                           .unit("m");
    stop_angle_ = declare_parameter("stop_angle", 1.0, "stop when every rotation axis is within").range(0.0, 180.0).unit("deg");
    target_offset_ = declare_parameter("target_offset", std::vector<double>{0.0, 0.0, 0.0},
                                       "target = first pose + this (object frame) unless a target sample arrives")
                         .unit("m");
    target_offset_mm_ = declare_parameter("target_offset_mm", std::vector<double>{},
                                          "the same in mm (3 values; replaces target_offset when given: the "
                                          "deployments' target:=\"dx dy dz\")")
                            .unit("mm");
    base_R_object_ = declare_parameter("base_R_object", std::vector<double>{1.0, 0.0, 0.0, 0.0},
                                       "object frame orientation in the base frame, quaternion w x y z");
    input_timeout_ = declare_parameter("input_timeout", 0.2, "a pose older than this is stale: hold").range(1e-3, 60.0).unit("s");
    wait_for_pose_ = declare_parameter("wait_for_pose", false,
                                       "write nothing before the first pose (another component commands the arm "
                                       "until the estimator runs)");
    rate_ = declare_parameter("rate", 100.0, "control rate (seed 100)").range(1.0, 1000.0).unit("Hz");
    lag_window_ = declare_parameter("lag_window", 0.0,
                                    "lag compensation: the estimate answers a force averaged over this window around "
                                    "its stamp (the force observer's moving average, window / 500 Hz); the servo "
                                    "adds the motion it commanded that the average cannot show yet (a Smith "
                                    "predictor, zero once it commanded nothing for a window: docs/blind_fem.md); "
                                    "0: off (the seed's servo)")
                      .range(0.0, 10.0)
                      .unit("s");
    lag_window_samples_ = declare_parameter("lag_window_samples", 0,
                                            "the same window in the force observer's samples (wire it to the arg "
                                            "that sets force_observer's window, so the two cannot disagree): "
                                            "lag_window = lag_window_samples / force_rate; 0: lag_window decides")
                              .range(0, 1000000);
    force_rate_ = declare_parameter("force_rate", 500.0, "rate of the force samples lag_window_samples counts (the "
                                                         "Net F/T stream)")
                      .range(1.0, 100000.0)
                      .unit("Hz");
    settle_time_ = declare_parameter("settle_time", 0.0,
                                     "once within tolerance, stay stopped this long before the resume band is "
                                     "checked (the estimate catches up with a stop over the force average's window; "
                                     "a resume decided on it before then chatters); 0: off")
                       .range(0.0, 60.0)
                       .unit("s");
    max_acceleration_ = declare_parameter("max_acceleration", 0.0,
                                          "linear acceleration limit per axis of the commanded twist (0: none)")
                            .range(0.0, 100.0)
                            .unit("m/s^2");
    add_periodic("control", rate_, [this] { tick(); });
  }

 private:
  void on_configure() override {
    options_.gain = Eigen::Map<const Vector6>(gain_->data());
    options_.max_linear.setConstant(*max_linear_);
    options_.max_angular.setConstant(*max_angular_);
    options_.stop_position = *stop_position_;
    options_.stop_angle = *stop_angle_ * M_PI / 180.0;
    options_.resume_position = *resume_position_;
    options_.max_linear_acceleration = *max_acceleration_;
    options_.settle_time = *settle_time_;
    PLIANT_THROW_UNLESS(*lag_window_ == 0.0 || *lag_window_samples_ == 0, runtime::ConfigureError,
                        "lag_window ({} s) and lag_window_samples ({}) both given: set one", *lag_window_,
                        *lag_window_samples_);
    const double lag_window = *lag_window_samples_ > 0 ? *lag_window_samples_ / *force_rate_ : *lag_window_;
    if (lag_window > 0.0) history_.emplace(lag_window, std::max(5.0, 2.0 * lag_window));
    try {
      options_.validate();
    } catch (const std::exception& e) {
      PLIANT_THROW_UNLESS(false, runtime::ConfigureError, "{}", e.what());
    }
    PLIANT_THROW_UNLESS(target_offset_->size() == 3, runtime::ConfigureError, "target_offset needs 3 values, got {}",
                        target_offset_->size());
    offset_ = Eigen::Vector3d((*target_offset_)[0], (*target_offset_)[1], (*target_offset_)[2]);
    if (!target_offset_mm_->empty()) {
      PLIANT_THROW_UNLESS(target_offset_mm_->size() == 3, runtime::ConfigureError,
                          "target_offset_mm needs 3 values, got {}", target_offset_mm_->size());
      offset_ = 1e-3 * Eigen::Vector3d((*target_offset_mm_)[0], (*target_offset_mm_)[1], (*target_offset_mm_)[2]);
    }
    const auto& q = *base_R_object_;
    base_ = Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
    PLIANT_THROW_UNLESS(std::abs(base_.norm() - 1.0) < 1e-6, runtime::ConfigureError,
                        "base_R_object must be a unit quaternion (norm {})", base_.norm());
  }

  static Eigen::Vector3d position(const common::Pose& p) {
    return {p.position().x(), p.position().y(), p.position().z()};
  }
  static Eigen::Quaterniond orientation(const common::Pose& p) {
    return {p.orientation().w(), p.orientation().x(), p.orientation().y(), p.orientation().z()};
  }

  void tick() {
    const bool fresh = pose_->has_sample() && !pose_->stale(*input_timeout_);
    Eigen::Vector3d cp = Eigen::Vector3d::Constant(NAN), tp = cp;
    Eigen::Quaterniond cq = Eigen::Quaterniond::Identity(), tq = cq;
    const double now = now_s();
    Eigen::Vector3d lead = Eigen::Vector3d::Zero();
    if (fresh) {
      cp = position(pose_->latest().pose());
      cq = orientation(pose_->latest().pose());
      if (!rest_ && cp.allFinite()) {
        rest_ = cp;
        rest_q_ = cq;
        log().info("rest pose ({:.4f}, {:.4f}, {:.4f}) m; target offset ({}, {}, {}) m", cp.x(), cp.y(), cp.z(),
                   offset_.x(), offset_.y(), offset_.z());
      }
      if (history_) {
        lead = history_->correction(now, 1e-9 * static_cast<double>(pose_->latest().header().stamp_ns()));
        cp += lead;
      }
    }
    if (*wait_for_pose_ && !rest_) return;
    if (target_->has_sample()) {
      tp = position(target_->latest().pose());
      tq = orientation(target_->latest().pose());
    } else if (rest_) {
      tp = *rest_ + offset_;
      tq = rest_q_;
    }
    const bool nonphysical = estimator_->has_sample() && !estimator_->latest().healthy();
    const bool stop = stop_engaged() || nonphysical;
    const ServoCommand want =
        servo_update(cp, cq, tp, tq, base_, fresh && !stop, options_, was_within_, now - within_since_);
    const ServoCommand c = limit_acceleration(want, last_twist_, 1.0 / *rate_, base_, options_);
    if (c.within_tolerance && !was_within_) within_since_ = now;
    was_within_ = c.within_tolerance;
    last_twist_ = c.twist_object;
    if (history_) history_->add(now, c.twist_object.head<3>());
    const char* state = nonphysical ? "estimate non-physical (fem_deformation holds its last good state)"
                        : stop      ? "stop engaged"
                                    : c.holding ? "pose stale or invalid" : c.within_tolerance ? "within tolerance" : "servoing";
    if (state != state_) {
      (c.holding ? log().warn("{}: zero twist", state)
                 : log().info("{} (error {:.4f} {:.4f} {:.4f} m, lag correction {:.4f} {:.4f} {:.4f} m)", state,
                              c.error(0), c.error(1), c.error(2), lead(0), lead(1), lead(2)));
      state_ = state;
    }
    common::TwistStamped t;
    t.header(make_header("base"));
    t.twist().linear().x(c.twist_base(0));
    t.twist().linear().y(c.twist_base(1));
    t.twist().linear().z(c.twist_base(2));
    t.twist().angular().x(c.twist_base(3));
    t.twist().angular().y(c.twist_base(4));
    t.twist().angular().z(c.twist_base(5));
    out_->write(t);
  }

  runtime::InputPort<common::PoseStamped>* pose_;
  runtime::InputPort<common::PoseStamped>* target_;
  runtime::InputPort<estimation::FemMeshState>* estimator_;
  runtime::OutputPort<common::TwistStamped>* out_;
  runtime::Param<std::vector<double>> gain_, target_offset_, target_offset_mm_, base_R_object_;
  Eigen::Vector3d offset_ = Eigen::Vector3d::Zero();
  runtime::Param<bool> wait_for_pose_;
  runtime::Param<std::int64_t> lag_window_samples_;
  runtime::Param<double> max_linear_, max_angular_, stop_position_, stop_angle_, input_timeout_, rate_, resume_position_,
      lag_window_, force_rate_, max_acceleration_, settle_time_;
  double within_since_ = 0.0;
  std::optional<CommandHistory> history_;
  Vector6 last_twist_ = Vector6::Zero();
  bool was_within_ = false;
  ServoOptions options_;
  Eigen::Quaterniond base_ = Eigen::Quaterniond::Identity(), rest_q_ = Eigen::Quaterniond::Identity();
  std::optional<Eigen::Vector3d> rest_;
  const char* state_ = "";
};

std::unique_ptr<runtime::Component> make_pose_servo() { return std::make_unique<PoseServoComponent>(); }

}  // namespace pliant::pose_servo
