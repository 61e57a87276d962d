#pragma once
// shape_controller: one manipulator's decentralised shape controller (seed 000 ch. III-IV).
// It reads its own arm's joints from the encoder frame (entries 2 index, 2 index + 1) and its
// own sigma_i from the planner's targets, and writes its arm's joint torques; it talks to no
// other controller. planner = optimisation: computed-torque PD to c(sigma_i) (+ Delta v when
// robust = on); planner = estimation: the ch. IV sigma^ estimator with J_S^+ from sigma_i.
// Either way G^ comes from its own arm's momentum observer (its encoders, its own torques).
// Safety: a stale (older than max_age) or early (stamped more than max_age ahead of this
// controller's clock), malformed or non-finite encoder frame, missing
// targets, or an engaged stop give zero torque with held = true, counted and logged.
// Library: shape_control.hpp. docs/dough.md.
#include <cmath>
#include <algorithm>
#include <memory>

#include "actuation/shape_controller/shape_control.hpp"
#include "models/planar_arm/rig_parameters.hpp"
#include "pliant/idl/dough_traits.hpp"
#include "pliant/runtime/component.hpp"
#include "pliant/runtime/errors.hpp"
#include "pliant/runtime/logger.hpp"

namespace pliant::shape_controller {

class ShapeControllerComponent : public runtime::Component {
 public:
  ShapeControllerComponent() {
    encoders_ = &declare_input<actuation::ArmEncoders>("encoders", "dough/encoders", "joint encoders (own arm's entries used)", "sensor");
    targets_ = &declare_input<planning::ContactTargets>("targets", "dough/contact_targets", "planner's sigma_i (own entry used)", "latched");
    torque_ = &declare_output<actuation::ArmTorqueCommand>("torque", "dough/torque", "this arm's joint torques", "command_stream");
    rig_.declare([this](auto&&... a) { return declare_parameter(std::forward<decltype(a)>(a)...); });
    index_ = declare_parameter("index", 0, "which arm this controller drives (0..arms-1)").min(0).max(71);
    kp_ = declare_parameter("kp", 500.0, "K_p (ch. III set 1)").range(1e-3, 1e7).unit("1/s^2");
    kd_ = declare_parameter("kd", 50.0, "K_d (ch. III set 1)").range(1e-3, 1e5).unit("1/s");
    node_mass_ = declare_parameter("node_mass", 0.006, "nominal mass of the held dough node").range(0.0, 10.0).unit("kg");
    max_torque_ = declare_parameter("max_torque", 5.0, "output saturation per joint").range(1e-3, 1e3).unit("N*m");
    robust_ = declare_parameter("robust", "off", "robust term Delta v (eq. 3.25)").choices({"on", "off"});
    lambda_ = declare_parameter("lambda", RobustOptions{}.lambda, "saturation width lambda of eq. 3.25").range(1e-15, 1e3);
    q_s_ = declare_parameter("q_s", std::vector<double>{1.0, 1e-4}, "Q_s = diag(q_e I, q_v I) of eq. 3.24").range(1e-12, 1e6);
    delta1_ = declare_parameter("delta1", RobustOptions{}.delta1, "delta1 of eq. 3.27").range(0.0, 1e6).unit("1/s^2");
    delta2_ = declare_parameter("delta2", RobustOptions{}.delta2, "delta2 of eq. 3.27 (< 1)").range(0.0, 0.999);
    delta3_ = declare_parameter("delta3", RobustOptions{}.delta3, "delta3 of eq. 3.27").range(0.0, 1e6).unit("m/s^2");
    planner_ = declare_parameter("planner", "optimisation", "optimisation (ch. III, fixed sigma_i) or estimation (ch. IV, sigma^)")
                   .choices({"optimisation", "estimation"});
    anchor_ = declare_parameter("anchor", ControllerOptions{}.anchor,
                                "planner = estimation: null-space spring on sigma^ - sigma_i (0: none; docs/dough.md)")
                  .range(0.0, 1e6)
                  .unit("1/s^2");
    g_observer_ = declare_parameter("g_observer", ControllerOptions{}.g_observer,
                                    "bandwidth of the G^ observer (the dough's force from the own arm's encoders and torques; 0: G^ = 0)")
                      .range(0.0, 50.0)
                      .unit("1/s");
    target_ = declare_parameter("target", "ellipse", "planner = estimation: the target curve").choices({"ellipse", "diamond", "file"});
    semi_axes_ = declare_parameter("semi_axes", std::vector<double>{0.05, 0.032}, "ellipse semi-axes").range(1e-3, 1.0).unit("m");
    diamond_ = declare_parameter("diamond_a", 0.05, "diamond vertex distance").range(1e-3, 1.0).unit("m");
    file_ = declare_path_parameter("target_file", "", "target = file: the contour file");
    max_age_ = declare_parameter("max_age", 0.05, "encoder frames older than this are stale: zero torque").range(1e-3, 10.0).unit("s");
    add_on_sample("encoders", *encoders_, [this](const actuation::ArmEncoders& e) { on_encoders(e); });
    add_periodic("watchdog", 20.0, [this] { watchdog(); });
  }

