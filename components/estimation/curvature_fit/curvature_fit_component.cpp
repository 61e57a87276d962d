// curvature_fit: binds the curvature calibration protocol (calibration.hpp) to the tracker
// and the insertion unit. The unit's readback cuts the run into insertions
// (insertion_segmenter.hpp); while the needle is being inserted, each valid tracker tip
// position is added with its depth; at the end of each insertion it is fitted, and the
// cumulative result (mean radius, SE, SD, kappa +- SE, residual) is published once at least
// one insertion has been accepted (then after every ended insertion, accepted or not).
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

// Include order: the Eigen-using library headers come first. The generated *TypeObject.h
// headers (pulled in by pliant_idl_traits.hpp / the runtime) put `using namespace
// eprosima::fastrtps::types;` at global scope, whose greedy operator==(T, const ReturnCode_t&)
// makes Eigen's internal enum comparisons ambiguous when Eigen is parsed after them.
#include "estimation/curvature_fit/calibration.hpp"
#include "estimation/curvature_fit/calibration_record.hpp"
#include "estimation/curvature_fit/insertion_segmenter.hpp"

#include "pliant/idl/actuation_traits.hpp"
#include "pliant/idl/estimation_traits.hpp"
#include "pliant/idl/sensing_traits.hpp"
#include "pliant/idl/registry.hpp"
#include "pliant/runtime/main.hpp"

namespace pliant::curvature_fit {

class CurvatureFitComponent : public runtime::Component {
 public:
  CurvatureFitComponent() {
    const CalibrationOptions d;
    const SegmenterOptions sd;
    measurement_ = &declare_input<sensing::TrackerMeasurement>("measurement", "tracker/measurement",
                                                               "tracker samples in the task frame (tip position)");
    unit_ = &declare_input<actuation::InsertionUnitState>("unit_state", "needle/unit_state",
                                                          "insertion unit readback: depth, speed, shaft angle");
    out_ = &declare_output<estimation::NeedleCurvature>("curvature", "needle/curvature",
                                                        "cumulative curvature estimate, after each completed insertion");

    min_points_ = declare_parameter("min_points", d.fit.min_points, "finite points an insertion's fit needs").min(4);
    min_depth_ = declare_parameter("min_depth", d.min_depth,
                                   "points shallower than this are ignored (entry transient)")
                     .range(0.0, 1.0)
                     .unit("m");
    min_depth_span_ = declare_parameter("min_depth_span", d.min_depth_span,
                                        "an insertion whose kept points span less depth is rejected")
                          .range(0.0, 1.0)
                          .unit("m");
    max_rms_residual_ = declare_parameter("max_rms_residual", d.max_rms_residual,
                                          "an insertion whose RMS point-to-circle residual exceeds this is rejected")
                            .min(1e-6)
                            .unit("m");
    loss_ = declare_parameter("loss", "cauchy", "robust loss of the circle fit").choices({"none", "huber", "cauchy"});
    loss_scale_ = declare_parameter("loss_scale", d.fit.loss_scale,
                                    "residual size where the robust loss departs from least squares (~2x tracker "
                                    "noise)")
                      .range(1e-6, 1.0)
                      .unit("m");
    method_ = declare_parameter("method", "plane_then_circle",
                                "plane_then_circle (the published protocol) or joint_3d (robust plane)")
                  .choices({"plane_then_circle", "joint_3d"});
    calibration_file_ = declare_parameter(
        "calibration_file", "",
        "after every result, write the identified curvature (value, SE, radius, insertions) to this file "
        "(calibration_record.hpp), the needle_insertion chain's curvature_file; empty: no file");
    min_insertions_ = declare_parameter("min_insertions", d.min_insertions,
                                        "accepted insertions before the result counts as calibrated (logged)")
                          .min(1);
    zero_depth_ = declare_parameter("zero_depth", sd.zero_depth, "depth at or below which the needle is at the entry")
                      .range(0.0, 0.1)
                      .unit("m");
    stop_speed_ = declare_parameter("stop_speed", sd.stop_speed, "insertion speed below which the unit stands still")
                      .range(1e-9, 1.0)
                      .unit("m/s");
    stop_time_ = declare_parameter("stop_time", sd.stop_time, "standing still this long at depth ends an insertion")
                     .range(1e-3, 3600.0)
                     .unit("s");
    max_rotation_ = declare_parameter("max_rotation", sd.max_rotation,
                                      "shaft rotation during an insertion beyond which it is discarded")
                        .range(1e-6, 100.0)
                        .unit("rad");
    add_on_sample("unit", *unit_, [this](const actuation::InsertionUnitState& u) { on_unit_state(u); });
    add_on_sample("collect", *measurement_, [this](const sensing::TrackerMeasurement& m) { on_measurement(m); });
  }

 private:
  void on_configure() override {
    CalibrationOptions o;
    o.fit.min_points = static_cast<int>(*min_points_);
    o.fit.loss_scale = *loss_scale_;
    PLIANT_THROW_UNLESS(parse_loss(*loss_, &o.fit.loss), runtime::ConfigureError, "unknown loss '{}'", *loss_);
    o.fit.method = *method_ == "joint_3d" ? FitMethod::kJoint3d : FitMethod::kPlaneThenCircle;
    o.min_depth = *min_depth_;
    o.min_depth_span = *min_depth_span_;
    o.max_rms_residual = *max_rms_residual_;
    o.min_insertions = static_cast<int>(*min_insertions_);
    std::string why;
    PLIANT_THROW_UNLESS(o.IsValid(&why), runtime::ConfigureError, "invalid calibration options: {}", why);
    SegmenterOptions so;
    so.zero_depth = *zero_depth_;
    so.stop_speed = *stop_speed_;
    so.stop_time = *stop_time_;
    so.max_rotation = *max_rotation_;
    PLIANT_THROW_UNLESS(so.IsValid(&why), runtime::ConfigureError, "invalid segmentation options: {}", why);
    calibration_.emplace(o);
    segmenter_.emplace(so);
    log().info("curvature calibration: {} fit, {} loss at {} mm, points deeper than {} mm, spans >= {} mm",
               *method_, *loss_, *loss_scale_ * 1e3, *min_depth_ * 1e3, *min_depth_span_ * 1e3);
  }

