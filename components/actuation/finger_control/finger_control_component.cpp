// finger_control: per-finger PI on the projected target error (seed 000 ch. V, eqs.
// 5.9-5.12) with a passivity observer and (switchable) passivity controller per finger
// (eqs. 5.17-5.29). Follows a minimum-jerk straight line from `start` to `goal`; contacts
// are the planner's (contacts = optimal) or fixed_angles (contacts = fixed). Publishes the
// finger force commands, the observer bookkeeping and its reference. Safety: forces are
// clamped to [0, max_force]; a stale or invalid target observation or finger readback, and
// an engaged stop, release the fingers (zero force). Library: finger_pi.hpp, passivity.hpp.
// Wiring contract: docs/internal_point.md.
#include <cmath>
#include <memory>

#include "actuation/finger_control/finger_pi.hpp"
#include "models/mass_spring/boundary.hpp"
#include "pliant/idl/soft_object_traits.hpp"
#include "pliant/runtime/main.hpp"

namespace pliant::finger_control {

namespace {
constexpr double kDeg = M_PI / 180.0;
using runtime::worth_logging;
}  // namespace

class FingerControl : public runtime::Component {
 public:
  FingerControl() {
    observation_ = &declare_input<sensing::PointObservation>("observation", "soft_object/target",
                                                             "measured target point", "sensor");
    finger_state_ = &declare_input<actuation::FingerState>("finger_state", "soft_object/finger_state",
                                                           "finger readback (contact velocities along the normals)");
    plan_ = &declare_input<planning::FingerContactPlan>("plan", "soft_object/contact_plan", "contact plan", "latched");
    command_ = &declare_output<actuation::FingerForceCommand>("command", "soft_object/finger_command",
                                                              "finger contact angles and push forces");
    passivity_ = &declare_output<actuation::PassivityStatus>("passivity", "soft_object/passivity",
                                                             "observer energies, PC damping and forces per finger");
    reference_ = &declare_output<actuation::TargetReference>("reference", "soft_object/reference", "desired target point");

    rate_ = declare_parameter("rate", 200.0, "control rate (deployment clock)").range(1.0, 5000.0).unit("Hz");
    kp_ = declare_parameter("kp", 1000.0, "proportional gain K_P (ch. V)").range(0.0, 1e7).unit("N/m");
    ki_ = declare_parameter("ki", 1000.0, "integral gain K_I (ch. V)").range(0.0, 1e7).unit("N/(m*s)");
    max_force_ = declare_parameter("max_force", 10.0, "push limit per finger").range(1e-3, 1e3).unit("N");
    passivity_on_ = declare_parameter("passivity", "on", "passivity controller (the observer always runs)").choices({"on", "off"});
    energy_reserve_ = declare_parameter("energy_reserve", FingerPiOptions{}.energy_reserve,
                                        "the plant-side PC keeps every observer energy >= this (0: the chapter's form)")
                          .range(0.0, 1.0)
                          .unit("J");
    anti_windup_ = declare_parameter("anti_windup", "none",
                                     "integral while a push is clamped: none (the chapter's (5.12), bounded by "
                                     "max_force/ki) or conditional (no integration into the clamp)")
                       .choices({"none", "conditional"});
    contacts_ = declare_parameter("contacts", "optimal", "contact angles: the planner's (optimal) or fixed_angles")
                    .choices({"optimal", "fixed"});
    fixed_angles_ = declare_parameter("fixed_angles", std::vector<double>{0.0, 120.0, 240.0}, "contacts = fixed: angles")
                        .range(-360.0, 720.0)
                        .unit("deg");
    start_ = declare_parameter("start", std::vector<double>{0.0, 0.0}, "reference start point").range(-1.0, 1.0).unit("m");
    goal_ = declare_parameter("goal", std::vector<double>{0.005, 0.005}, "reference end point").range(-1.0, 1.0).unit("m");
    delay_ = declare_parameter("delay", 1.0, "reference starts moving this long after the control engages").range(0.0, 1e4).unit("s");
    duration_ = declare_parameter("duration", 8.0, "reference travel time").range(0.01, 1e4).unit("s");
    shape_ = declare_parameter("shape", "circle", "object boundary (for the contact normals)").choices({"circle", "ellipse"});
    radius_ = declare_parameter("radius", 0.04, "circle radius").range(0.005, 1.0).unit("m");
    semi_axes_ = declare_parameter("semi_axes", std::vector<double>{0.05, 0.032}, "ellipse semi-axes").range(0.005, 1.0).unit("m");
    // Dynamic: read at every control step (`pliant param set <name> max_age 0.2`).
    max_age_ = declare_parameter("max_age", 0.1, "inputs older than this are stale: release the fingers")
                   .range(1e-3, 10.0)
                   .unit("s")
                   .dynamic();

    add_periodic("control", rate_, [this] { control(); });
  }