 private:
  void on_configure() override {
    PLIANT_THROW_UNLESS(*index_ < *rig_.arms, runtime::ConfigureError, "index {} but the rig has {} arms", *index_, *rig_.arms);
    ControllerOptions o;
    o.kp = *kp_;
    o.kd = *kd_;
    o.node_mass = *node_mass_;
    o.max_torque = *max_torque_;
    o.anchor = *anchor_;
    o.g_observer = *g_observer_;
    o.robust.enabled = *robust_ == "on";
    o.robust.lambda = *lambda_;
    o.robust.q_s = Eigen::Vector2d((*q_s_)[0], (*q_s_)[1]);
    o.robust.delta1 = *delta1_;
    o.robust.delta2 = *delta2_;
    o.robust.delta3 = *delta3_;
    std::string why;
    PLIANT_THROW_UNLESS(o.IsValid(&why), runtime::ConfigureError, "{}", why);
    ctl_ = std::make_unique<ContactController>(rig_.arm(static_cast<int>(*index_)), o);
    if (*planner_ == "estimation") {
      try {
        curve_ = std::make_unique<contact_planner::TargetCurve>(
            contact_planner::TargetCurve::Named(*target_, (*semi_axes_)[0], (*semi_axes_)[1], *diamond_, *file_));
      } catch (const std::exception& e) {
        throw runtime::ConfigureError(fmt::format("target curve refused: {}", e.what()));
      }
    }
    log().info("arm {}: Kp {} Kd {}, robust {}, planner {}, G^ observer {} 1/s", *index_, o.kp, o.kd, *robust_, *planner_, o.g_observer);
  }

  void on_finalize() override {
    log().info("finalized: {} commands, {} held (stale {}, ahead of the clock {}, invalid {}, no targets {}, stop {}), {} "
               "saturated",
               commands_, held_, stale_, ahead_, invalid_, waiting_, stopped_, saturated_);
  }

  void write(const Eigen::Vector2d& tau, bool held, const ControlOutput* out) {
    actuation::ArmTorqueCommand c;
    c.header(make_header("object"));
    c.arm(static_cast<std::int32_t>(*index_));
    c.shoulder(tau[0]);
    c.elbow(tau[1]);
    c.held(held);
    c.error_x(out ? out->e.x() : std::nan(""));
    c.error_y(out ? out->e.y() : std::nan(""));
    c.sigma(curve_ ? ctl_->sigma_hat() : sigma_);
    torque_->write(c);
    ++commands_;
  }