  void on_unit_state(const actuation::InsertionUnitState& u) {
    const double t = static_cast<double>(u.header().stamp_ns()) * 1e-9;
    unit_t_s_ = t;
    const auto ev = segmenter_->update(t, u.insertion_depth(), u.insertion_speed(), u.rotation_angle());
    switch (ev.event) {
      case InsertionSegmenter::Event::kNone:
        break;
      case InsertionSegmenter::Event::kBegin:
        calibration_->begin_insertion();
        log().info("insertion {} begins", calibration_->insertions().size() + 1);
        break;
      case InsertionSegmenter::Event::kAbort:
        calibration_->abort_insertion();
        log().warn("insertion discarded: {}", ev.reason);
        break;
      case InsertionSegmenter::Event::kEnd:
        finish(ev.reason);
        break;
    }
  }

  void on_measurement(const sensing::TrackerMeasurement& m) {
    if (!segmenter_->inserting() || !segmenter_->moving() || !unit_->has_sample()) return;
    if (m.status() != sensing::TOOL_OK) {
      ++not_ok_;
      if (log_this(not_ok_)) log().warn("tracker sample without a pose during an insertion ({} so far)", not_ok_);
      return;
    }
    const auto& u = unit_->latest();
    const double t = static_cast<double>(m.header().stamp_ns()) * 1e-9;
    const double depth = depth_at(t, unit_t_s_, u.insertion_depth(), u.insertion_speed());
    const Eigen::Vector3d p(m.position().x(), m.position().y(), m.position().z());
    calibration_->add_point(p, depth);  // shallow / non-finite points are counted by the library
  }

  void finish(const std::string& why) {
    const auto ins = calibration_->end_insertion();
    if (!ins) return;
    if (ins->accepted) {
      log().info("insertion {} ({}): {} points, r = {:.2f} +- {:.2f} mm, residual {:.2f} mm, noise lag-1 {:.2f} "
                 "(SE x {:.2f}), split-half z {:.2f}",
                 ins->index + 1, why, ins->num_points_kept, ins->fit.radius * 1e3, ins->radius_se * 1e3,
                 ins->fit.rms_residual * 1e3, ins->residual_lag1, ins->se_inflation, ins->curvature_mismatch_z);
    } else {
      log().warn("insertion {} ({}) rejected: {} ({} points kept, {} shallow, {} non-finite; noise lag-1 {:.2f}, SE x "
                 "{:.2f})",
                 ins->index + 1, why, ins->reason, ins->num_points_kept, ins->num_points_shallow,
                 ins->num_points_nonfinite, ins->residual_lag1, ins->se_inflation);
    }
    const CalibrationResult r = calibration_->result();
    log().info("{}", r.BriefReport());
    if (r.num_accepted < 1) return;
    const CurvatureSummary s = summarize(r);
    estimation::NeedleCurvature c;
    c.header(make_header("task"));
    c.curvature(s.curvature);
    c.curvature_se(s.curvature_se);
    c.radius(s.radius);
    c.radius_se(s.radius_se);
    c.radius_sd(s.radius_sd);
    c.residual_rms(s.residual_rms);
    c.insertions(static_cast<std::uint32_t>(s.insertions));
    out_->write(c);
    if (!calibration_file_->empty()) {
      std::string why;
      const CurvatureRecord rec{s.curvature, s.curvature_se, s.radius, s.radius_se, s.radius_sd, s.insertions};
      if (write_curvature_record(*calibration_file_, rec, &why))
        log().info("calibration written to {}: kappa {:.4f} +- {:.4f} 1/m from {} insertions", *calibration_file_,
                   s.curvature, s.curvature_se, s.insertions);
      else
        log().error("calibration not written: {}", why);
    }
  }

  static bool log_this(std::uint64_t n) { return n != 0 && (n & (n - 1)) == 0; }  // 1st, 2nd, 4th, ...

  runtime::InputPort<sensing::TrackerMeasurement>* measurement_;
  runtime::InputPort<actuation::InsertionUnitState>* unit_;
  runtime::OutputPort<estimation::NeedleCurvature>* out_;
  runtime::Param<std::int64_t> min_points_;
  runtime::Param<double> min_depth_, min_depth_span_, max_rms_residual_, loss_scale_;
  runtime::Param<std::string> loss_, method_, calibration_file_;
  runtime::Param<std::int64_t> min_insertions_;
  runtime::Param<double> zero_depth_, stop_speed_, stop_time_, max_rotation_;

  std::optional<CurvatureCalibration> calibration_;
  std::optional<InsertionSegmenter> segmenter_;
  double unit_t_s_ = 0.0;
  std::uint64_t not_ok_ = 0;
};

}  // namespace pliant::curvature_fit

PLIANT_REGISTER_COMPONENT(pliant::curvature_fit::CurvatureFitComponent, "curvature_fit",
                          "Needle curvature from calibration insertions (plane + circle fits)")
