// finger_contacts: plans optimal contact angles and forces for push-only fingers (seed 000
// ch. V, eqs. 5.3-5.6) from the planner's own (coarse, nominal) object model, for the
// requested target displacement goal - start, and publishes the plan (latched). Library:
// contact_optimizer.hpp, target_model.hpp. Wiring contract: docs/internal_point.md.
#include <cmath>
#include <memory>
#include <sstream>

#include "models/mass_spring/object.hpp"
#include "planning/finger_contacts/contact_optimizer.hpp"
#include "planning/finger_contacts/target_model.hpp"
#include "pliant/idl/soft_object_traits.hpp"
#include "pliant/runtime/main.hpp"

namespace pliant::finger_contacts {

namespace {
constexpr double kDeg = M_PI / 180.0;
}

class FingerContacts : public runtime::Component {
 public:
  FingerContacts() {
    plan_ = &declare_output<planning::FingerContactPlan>("plan", "soft_object/contact_plan",
                                                         "optimal contact angles and forces", "latched");
    start_ = declare_parameter("start", std::vector<double>{0.0, 0.0}, "target point now (object frame)").range(-1.0, 1.0).unit("m");
    goal_ = declare_parameter("goal", std::vector<double>{0.005, 0.005}, "where the target point must go").range(-1.0, 1.0).unit("m");
    shape_ = declare_parameter("shape", "circle", "model boundary").choices({"circle", "ellipse"});
    radius_ = declare_parameter("radius", 0.04, "circle radius (the drawing's)").range(0.005, 1.0).unit("m");
    semi_axes_ = declare_parameter("semi_axes", std::vector<double>{0.05, 0.032}, "ellipse semi-axes x y (the drawing's)").range(0.005, 1.0).unit("m");
    rings_ = declare_parameter("rings", "6 12 18", "model mesh: nodes per ring (coarser than the bench)");
    node_mass_ = declare_parameter("node_mass", 0.006, "model mass per node, nominal (ch. V; w is static: unused by the plan)").range(1e-6, 10.0).unit("kg");
    stiffness_ = declare_parameter("stiffness", 10.0, "model element k, nominal (ch. V material value)").range(1e-3, 1e6).unit("N/m");
    damping_ = declare_parameter("damping", 5.0, "model element c, nominal (ch. V; unused by the static plan)").range(0.0, 1e6).unit("N*s/m");
    ground_stiffness_ = declare_parameter("ground_stiffness", 0.1, "model per-node tie to the table, nominal (the support's design value; the bench scatters its own)").range(1e-6, 1e4).unit("N/m");
    fingers_ = declare_parameter("fingers", 3, "number of fingers").min(2).max(8);
    min_separation_ = declare_parameter("min_separation", 40.0, "smallest gap between neighbouring fingers").range(0.0, 180.0).unit("deg");
    max_separation_ = declare_parameter("max_separation", 175.0, "largest gap (< 180: force closure)").range(0.0, 180.0).unit("deg");
    theta_range_ = declare_parameter("theta_range", std::vector<double>{0.0, 360.0}, "allowed contact angles low high")
                       .range(-360.0, 720.0)
                       .unit("deg");
    grid_step_ = declare_parameter("grid_step", 2.0, "global grid step").range(0.05, 28.0).unit("deg");
    add_periodic("republish", 1.0, [this] { publish(); });
  }

 private:
  void on_configure() override {
    mass_spring::ObjectOptions m;
    m.shape = *shape_;
    m.radius = *radius_;
    m.semi_axes[0] = (*semi_axes_)[0];
    m.semi_axes[1] = (*semi_axes_)[1];
    std::istringstream in(*rings_);
    m.rings.clear();
    for (int v; in >> v;) m.rings.push_back(v);
    PLIANT_THROW_UNLESS(in.eof() && !m.rings.empty(), runtime::ConfigureError, "rings: expected node counts, got '{}'", *rings_);
    m.node_mass = *node_mass_;
    m.stiffness = *stiffness_;
    m.damping = *damping_;
    m.ground_stiffness = *ground_stiffness_;
    ContactOptions o;
    o.fingers = static_cast<int>(*fingers_);
    o.min_separation = *min_separation_ * kDeg;
    o.max_separation = *max_separation_ * kDeg;
    o.theta_low = (*theta_range_)[0] * kDeg;
    o.theta_high = (*theta_range_)[1] * kDeg;
    o.grid_step = *grid_step_ * kDeg;
    o.refine_tolerance = std::min(1e-7, 0.5 * o.grid_step);
    std::string why;
    PLIANT_THROW_UNLESS(o.IsValid(&why), runtime::ConfigureError, "contact options: {}", why);
    try {
      const mass_spring::Network model = mass_spring::make_object(m);
      const Eigen::Vector2d start((*start_)[0], (*start_)[1]), goal((*goal_)[0], (*goal_)[1]);
      const Eigen::Vector2d w = required_resultant(model, model.mesh().locate(start), goal - start);
      const mass_spring::Boundary b = mass_spring::make_boundary(m);
      result_ = optimise_contacts([&](double t) { return b.inner_normal(t); }, w, o);
    } catch (const std::exception& e) {
      throw runtime::ConfigureError(fmt::format("planning failed: {}", e.what()));
    }
    std::string angles;
    for (std::size_t i = 0; i < result_.angles.size(); ++i)
      angles += fmt::format(" {:.2f} deg ({:.4f} N)", result_.angles[i] / kDeg, result_.forces[i]);
    if (result_.feasible)
      log().info("w = ({:.4f}, {:.4f}) N: contacts{}; f'f = {:.3g} N^2 ({} inner solves)", result_.wrench.x(),
                 result_.wrench.y(), angles, result_.cost, result_.evaluations);
    else
      log().warn("w = ({:.4f}, {:.4f}) N: no admissible contact set reaches it", result_.wrench.x(), result_.wrench.y());
  }

  void on_activate() override { publish(); }

  void publish() {
    planning::FingerContactPlan p;
    p.header(make_header("object"));
    p.angles() = result_.angles;
    p.forces() = result_.forces;
    for (const auto& n : result_.normals) {
      common::Vector2 v;
      v.x(n.x());
      v.y(n.y());
      p.normals().push_back(v);
    }
    p.wrench().x(result_.wrench.x());
    p.wrench().y(result_.wrench.y());
    p.cost(result_.cost);
    p.feasible(result_.feasible);
    p.global(result_.global);
    plan_->write(p);
  }

  runtime::OutputPort<planning::FingerContactPlan>* plan_;
  runtime::Param<std::vector<double>> start_, goal_, semi_axes_, theta_range_;
  runtime::Param<std::string> shape_, rings_;
  runtime::Param<double> radius_, node_mass_, stiffness_, damping_, ground_stiffness_, min_separation_, max_separation_,
      grid_step_;
  runtime::Param<std::int64_t> fingers_;
  ContactPlan result_;
};

}  // namespace pliant::finger_contacts

PLIANT_REGISTER_COMPONENT(pliant::finger_contacts::FingerContacts, "finger_contacts",
                          "Optimal push-only finger contacts (min f'f, force closure) for a target displacement")