  void hold(std::uint64_t* counter, const char* why) {
    ++*counter;
    ++held_;
    if (ctl_) ctl_->reset_observer();  // it did not command this interval: G^ restarts
    if (runtime::worth_logging(*counter)) log().warn("arm {}: zero torque: {} ({} times)", *index_, why, *counter);
    write(Eigen::Vector2d::Zero(), true, nullptr);
  }

  void watchdog() {
    if (encoders_->has_sample() && encoders_->stale(*max_age_) && !holding_stale_) {
      holding_stale_ = true;
      hold(&stale_, "encoder frames are stale");
    }
  }

  void on_encoders(const actuation::ArmEncoders& e) {
    holding_stale_ = false;
    if (stop_engaged()) return hold(&stopped_, "stop engaged");
    const std::size_t i = static_cast<std::size_t>(*index_);
    if (e.positions().size() != 2 * static_cast<std::size_t>(*rig_.arms) || e.velocities().size() != e.positions().size())
      return hold(&invalid_, "malformed encoder frame");
    const Eigen::Vector2d q(e.positions()[2 * i], e.positions()[2 * i + 1]);
    const Eigen::Vector2d qd(e.velocities()[2 * i], e.velocities()[2 * i + 1]);
    if (!q.allFinite() || !qd.allFinite()) return hold(&invalid_, "non-finite encoder values");
    const double age = now_s() - 1e-9 * static_cast<double>(e.header().stamp_ns());
    if (age > *max_age_) return hold(&stale_, "encoder frame too old");
    // A frame from this controller's future: its clock has not joined the run's yet (a process
    // respawned into a lockstep run holds sim time 0 until its first grant), so the time since
    // the last command, the observer's step and the command's stamp would all be wrong.
    if (age < -*max_age_) return hold(&ahead_, "encoder frame stamped ahead of this controller's clock");
    if (!targets_->has_sample()) return hold(&waiting_, "no contact targets yet");
    const auto& t = targets_->latest();
    if (t.sigma().size() <= i || t.points().size() <= i) return hold(&invalid_, "the targets have no entry for this arm");
    sigma_ = t.sigma()[i];
    ControlOutput out;
    if (curve_ && !estimating_) {
      ctl_->start_estimation(curve_.get(), sigma_);
      estimating_ = true;
      last_t_ = now_s();
    }
    const double dt = std::clamp(now_s() - last_t_, 0.0, 0.1);
    last_t_ = now_s();
    if (curve_) out = ctl_->compute_estimated(q, qd, dt);
    else out = ctl_->compute(q, qd, Eigen::Vector2d(t.points()[i].x(), t.points()[i].y()), dt);
    if (out.saturated && runtime::worth_logging(++saturated_)) log().warn("arm {}: torque saturated ({} times)", *index_, saturated_);
    write(out.tau, false, &out);
  }

  runtime::InputPort<actuation::ArmEncoders>* encoders_;
  runtime::InputPort<planning::ContactTargets>* targets_;
  runtime::OutputPort<actuation::ArmTorqueCommand>* torque_;
  dough::RigParameters rig_;
  runtime::Param<std::int64_t> index_;
  runtime::Param<double> kp_, kd_, node_mass_, max_torque_, lambda_, delta1_, delta2_, delta3_, diamond_, max_age_, anchor_, g_observer_;
  runtime::Param<std::vector<double>> q_s_, semi_axes_;
  runtime::Param<std::string> robust_, planner_, target_, file_;
  std::unique_ptr<ContactController> ctl_;
  std::unique_ptr<contact_planner::TargetCurve> curve_;
  bool estimating_ = false, holding_stale_ = false;
  double sigma_ = 0.0, last_t_ = 0.0;
  std::uint64_t commands_ = 0, held_ = 0, stale_ = 0, ahead_ = 0, invalid_ = 0, waiting_ = 0, stopped_ = 0, saturated_ = 0;
};

/// The component as the executable and the container construct it.
std::unique_ptr<runtime::Component> make_shape_controller();

}  // namespace pliant::shape_controller
