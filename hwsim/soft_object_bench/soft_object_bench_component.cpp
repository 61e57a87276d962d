// soft_object_bench: table-supported soft object (mass-spring-damper truth at a fixed
// physics step on the deployment clock), n push-only fingers on its boundary, and an imaging
// sensor that sees an internal target point with noise. Clock master of the internal-point
// deployment. Wiring contract: docs/internal_point.md. Model: hwsim/soft_object_bench/README.md.
#include <cmath>
#include <deque>
#include <memory>
#include <sstream>

#include "hwsim/soft_object_bench/soft_object_sim.hpp"
#include "pliant/idl/soft_object_traits.hpp"
#include "pliant/runtime/main.hpp"

namespace pliant::hwsim {

namespace {
using runtime::worth_logging;
std::vector<int> parse_rings(const std::string& text) {
  std::istringstream in(text);
  std::vector<int> r;
  for (int v; in >> v;) r.push_back(v);
  if (!in.eof() || r.empty()) throw runtime::ConfigureError("rings: expected node counts like '8 16 24 32', got '" + text + "'");
  return r;
}
}  // namespace

class SoftObjectBench : public runtime::Component {
 public:
  SoftObjectBench() {
    declare_role(pliant::runtime::Role::kBench);
    command_ = &declare_input<actuation::FingerForceCommand>("command", "soft_object/finger_command",
                                                             "finger contact angles and push forces (>= 0)");
    finger_state_ = &declare_output<actuation::FingerState>("finger_state", "soft_object/finger_state",
                                                             "finger readback: angles, applied forces, contact velocities");
    observation_ = &declare_output<sensing::PointObservation>("observation", "soft_object/target",
                                                              "target point seen by the imaging sensor (noisy)", "sensor");
    truth_ = &declare_output<sensing::PointObservation>("truth_target", "truth/soft_object/target",
                                                        "TRUTH: exact target point position", "sensor");

    physics_rate_ = declare_parameter("physics_rate", 1000.0,
                                      "fixed physics step rate (deployment clock); the steps are taken up to now "
                                      "before each publication, so they cost the sim clock nothing")
                        .range(50.0, 20000.0)
                        .unit("Hz");
    state_rate_ = declare_parameter("state_rate", 200.0, "finger_state rate").range(1.0, 2000.0).unit("Hz");
    camera_rate_ = declare_parameter("camera_rate", 200.0, "target observation rate").range(1.0, 2000.0).unit("Hz");
    truth_rate_ = declare_parameter("truth_rate", 100.0, "truth_target rate").range(1.0, 2000.0).unit("Hz");
    shape_ = declare_parameter("shape", "circle", "object boundary").choices({"circle", "ellipse"});
    radius_ = declare_parameter("radius", 0.04, "circle radius").range(0.005, 1.0).unit("m");
    semi_axes_ = declare_parameter("semi_axes", std::vector<double>{0.05, 0.032}, "ellipse semi-axes x y")
                     .range(0.005, 1.0)
                     .unit("m");
    rings_ = declare_parameter("rings", "8 16 24 32", "nodes per mesh ring, inner to outer (the bench's fine mesh)");
    node_mass_ = declare_parameter("node_mass", 0.006, "mass per node (ch. V)").range(1e-6, 10.0).unit("kg");
    stiffness_ = declare_parameter("stiffness", 10.0, "element spring k (ch. V)").range(1e-3, 1e6).unit("N/m");
    damping_ = declare_parameter("damping", 5.0, "element damper c (ch. V)").range(0.0, 1e6).unit("N*s/m");
    ground_stiffness_ = declare_parameter("ground_stiffness", 0.1, "per-node elastic tie to the table")
                            .range(0.0, 1e4)
                            .unit("N/m");
    ground_damping_ = declare_parameter("ground_damping", 0.4, "per-node table drag").range(0.0, 1e4).unit("N*s/m");
    scatter_ = declare_parameter("parameter_scatter", 0.1, "relative SD of the per-element k and c (log-normal)")
                   .range(0.0, 0.9);
    ground_scatter_ = declare_parameter("ground_scatter", 0.3,
                                        "relative SD of each node's table tie and drag (log-normal): an uneven table "
                                        "contact the planner's nominal support does not know")
                          .range(0.0, 0.9);
    size_scatter_ = declare_parameter("size_scatter", 0.01,
                                      "relative SD of the specimen's semi-axes / radius (log-normal): the object is "
                                      "not its drawing, the chain knows the drawing")
                        .range(0.0, 0.2);
    target_ = declare_parameter("target", std::vector<double>{0.0, 0.0}, "reference position of the target point")
                  .range(-1.0, 1.0)
                  .unit("m");
    angles_ = declare_parameter("initial_angles", std::vector<double>{0.0, 120.0, 240.0},
                                "finger contact angles until the first command")
                  .unit("deg");
    max_force_ = declare_parameter("max_force", 10.0, "push limit per finger").range(1e-3, 1e3).unit("N");
    noise_sd_ = declare_parameter("noise_sd", 2e-5, "imaging noise SD per coordinate").range(0.0, 0.01).unit("m");
    seed_ = declare_parameter("seed", 1, "randomness: parameter scatter (seed), imaging noise (seed + 1)").min(0);
    latency_ = declare_parameter("actuation_latency", 0.005,
                                 "finger dead time: a command stamped t acts from t + this (late ones at once, counted)")
                   .range(0.0, 1.0)
                   .unit("s");
    command_timeout_ = declare_parameter("command_timeout", 0.25, "no command for this long: the fingers stop pushing")
                           .range(0.001, 60.0)
                           .unit("s");

    add_on_sample("command", *command_, [this](const actuation::FingerForceCommand& c) { on_command(c); });
    add_periodic("finger_state", state_rate_, [this] { publish_state(); });
    add_periodic("camera", camera_rate_, [this] { publish_observation(); });
    add_periodic("truth", truth_rate_, [this] { publish_truth(); });
  }

