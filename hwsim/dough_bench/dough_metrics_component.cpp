// dough_metrics: the dough bundle's scorer (reads truth/dough/shape; never a controller).
// After `duration` (sim time from activation) it publishes the task result:
//   rms_contact_error_mm  RMS over contacts of |true contact - c(sigma_i)| (Figs. 3.7/3.8)
//   area_error_m2         |area(boundary polygon) - area(target)| (Fig. 3.9)
//   dissimilarity_mm      RMS foot-point distance of the non-actuated boundary nodes to the
//                         target curve (eq. 4.41)
//   peak_force_N          largest contact force over arms and time (Figs. 3.10/3.11)
//   duration_s            sim time scored
//   held_commands         torque commands sent as zero-torque holds (stale / invalid inputs),
//                         as the bench's drives counted them (dough/drive_status)
//   dissimilarity_measured_mm   the shape observer's eq. 4.41 from its newest frame
//                         (dough/observed_dissimilarity; every contour sample, docs/dough.md),
//   image_dissimilarity_error_mm  measured - true at that frame's instant, the true one by the
//                         observer's definition (the true boundary polygon resampled like the
//                         contour: the vision error alone), image_area_error_m2
//                         measured - true area at that instant, observed_frames (NaN / 0
//                         without an observer)
//   shape_reference = initial (pick-and-place, set 2): shape_error_mm = RMS over the boundary
//                         nodes of their distance to the initial boundary after the best rigid
//                         alignment (the shape's distortion, transport and rotation removed), at
//                         the end, max_shape_error_mm its maximum over the run, grip_force_N the
//                         smallest of the fingers' mean inward normal forces at the end
// and the first time the RMS error went below success_tolerance_mm (time_to_tolerance_s).
// docs/dough.md.
#include <cmath>
#include <deque>
#include <limits>
#include <memory>

#include "hwsim/dough_bench/dough_sim.hpp"
#include "planning/contact_planner/target_curve.hpp"
#include "sensing/shape_observer/shape_observer.hpp"
#include "pliant/idl/common_traits.hpp"
#include "pliant/idl/dough_traits.hpp"
#include "pliant/runtime/main.hpp"