 private:
  void on_configure() override {
    FingerPiOptions o;
    o.kp = *kp_;
    o.ki = *ki_;
    o.max_force = *max_force_;
    o.passivity_controller = *passivity_on_ == "on";
    o.energy_reserve = *energy_reserve_;
    o.anti_windup = *anti_windup_ == "conditional" ? AntiWindup::kConditional : AntiWindup::kNone;
    std::string why;
    PLIANT_THROW_UNLESS(o.IsValid(&why), runtime::ConfigureError, "{}", why);
    options_ = o;
    ref_.start = Eigen::Vector2d((*start_)[0], (*start_)[1]);
    ref_.goal = Eigen::Vector2d((*goal_)[0], (*goal_)[1]);
    ref_.duration = *duration_;
    boundary_ = *shape_ == "ellipse" ? mass_spring::Boundary::Ellipse((*semi_axes_)[0], (*semi_axes_)[1])
                                     : mass_spring::Boundary::Circle(*radius_);
    if (*contacts_ == "fixed") {
      std::vector<double> a;
      for (double d : *fixed_angles_) a.push_back(d * kDeg);
      set_contacts(a);
    }
    log().info("PI kp {} ki {}, passivity controller {} (energy reserve {:g} J), contacts {}", o.kp, o.ki,
               o.passivity_controller ? "on" : "off", o.energy_reserve, *contacts_);
  }

  void on_finalize() override {
    log().info("finalized: {} control steps, {} held (stale / invalid inputs), {} stopped, plant PC steps {}, "
               "trajectory PC steps {}",
               steps_, held_, stopped_, plant_pc_steps(), trajectory_pc_steps());
  }

  long plant_pc_steps() const {
    long n = 0;
    if (ctl_)
      for (const auto& o : ctl_->observers()) n += o.plant_activations();
    return n;
  }
  long trajectory_pc_steps() const {
    long n = 0;
    if (ctl_)
      for (const auto& o : ctl_->observers()) n += o.trajectory_activations();
    return n;
  }

  void set_contacts(const std::vector<double>& angles) {
    angles_ = angles;
    normals_.clear();
    for (double a : angles_) normals_.push_back(boundary_.inner_normal(a));
    ctl_ = std::make_unique<FingerPiController>(static_cast<int>(angles_.size()), options_);
    velocities_.assign(angles_.size(), 0.0);
    std::string s;
    for (double a : angles_) s += fmt::format(" {:.2f}", a / kDeg);
    log().info("contacts at{} deg", s);
  }

  void release(const std::string& why) {
    ++held_;
    if (worth_logging(held_)) log().warn("fingers released: {} ({} periods so far)", why, held_);
    if (angles_.empty()) return;
    actuation::FingerForceCommand c;
    c.header(make_header("object"));
    c.angles() = angles_;
    c.forces().assign(angles_.size(), 0.0);
    command_->write(c);
  }