 private:
  void on_configure() override {
    SoftObjectSimOptions o;
    o.object.shape = *shape_;
    o.object.radius = *radius_;
    o.object.semi_axes[0] = (*semi_axes_)[0];
    o.object.semi_axes[1] = (*semi_axes_)[1];
    o.object.rings = parse_rings(*rings_);
    o.object.node_mass = *node_mass_;
    o.object.stiffness = *stiffness_;
    o.object.damping = *damping_;
    o.object.ground_stiffness = *ground_stiffness_;
    o.object.ground_damping = *ground_damping_;
    o.object.parameter_scatter = *scatter_;
    o.object.ground_scatter = *ground_scatter_;
    o.object.size_scatter = *size_scatter_;
    o.object.seed = static_cast<std::uint64_t>(*seed_);
    o.noise_seed = o.object.seed + 1;
    o.target = Eigen::Vector2d((*target_)[0], (*target_)[1]);
    o.finger_angles.clear();
    for (double a : *angles_) o.finger_angles.push_back(a * M_PI / 180.0);
    o.max_force = *max_force_;
    o.noise_sd = *noise_sd_;
    std::string why;
    PLIANT_THROW_UNLESS(o.IsValid(&why), runtime::ConfigureError, "{}", why);
    try {
      sim_ = std::make_unique<SoftObjectSim>(o);
    } catch (const std::invalid_argument& e) {
      throw runtime::ConfigureError(e.what());
    }
    physics_.configure(1.0 / *physics_rate_, 2000);
    log().info("object: {} nodes, {} elements, target at ({:.1f}, {:.1f}) mm, {} fingers", sim_->network().mesh().node_count(),
               sim_->network().mesh().element_count(), o.target.x() * 1e3, o.target.y() * 1e3, sim_->fingers());
  }

  void on_activate() override { physics_.reset(now_s()); }

  void on_finalize() override {
    if (!sim_) return;
    const auto& c = sim_->counters();
    log().info("finalized: {} commands ({} late), {} dropped, {} negative and {} non-finite forces zeroed, {} saturated, "
               "{} repositions, {} Newton failures, {} watchdog stops",
               commands_, late_, dropped_, c.negative_commands, c.non_finite_commands, c.saturated_commands, c.repositions,
               c.newton_failures, watchdog_stops_);
  }

  void on_stop(bool engaged, const std::string&) override {
    if (engaged && sim_) {
      queue_.clear();
      sim_->command(std::vector<double>(sim_->fingers(), 0.0));
    }
    log().warn("stop {}: the fingers {}", engaged ? "engaged" : "released", engaged ? "release (zero force)" : "follow commands");
  }

  void on_command(const actuation::FingerForceCommand& c) {
    if (!sim_) return;
    ++commands_;
    if (stop_engaged()) return;
    const auto& a = c.angles();
    const auto& f = c.forces();
    bool ok = !a.empty() && a.size() == f.size();
    for (double x : a) ok = ok && std::isfinite(x);
    if (!ok) {
      ++dropped_;
      if (worth_logging(dropped_))
        log().warn("malformed finger command dropped ({} angles, {} forces; {} so far)", a.size(), f.size(), dropped_);
      return;
    }
    // Acts at stamp + latency, in sim-time order (physics() applies it).
    const double at = static_cast<double>(c.header().stamp_ns()) * 1e-9 + *latency_;
    const double sim_time = physics_.time();
    if (at < sim_time) {
      ++late_;
      if (worth_logging(late_))
        log().warn("finger command arrived {:.1f} ms after it was due: applied at once ({} so far)", (sim_time - at) * 1e3,
                   late_);
    }
    queue_.push_back({std::max(at, sim_time), std::vector<double>(a.begin(), a.end()), std::vector<double>(f.begin(), f.end())});
    watchdog_ = false;
  }

