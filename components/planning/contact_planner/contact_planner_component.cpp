// contact_planner: the desired contact parameters sigma_i on the target curve (seed 000 ch. III,
// eqs. 3.7-3.9: foot points of the contacts at the start, every corner of the target taken by
// the contact that raises Pi least, unless corners = off), computed once from the first
// encoder frame (forward kinematics of the arms' specification) and published latched.
// A target curve that does not close or intersects itself fails the configure step with the
// reason. Library: target_curve.hpp. docs/dough.md.
#include <cmath>
#include <memory>

#include "models/planar_arm/rig_parameters.hpp"
#include "planning/contact_planner/target_curve.hpp"
#include "pliant/idl/dough_traits.hpp"
#include "pliant/runtime/main.hpp"

namespace pliant::contact_planner {

class ContactPlanner : public runtime::Component {
 public:
  ContactPlanner() {
    encoders_ = &declare_input<actuation::ArmEncoders>("encoders", "dough/encoders", "joint encoders of every arm (first frame)", "sensor");
    targets_ = &declare_output<planning::ContactTargets>("targets", "dough/contact_targets", "sigma_i and c(sigma_i)", "latched");
    rig_.declare([this](auto&&... a) { return declare_parameter(std::forward<decltype(a)>(a)...); });
    target_ = declare_parameter("target", "ellipse", "target curve").choices({"ellipse", "diamond", "file"});
    semi_axes_ = declare_parameter("semi_axes", std::vector<double>{0.05, 0.032}, "ellipse semi-axes a b (ch. III)").range(1e-3, 1.0).unit("m");
    diamond_ = declare_parameter("diamond_a", 0.05, "diamond vertex distance (ch. III: area 2 a^2 = 0.005 m^2)").range(1e-3, 1.0).unit("m");
    file_ = declare_path_parameter("target_file", "", "target = file: closed contour, 'x y' (m) per line, last point = first");
    samples_ = declare_parameter("samples", 1024, "global sampling of sigma before the Brent refinement").min(8).max(1000000);
    corners_ = declare_parameter("corners", "on", "every corner of the target gets a contact (off: the seed's foot points alone)")
                   .choices({"on", "off"});
    corner_angle_ = declare_parameter("corner_angle", PlanOptions{}.corner_angle, "a polygon vertex is a corner from this turn on")
                        .range(1e-3, M_PI)
                        .unit("rad");
    add_on_sample("encoders", *encoders_, [this](const actuation::ArmEncoders& e) { on_encoders(e); });
  }

 private:
  void on_configure() override {
    try {
      curve_ = std::make_unique<TargetCurve>(
          TargetCurve::Named(*target_, (*semi_axes_)[0], (*semi_axes_)[1], *diamond_, *file_));
    } catch (const std::exception& e) {
      throw runtime::ConfigureError(fmt::format("target curve refused: {}", e.what()));
    }
    for (int i = 0; i < *rig_.arms; ++i) arms_.push_back(rig_.arm(i));
    log().info("target: {}, area {:.6f} m^2; {} contacts; corners {} ({} of the target)", curve_->description(), curve_->area(),
               arms_.size(), *corners_, curve_->corners(*corner_angle_).size());
  }

  void on_encoders(const actuation::ArmEncoders& e) {
    if (done_) return;
    const std::size_t n = arms_.size();
    if (e.positions().size() != 2 * n) {
      if (runtime::worth_logging(++bad_)) log().warn("encoder frame with {} joints dropped: the rig has {} arms ({} so far)", e.positions().size(), n, bad_);
      return;
    }
    std::vector<Eigen::Vector2d> contacts;
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector2d q(e.positions()[2 * i], e.positions()[2 * i + 1]);
      if (!q.allFinite()) {
        if (runtime::worth_logging(++bad_)) log().warn("encoder frame with non-finite joints dropped ({} so far)", bad_);
        return;
      }
      contacts.push_back(planar_arm::forward(arms_[i], q));
    }
    PlanOptions po;
    po.samples = static_cast<int>(*samples_);
    po.corners = *corners_ == "on";
    po.corner_angle = *corner_angle_;
    const auto plan = plan_contacts(*curve_, contacts, po);
    planning::ContactTargets t;
    t.header(make_header("object"));
    double worst = 0.0;
    for (const auto& fp : plan) {
      t.sigma().push_back(fp.sigma);
      common::Vector2 v;
      v.x(fp.point.x());
      v.y(fp.point.y());
      t.points().push_back(v);
      t.distances().push_back(fp.distance);
      worst = std::max(worst, fp.distance);
    }
    t.target_area(curve_->area());
    targets_->write(t);
    done_ = true;
    log().info("planned {} contacts, initial contact errors up to {:.2f} mm", n, worst * 1e3);
  }

  runtime::InputPort<actuation::ArmEncoders>* encoders_;
  runtime::OutputPort<planning::ContactTargets>* targets_;
  dough::RigParameters rig_;
  runtime::Param<std::string> target_, file_, corners_;
  runtime::Param<std::vector<double>> semi_axes_;
  runtime::Param<double> diamond_, corner_angle_;
  runtime::Param<std::int64_t> samples_;
  std::unique_ptr<TargetCurve> curve_;
  std::vector<planar_arm::TwoLinkParams> arms_;
  bool done_ = false;
  std::uint64_t bad_ = 0;
};

}  // namespace pliant::contact_planner

PLIANT_REGISTER_COMPONENT(pliant::contact_planner::ContactPlanner, "contact_planner",
                          "Desired contact parameters on a target curve (foot points, ch. III), latched")