namespace pliant::hwsim {

class DoughMetrics : public runtime::Component {
 public:
  DoughMetrics() {
    declare_role(runtime::Role::kScorer);
    truth_ = &declare_input<sensing::DoughShape>("truth_shape", "truth/dough/shape", "TRUTH: the dough's shape", "sensor");
    targets_ = &declare_input<planning::ContactTargets>("targets", "dough/contact_targets", "planner's c(sigma_i)", "latched");
    drive_status_ = &declare_input<common::VectorStamped>("drive_status", "dough/drive_status",
                                                          "the bench's drives: [commands, held commands, timeouts, dropped]", "sensor");
    observed_ = &declare_input<common::VectorStamped>("observed", "dough/observed_dissimilarity",
                                                      "shape observer: [dissimilarity (m), area (m^2), ok]", "sensor");
    shape_reference_ = declare_parameter("shape_reference", "none", "initial: score the distortion from the initial shape (set 2)")
                           .choices({"none", "initial"});
    target_ = declare_parameter("target", "ellipse", "target curve (dissimilarity)").choices({"ellipse", "diamond", "file"});
    semi_axes_ = declare_parameter("semi_axes", std::vector<double>{0.05, 0.032}, "ellipse semi-axes").range(1e-3, 1.0).unit("m");
    diamond_ = declare_parameter("diamond_a", 0.05, "diamond vertex distance").range(1e-3, 1.0).unit("m");
    file_ = declare_path_parameter("target_file", "", "target = file: the contour file");
    duration_ = declare_parameter("duration", 200.0, "score after this long (sim time from activation)").range(0.1, 1e5).unit("s");
    tolerance_ = declare_parameter("success_tolerance_mm", 0.1, "success: final RMS contact error <= this").range(0.0, 1e3).unit("mm");
    add_on_sample("truth_shape", *truth_, [this](const sensing::DoughShape& s) { on_truth(s); });
    add_on_sample("observed", *observed_, [this](const common::VectorStamped& v) {
      if (v.data().size() >= 3 && v.data()[2] > 0.5 && std::isfinite(v.data()[0])) {
        ++observed_frames_;
        last_observed_ = v;
      }
    });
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

  // Zero-torque holds so far, from the drives' newest status (NaN before any).
  double held_commands() const {
    if (!drive_status_->has_sample() || drive_status_->latest().data().size() < 2) return std::numeric_limits<double>::quiet_NaN();
    return drive_status_->latest().data()[1];
  }

  double rms_error(const sensing::DoughShape& s) const {
    const auto& t = targets_->latest();
    if (t.points().size() != s.contacts().size() || s.contacts().empty()) return std::numeric_limits<double>::quiet_NaN();
    double sum = 0.0;
    for (std::size_t i = 0; i < s.contacts().size(); ++i)
      sum += std::pow(s.contacts()[i].x() - t.points()[i].x(), 2) + std::pow(s.contacts()[i].y() - t.points()[i].y(), 2);
    return std::sqrt(sum / s.contacts().size());
  }

  // Eq. 4.41 on the true shape: RMS foot-point distance of the non-actuated boundary nodes.
  double true_dissimilarity(const sensing::DoughShape& s) const {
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
    return m ? std::sqrt(d2 / m) : std::numeric_limits<double>::quiet_NaN();
  }

  // Set 2's shape error: distortion from the initial boundary (hwsim::shape_distortion).
  double shape_error(const sensing::DoughShape& s) const {
    auto pts = [](const sensing::DoughShape& d) {
      std::vector<Eigen::Vector2d> v;
      for (const auto& b : d.boundary()) v.emplace_back(b.x(), b.y());
      return v;
    };
    return shape_distortion(pts(initial_), pts(s));
  }

  void on_truth(const sensing::DoughShape& s) {
    if (done_) return;
    history_.push_back(s);
    if (history_.size() > 32) history_.pop_front();
    if (*shape_reference_ == "initial") {
      if (initial_.boundary().empty()) initial_ = s;
      const double e = shape_error(s);
      if (std::isfinite(e)) max_shape_error_ = std::max(max_shape_error_, e);
    }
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
    const double dissim_mm = true_dissimilarity(s) * 1e3;
    // The observer's newest frame against the truth at its instant (same stamps: camera and
    // truth timers share the clock; else the nearest truth sample).
    double dissim_meas_mm = nan, dissim_err_mm = nan, img_area_err = nan;
    if (observed_frames_ > 0) {
      const std::int64_t t = last_observed_.header().stamp_ns();
      const sensing::DoughShape* at = &history_.back();
      for (const auto& h : history_)
        if (std::llabs(h.header().stamp_ns() - t) < std::llabs(at->header().stamp_ns() - t)) at = &h;
      dissim_meas_mm = last_observed_.data()[0] * 1e3;
      std::vector<Eigen::Vector2d> poly;
      for (const auto& b : at->boundary()) poly.emplace_back(b.x(), b.y());
      dissim_err_mm = dissim_meas_mm - shape_observer::dissimilarity(*curve_, shape_observer::resample_closed(poly, 360)) * 1e3;
      img_area_err = last_observed_.data()[1] - at->area();
    }
    const double duration = now_s() - activated_;
    const bool success = rms_mm <= *tolerance_;
    std::vector<runtime::Figure> figures{{"rms_contact_error_mm", rms_mm, "mm"},
                                         {"area_error_m2", area_err, "m^2"},
                                         {"dissimilarity_mm", dissim_mm, "mm"},
                                         {"peak_force_N", peak_force_, "N"},
                                         {"duration_s", duration, "s"},
                                         {"time_to_tolerance_s", reached_ >= 0 ? reached_ : nan, "s"},
                                         {"held_commands", held_commands(), "1"},
                                         {"dissimilarity_measured_mm", dissim_meas_mm, "mm"},
                                         {"image_dissimilarity_error_mm", dissim_err_mm, "mm"},
                                         {"image_area_error_m2", img_area_err, "m^2"},
                                         {"observed_frames", double(observed_frames_), "1"}};
    std::string shape_msg;
    if (*shape_reference_ == "initial") {
      const double e = shape_error(s) * 1e3;
      // Grip: each finger's inward normal force (towards the contacts' centroid), the smallest.
      Eigen::Vector2d centre = Eigen::Vector2d::Zero();
      for (const auto& c : s.contacts()) centre += Eigen::Vector2d(c.x(), c.y());
      centre /= std::max<std::size_t>(1, s.contacts().size());
      double grip = std::numeric_limits<double>::infinity();
      for (std::size_t i = 0; i < s.contacts().size(); ++i) {
        const Eigen::Vector2d d = (centre - Eigen::Vector2d(s.contacts()[i].x(), s.contacts()[i].y())).normalized();
        grip = std::min(grip, d.dot(Eigen::Vector2d(s.forces()[i].x(), s.forces()[i].y())));
      }
      figures.push_back({"shape_error_mm", e, "mm"});
      figures.push_back({"max_shape_error_mm", max_shape_error_ * 1e3, "mm"});
      figures.push_back({"grip_force_N", grip, "N"});
      shape_msg = fmt::format(", shape error {:.4f} mm (max {:.4f} mm), smallest grip {:.3f} N", e, max_shape_error_ * 1e3, grip);
    }
    const std::string msg = fmt::format("{} contacts: RMS contact error {:.4f} mm ({} {:.3f} mm) after {:.1f} s, area error {:.3g} m^2, "
                                        "dissimilarity {:.3f} mm (image {:.3f} mm), peak force {:.2f} N, {} held commands{}",
                                        s.contacts().size(), rms_mm, success ? "<=" : ">", *tolerance_, duration, area_err,
                                        dissim_mm, dissim_meas_mm, peak_force_, held_commands(), shape_msg);
    log().info("{}", msg);
    publish_result(success, figures, msg);
  }

  runtime::InputPort<sensing::DoughShape>* truth_;
  runtime::InputPort<planning::ContactTargets>* targets_;
  runtime::InputPort<common::VectorStamped>* drive_status_;
  runtime::InputPort<common::VectorStamped>* observed_;
  runtime::Param<std::string> target_, file_, shape_reference_;
  std::deque<sensing::DoughShape> history_;
  sensing::DoughShape initial_;
  common::VectorStamped last_observed_;
  std::uint64_t observed_frames_ = 0;
  double max_shape_error_ = 0.0;
  runtime::Param<std::vector<double>> semi_axes_;
  runtime::Param<double> diamond_, duration_, tolerance_;
  std::unique_ptr<contact_planner::TargetCurve> curve_;
  double activated_ = 0.0, peak_force_ = 0.0, reached_ = -1.0;
  bool done_ = false;
};

}  // namespace pliant::hwsim

PLIANT_REGISTER_COMPONENT(pliant::hwsim::DoughMetrics, "dough_metrics",
                          "Scores the dough shape-control task (contact RMS error, area, dissimilarity, forces) from truth")