  void apply(const std::vector<double>& a, const std::vector<double>& f) {
    const auto before = sim_->counters();
    sim_->set_finger_angles(a);
    if (sim_->counters().repositions != before.repositions) {
      std::string s;
      for (double x : a) s += fmt::format(" {:.2f}", x * 180.0 / M_PI);
      log().info("fingers placed at{} deg", s);
    }
    sim_->command(f);
    const auto& now = sim_->counters();
    if (now.negative_commands != before.negative_commands && worth_logging(now.negative_commands))
      log().warn("pulling forces requested: clamped to 0 (push-only; {} so far)", now.negative_commands);
    if (now.non_finite_commands != before.non_finite_commands && worth_logging(now.non_finite_commands))
      log().warn("non-finite forces treated as 0 ({} so far)", now.non_finite_commands);
    if (now.saturated_commands != before.saturated_commands && worth_logging(now.saturated_commands))
      log().warn("forces above max_force clamped ({} so far)", now.saturated_commands);
  }

  void physics() {
    const double now = now_s();
    if (!watchdog_ && command_->has_sample() && command_->stale(*command_timeout_)) {
      watchdog_ = true;
      ++watchdog_stops_;
      queue_.clear();
      sim_->command(std::vector<double>(sim_->fingers(), 0.0));
      log().warn("no finger command for {} s: fingers stop pushing (watchdog stop {})", *command_timeout_, watchdog_stops_);
    }
    // A command acts from the first step that starts at or after its time (stamp + latency).
    // In a lockstep deployment (internal_point.xml) the controller's command of instant t reaches this
    // bench within the grant of t, so process latency never becomes sim-time delay.
    const auto r = physics_.advance(now, [&](double t, double dt) {
      while (!queue_.empty() && queue_.front().at <= t + 1e-9 * dt) {
        if (!watchdog_) apply(queue_.front().angles, queue_.front().forces);
        queue_.pop_front();
      }
      sim_->step(dt);
    });
    if (r.skipped_s > 0) {
      ++skipped_;
      if (worth_logging(skipped_)) log().warn("physics fell behind by {:.3f} s: skipped ahead ({} times)", r.skipped_s, skipped_);
    }
    const auto& c = sim_->counters();
    if (c.newton_failures != reported_newton_ && worth_logging(c.newton_failures))
      log().warn("implicit step did not converge ({} steps so far)", c.newton_failures);
    reported_newton_ = c.newton_failures;
  }

  void publish_state() {
    physics();
    actuation::FingerState s;
    s.header(make_header("object"));
    s.angles() = sim_->finger_angles();
    s.forces() = sim_->applied_forces();
    s.velocities() = sim_->finger_velocities();
    for (const auto& p : sim_->finger_positions()) {
      common::Vector2 v;
      v.x(p.x());
      v.y(p.y());
      s.positions().push_back(v);
    }
    s.saturated(sim_->saturated());
    finger_state_->write(s);
  }

  void publish_point(runtime::OutputPort<sensing::PointObservation>* port, const Eigen::Vector2d& p, double sd) {
    sensing::PointObservation o;
    o.header(make_header("object"));
    o.position().x(p.x());
    o.position().y(p.y());
    o.noise_sd(sd);
    o.valid(p.allFinite());
    port->write(o);
  }
  void publish_observation() {
    physics();
    publish_point(observation_, sim_->target_observation(), *noise_sd_);
  }
  void publish_truth() {
    physics();
    publish_point(truth_, sim_->target_truth(), 0.0);
  }

  runtime::InputPort<actuation::FingerForceCommand>* command_;
  runtime::OutputPort<actuation::FingerState>* finger_state_;
  runtime::OutputPort<sensing::PointObservation>* observation_;
  runtime::OutputPort<sensing::PointObservation>* truth_;
  runtime::Param<double> physics_rate_, state_rate_, camera_rate_, truth_rate_, radius_, node_mass_, stiffness_,
      damping_, ground_stiffness_, ground_damping_, scatter_, ground_scatter_, size_scatter_, max_force_, noise_sd_, command_timeout_, latency_;
  runtime::Param<std::vector<double>> semi_axes_, target_, angles_;
  runtime::Param<std::string> shape_, rings_;
  runtime::Param<std::int64_t> seed_;

  std::unique_ptr<SoftObjectSim> sim_;
  runtime::FixedStepIntegrator physics_{1e-3, 2000};
  struct Pending {
    double at;
    std::vector<double> angles, forces;
  };
  std::deque<Pending> queue_;
  std::uint64_t late_ = 0;
  std::uint64_t commands_ = 0, dropped_ = 0, skipped_ = 0, watchdog_stops_ = 0, reported_newton_ = 0;
  bool watchdog_ = false;
};

}  // namespace pliant::hwsim

PLIANT_REGISTER_COMPONENT(pliant::hwsim::SoftObjectBench, "soft_object_bench",
                          "Table-supported soft object with push-only fingers and a noisy target-point camera (truth)")
