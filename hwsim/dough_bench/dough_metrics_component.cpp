// dough_metrics: the dough bundle's scorer (reads truth/dough/shape; never a controller).
// After `duration` (sim time from activation) it publishes the task result:
//   rms_contact_error_mm  RMS over contacts of |true contact - c(sigma_i)| (Figs. 3.7/3.8)
//   area_error_m2         |area(boundary polygon) - area(target)| (Fig. 3.9)
//   dissimilarity_mm      RMS foot-point distance of the non-actuated boundary nodes to the
//                         target curve (eq. 4.41)
//   peak_force_N          largest contact force over arms and time (Figs. 3.10/3.11)
//   duration_s            sim time scored
//   held_commands         torque commands sent as zero-torque holds (stale / invalid inputs)
// and the first time the RMS error went below success_tolerance_mm (time_to_tolerance_s).
// docs/dough.md.
#include <cmath>
#include <limits>
#include <memory>

#include "planning/contact_planner/target_curve.hpp"
#include "pliant/idl/dough_traits.hpp"
#include "pliant/runtime/main.hpp"

namespace pliant::hwsim {

class DoughMetrics : public runtime::Component {
 public:
  DoughMetrics() {
    declare_role(runtime::Role::kScorer);
    truth_ = &declare_input<sensing::DoughShape>("truth_shape", "truth/dough/shape", "TRUTH: the dough's shape", "sensor");
    targets_ = &declare_input<planning::ContactTargets>("targets", "dough/contact_targets", "planner's c(sigma_i)", "latched");
    torque_ = &declare_input<actuation::ArmTorqueCommand>("torque", "dough/torque", "the controllers' commands (holds counted)");
    target_ = declare_parameter("target", "ellipse", "target curve (dissimilarity)").choices({"ellipse", "diamond", "file"});
    semi_axes_ = declare_parameter("semi_axes", std::vector<double>{0.05, 0.032}, "ellipse semi-axes").range(1e-3, 1.0).unit("m");
    diamond_ = declare_parameter("diamond_a", 0.05, "diamond vertex distance").range(1e-3, 1.0).unit("m");
    file_ = declare_path_parameter("target_file", "", "target = file: the contour file");
    duration_ = declare_parameter("duration", 200.0, "score after this long (sim time from activation)").range(0.1, 1e5).unit("s");
    tolerance_ = declare_parameter("success_tolerance_mm", 0.1, "success: final RMS contact error <= this").range(0.0, 1e3).unit("mm");
    add_on_sample("truth_shape", *truth_, [this](const sensing::DoughShape& s) { on_truth(s); });
    add_on_sample("torque", *torque_, [this](const actuation::ArmTorqueCommand& c) { held_ += c.held(); });
    add_periodic("evaluate", 10.0, [this] { evaluate(); });
  }

 private:
  void on_configure() override {
    try {
      curve_ = std::make_unique<contact_planner::TargetCurve>(
          contact_planner::TargetCurve::Named(*target_, (*semi_axes_)[0], (*semi_axes_)[1], *diamond_, *file_));
    } catch (const std::exception& e) {
      throw runtime::ConfigureError(fmt::format("target curve refused: {}", e.what()));
    }
  }
  void on_activate() override { activated_ = now_s(); }

  double rms_error(const sensing::DoughShape& s) const {
    const auto& t = targets_->latest();
    if (t.points().size() != s.contacts().size() || s.contacts().empty()) return std::numeric_limits<double>::quiet_NaN();
    double sum = 0.0;
    for (std::size_t i = 0; i < s.contacts().size(); ++i)
      sum += std::pow(s.contacts()[i].x() - t.points()[i].x(), 2) + std::pow(s.contacts()[i].y() - t.points()[i].y(), 2);
    return std::sqrt(sum / s.contacts().size());
  }

  void on_truth(const sensing::DoughShape& s) {
    if (done_) return;
    for (const auto& f : s.forces()) {
      const double n = std::hypot(f.x(), f.y());
      if (std::isfinite(n)) peak_force_ = std::max(peak_force_, n);
    }
    if (!targets_->has_sample()) return;
    const double e = rms_error(s);
    if (std::isfinite(e) && e * 1e3 <= *tolerance_ && reached_ < 0) reached_ = now_s() - activated_;
  }

  void evaluate() {
    if (done_ || now_s() - activated_ < *duration_) return;
    done_ = true;
    const double nan = std::numeric_limits<double>::quiet_NaN();
    if (!truth_->has_sample() || !targets_->has_sample()) {
      publish_result(false, {}, truth_->has_sample() ? "no contact targets received: cannot score" : "no truth received: cannot score");
      return;
    }
    const auto& s = truth_->latest();
    const double rms_mm = rms_error(s) * 1e3;
    const double area_err = std::abs(s.area() - curve_->area());
    double d2 = 0.0;
    int m = 0;
    for (const auto& b : s.boundary()) {
      bool contact = false;
      for (const auto& c : s.contacts()) contact |= std::hypot(b.x() - c.x(), b.y() - c.y()) < 1e-12;
      if (contact) continue;
      const auto fp = contact_planner::foot_point(*curve_, Eigen::Vector2d(b.x(), b.y()), 512);
      d2 += fp.distance * fp.distance;
      ++m;
    }
    const double dissim_mm = m ? std::sqrt(d2 / m) * 1e3 : nan;
    const double duration = now_s() - activated_;
    const bool success = rms_mm <= *tolerance_;
    std::vector<runtime::Figure> figures{{"rms_contact_error_mm", rms_mm, "mm"},
                                         {"area_error_m2", area_err, "m^2"},
                                         {"dissimilarity_mm", dissim_mm, "mm"},
                                         {"peak_force_N", peak_force_, "N"},
                                         {"duration_s", duration, "s"},
                                         {"time_to_tolerance_s", reached_ >= 0 ? reached_ : nan, "s"},
                                         {"held_commands", double(held_), "1"}};
    const std::string msg = fmt::format("{} contacts: RMS contact error {:.4f} mm ({} {:.3f} mm) after {:.1f} s, area error {:.3g} m^2, "
                                        "dissimilarity {:.3f} mm, peak force {:.2f} N, {} held commands",
                                        s.contacts().size(), rms_mm, success ? "<=" : ">", *tolerance_, duration, area_err,
                                        dissim_mm, peak_force_, held_);
    log().info("{}", msg);
    publish_result(success, figures, msg);
  }

  runtime::InputPort<sensing::DoughShape>* truth_;
  runtime::InputPort<planning::ContactTargets>* targets_;
  runtime::InputPort<actuation::ArmTorqueCommand>* torque_;
  runtime::Param<std::string> target_, file_;
  runtime::Param<std::vector<double>> semi_axes_;
  runtime::Param<double> diamond_, duration_, tolerance_;
  std::unique_ptr<contact_planner::TargetCurve> curve_;
  double activated_ = 0.0, peak_force_ = 0.0, reached_ = -1.0;
  bool done_ = false;
  std::uint64_t held_ = 0;
};

}  // namespace pliant::hwsim

PLIANT_REGISTER_COMPONENT(pliant::hwsim::DoughMetrics, "dough_metrics",
                          "Scores the dough shape-control task (contact RMS error, area, dissimilarity, forces) from truth")