  void control() {
    const double now = now_s();
    if (*contacts_ == "optimal" && plan_->has_sample()) {
      const auto& p = plan_->latest();
      if (!p.feasible()) {
        release("the contact plan is infeasible");
        return;
      }
      if (p.angles() != angles_) set_contacts(std::vector<double>(p.angles().begin(), p.angles().end()));
    }
    if (angles_.empty()) {
      if (worth_logging(++waiting_)) log().info("waiting for a contact plan");
      return;
    }
    if (stop_engaged()) {
      ++stopped_;
      release("stop engaged");
      return;
    }
    if (observation_->stale(*max_age_) || !observation_->latest().valid()) {
      release("target observation stale or invalid");
      return;
    }
    if (finger_state_->stale(*max_age_) || finger_state_->latest().velocities().size() != angles_.size()) {
      release("finger readback stale or for other fingers");
      return;
    }
    const auto& fs = finger_state_->latest();
    for (std::size_t i = 0; i < angles_.size(); ++i) velocities_[i] = fs.velocities()[i];
    const auto& o = observation_->latest().position();
    const Eigen::Vector2d p(o.x(), o.y());
    if (!p.allFinite()) {
      release("non-finite target observation");
      return;
    }
    if (!engaged_) {
      engaged_ = true;
      ref_.t0 = now + *delay_;
      last_ = now - 1.0 / *rate_;
      log().info("control engaged; the reference moves from t = {:.2f} s for {:.2f} s", ref_.t0, ref_.duration);
    }
    double dt = now - last_;
    if (!(dt > 0) || dt > 5.0 / *rate_) dt = 1.0 / *rate_;
    last_ = now;
    Eigen::Vector2d pd, vd;
    ref_.evaluate(now, &pd, &vd);
    const FingerPiOutput* out = nullptr;
    try {
      out = &ctl_->step(p, pd, vd, normals_, velocities_, dt);
    } catch (const std::invalid_argument& e) {
      release(e.what());
      return;
    }
    ++steps_;
    actuation::FingerForceCommand c;
    c.header(make_header("object"));
    c.angles() = angles_;
    c.forces() = out->forces;
    command_->write(c);

    actuation::PassivityStatus s;
    s.header(c.header());
    for (std::size_t i = 0; i < angles_.size(); ++i) {
      const auto& ob = ctl_->observers()[i];
      const auto& ps = out->passivity[i];
      s.energy().push_back(ob.energy());
      s.energy_t1().push_back(ob.energy_t1());
      s.energy_t2().push_back(ob.energy_t2());
      s.energy_p1().push_back(ob.energy_p1());
      s.energy_p2().push_back(ob.energy_p2());
      s.alpha_trajectory().push_back(ps.alpha_trajectory);
      s.alpha_plant().push_back(ps.alpha_plant);
      s.force_trajectory().push_back(ps.pc_force_trajectory);
      s.force_plant().push_back(ps.pc_force_plant);
    }
    s.controller_enabled(options_.passivity_controller);
    passivity_->write(s);

    actuation::TargetReference r;
    r.header(c.header());
    r.position().x(pd.x());
    r.position().y(pd.y());
    r.velocity().x(vd.x());
    r.velocity().y(vd.y());
    r.goal().x(ref_.goal.x());
    r.goal().y(ref_.goal.y());
    reference_->write(r);
  }

  runtime::InputPort<sensing::PointObservation>* observation_;
  runtime::InputPort<actuation::FingerState>* finger_state_;
  runtime::InputPort<planning::FingerContactPlan>* plan_;
  runtime::OutputPort<actuation::FingerForceCommand>* command_;
  runtime::OutputPort<actuation::PassivityStatus>* passivity_;
  runtime::OutputPort<actuation::TargetReference>* reference_;
  runtime::Param<double> rate_, kp_, ki_, max_force_, delay_, duration_, radius_, max_age_, energy_reserve_;
  runtime::Param<std::string> passivity_on_, anti_windup_, contacts_, shape_;
  runtime::Param<std::vector<double>> fixed_angles_, start_, goal_, semi_axes_;

  FingerPiOptions options_;
  LineReference ref_;
  mass_spring::Boundary boundary_ = mass_spring::Boundary::Circle(0.04);
  std::unique_ptr<FingerPiController> ctl_;
  std::vector<double> angles_, velocities_;
  std::vector<Eigen::Vector2d> normals_;
  bool engaged_ = false;
  double last_ = 0.0;
  std::uint64_t steps_ = 0, held_ = 0, stopped_ = 0, waiting_ = 0;
};

}  // namespace pliant::finger_control

PLIANT_REGISTER_COMPONENT(pliant::finger_control::FingerControl, "finger_control",
                          "Per-finger PI on the projected target error with passivity observer / controller")
