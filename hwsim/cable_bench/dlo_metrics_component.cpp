// dlo_metrics: scorer of the cable shape-servoing task (reads truth; never a controller).
// Publishes the TaskResult when the servo ends (CONVERGED or FAILED) or max_duration elapses:
//   shape_error_px          average shape error of the TRUE projected centreline against the
//                           TRUE projected target (truth_target_contour, px), settle_time after
//                           the end; when no truth target exists (a target given as a contour
//                           file: the file is the goal) the true axis over the stretch the
//                           target covers (its ends are under the jaws) against the target;
//   measured_shape_error_px the servo's own (camera contour) average shape error;
//   iterations, initialisation_motions, duration_s (sim time from the servo's start to its end).
// success = the servo converged and shape_error_px <= success_px. Optional traces for the
// figures: trace_file (one row per truth frame: t, phase, iterations, true ASE) and
// contour_file (the target, then the true contour at the start and after every iteration).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "estimation/shape_features/contour.hpp"
#include "estimation/shape_features/dlo_conversions.hpp"
#include "pliant/idl/dlo_traits.hpp"
#include "pliant/idl/shape_servo_traits.hpp"
#include "pliant/idl/system_traits.hpp"
#include "pliant/runtime/main.hpp"

namespace pliant::hwsim {

using actuation::ShapeServoStatus;
using actuation::ShapeServoPhase;
using actuation::SHAPE_SERVO_WAITING;
using actuation::SHAPE_SERVO_SERVOING;
using actuation::SHAPE_SERVO_CONVERGED;
using actuation::SHAPE_SERVO_FAILED;

class DloMetrics : public runtime::Component {
 public:
  DloMetrics() {
    declare_role(pliant::runtime::Role::kScorer);
    truth_ = &declare_input<sensing::Contour2D>("truth_contour", "truth/dlo/contour_px",
                                                "TRUTH: projected true centreline (px)");
    truth_target_ = &declare_input<sensing::Contour2D>(
        "truth_target_contour", "truth/dlo/target_contour_px",
        "TRUTH: projected centreline of the target shape (px); absent when the target is a contour file", "latched");
    target_ = &declare_input<sensing::Contour2D>(
        "target_contour", "dlo/target_contour",
        "the chain's target contour (px): the reference only when no truth target is published", "latched");
    status_ = &declare_input<ShapeServoStatus>("status", "dlo/servo_status", "shape servo status");
    success_px_ = declare_parameter("success_px", 1.0, "success if the true average shape error <= this")
                      .range(0.0, 1e6)
                      .unit("px");
    max_duration_ = declare_parameter("max_duration", 600.0, "score as failed after this long (deployment clock)")
                        .range(0.1, 1e7)
                        .unit("s");
    settle_time_ = declare_parameter("settle_time", 0.3, "delay between the servo's end and scoring")
                       .range(0.0, 60.0)
                       .unit("s");
    trace_file_ = declare_path_parameter("trace_file", "", "CSV: t_s, phase, iterations, true_ase_px; empty: none");
    contour_file_ = declare_path_parameter("contour_file", "",
                                           "CSV: label, iteration, x0 y0 x1 y1 ... (target, then true contours)");
    add_on_sample("truth_contour", *truth_, [this](const sensing::Contour2D& c) { on_truth(c); });
    add_on_sample("status", *status_, [this](const ShapeServoStatus& s) { on_status(s); });
    add_periodic("evaluate", 20.0, [this] { evaluate(); });
  }

 private:
  void on_configure() override {
    if (!trace_file_->empty()) {
      trace_ = std::fopen(trace_file_->c_str(), "w");
      PLIANT_THROW_UNLESS(trace_ != nullptr, runtime::ConfigureError, "cannot write trace_file '{}'", *trace_file_);
      std::fprintf(trace_, "t_s,phase,iterations,true_ase_px\n");
    }
    if (!contour_file_->empty()) {
      contours_ = std::fopen(contour_file_->c_str(), "w");
      PLIANT_THROW_UNLESS(contours_ != nullptr, runtime::ConfigureError, "cannot write contour_file '{}'",
                          *contour_file_);
    }
  }
  void on_activate() override { activated_at_ = now_s(); }
  void on_finalize() override { close_files(); }

  void close_files() {
    if (trace_) std::fclose(trace_);
    if (contours_) std::fclose(contours_);
    trace_ = contours_ = nullptr;
  }

  bool target(dlo::Contour* t) const {
    std::string why;
    const runtime::InputPort<sensing::Contour2D>* src = truth_target_->has_sample() ? truth_target_ : target_;
    if (!src->has_sample() || !dlo::contour_from_msg(src->latest(), t, &why)) return false;
    *t = dlo::resample_arc_length(*t, static_cast<int>(t->rows()));  // image arc length, as the servo sees it
    return true;
  }

  // Arc length (px) along polyline c of the point of c nearest to q.
  static double nearest_arc(const dlo::Contour& c, const Eigen::RowVector2d& q) {
    double best = 1e300, best_s = 0.0, s = 0.0;
    for (Eigen::Index i = 0; i + 1 < c.rows(); ++i) {
      const Eigen::RowVector2d a = c.row(i), d = c.row(i + 1) - c.row(i);
      const double len2 = d.squaredNorm(), len = std::sqrt(len2);
      const double u = len2 > 0 ? std::clamp((q - a).dot(d) / len2, 0.0, 1.0) : 0.0;
      const double dist = (q - a - u * d).norm();
      if (dist < best) {
        best = dist;
        best_s = s + u * len;
      }
      s += len;
    }
    return best_s;
  }
  // The part of c between the points nearest to t's ends, as a polyline (>= 2 points).
  static dlo::Contour visible_stretch(const dlo::Contour& c, const dlo::Contour& t) {
    double s0 = nearest_arc(c, t.row(0)), s1 = nearest_arc(c, t.row(t.rows() - 1));
    if (!(s1 > s0)) return c;
    std::vector<Eigen::RowVector2d> pts;
    double s = 0.0;
    for (Eigen::Index i = 0; i + 1 < c.rows(); ++i) {
      const Eigen::RowVector2d a = c.row(i), d = c.row(i + 1) - c.row(i);
      const double len = d.norm(), e = s + len;
      if (len > 0 && e > s0 && s < s1) {
        if (pts.empty()) pts.push_back(a + d * std::clamp((s0 - s) / len, 0.0, 1.0));
        pts.push_back(a + d * std::clamp((std::min(e, s1) - s) / len, 0.0, 1.0));
      }
      s = e;
    }
    if (pts.size() < 2) return c;
    dlo::Contour out(static_cast<Eigen::Index>(pts.size()), 2);
    for (std::size_t i = 0; i < pts.size(); ++i) out.row(static_cast<Eigen::Index>(i)) = pts[i];
    return out;
  }

  void dump_contour(const char* label, int iteration, const dlo::Contour& c) {
    if (!contours_) return;
    std::fprintf(contours_, "%s,%d", label, iteration);
    for (Eigen::Index i = 0; i < c.rows(); ++i) std::fprintf(contours_, ",%.3f,%.3f", c(i, 0), c(i, 1));
    std::fprintf(contours_, "\n");
    std::fflush(contours_);
  }

  void on_truth(const sensing::Contour2D& msg) {
    std::string why;
    dlo::Contour c, t;
    if (!dlo::contour_from_msg(msg, &c, &why) || !target(&t) || t.rows() != c.rows()) return;
    // Without a truth target (a contour file: the goal as a camera saw it, ends hidden under
    // the jaws) the true axis is compared over the stretch the target covers: from the axis
    // point nearest the target's first point to the one nearest its last.
    if (!truth_target_->has_sample()) c = visible_stretch(c, t);
    c = dlo::resample_arc_length(c, static_cast<int>(t.rows()));
    last_truth_ase_ = dlo::average_shape_error(c, t);
    if (!target_dumped_) {
      dump_contour("target", 0, t);
      dump_contour("initial", 0, c);
      target_dumped_ = true;
    }
    if (trace_)
      std::fprintf(trace_, "%.4f,%d,%d,%.4f\n", static_cast<double>(msg.header().stamp_ns()) * 1e-9,
                   static_cast<int>(phase_), static_cast<int>(iterations_), last_truth_ase_);
    if (static_cast<int>(iterations_) != dumped_iteration_ && phase_ == SHAPE_SERVO_SERVOING) {
      dump_contour("iteration", static_cast<int>(iterations_), c);
      dumped_iteration_ = static_cast<int>(iterations_);
    }
    if (done_pending_ && !final_dumped_ && now_s() >= end_time_ + *settle_time_) {
      dump_contour("final", static_cast<int>(iterations_), c);
      final_dumped_ = true;
    }
  }

  void on_status(const ShapeServoStatus& s) {
    if (start_time_ < 0 && s.phase() != SHAPE_SERVO_WAITING) start_time_ = now_s();
    phase_ = s.phase();
    iterations_ = s.iterations();
    init_motions_ = s.initialisation_motions();
    measured_ase_ = s.shape_error_px();
    if (!done_pending_ && (s.phase() == SHAPE_SERVO_CONVERGED || s.phase() == SHAPE_SERVO_FAILED)) {
      done_pending_ = true;
      converged_ = s.phase() == SHAPE_SERVO_CONVERGED;
      end_time_ = now_s();
      end_reason_ = s.reason();
      log().info("servo {}: {}", converged_ ? "converged" : "failed", s.reason());
    }
  }

  void evaluate() {
    if (finished_) return;
    const double now = now_s();
    if (!done_pending_ && now - activated_at_ >= *max_duration_) {
      done_pending_ = true;
      converged_ = false;
      end_time_ = now;
      end_reason_ = fmt::format("max_duration ({} s) elapsed in phase {}", *max_duration_, static_cast<int>(phase_));
    }
    if (!done_pending_ || now < end_time_ + *settle_time_ || (contours_ && !final_dumped_ && now < end_time_ + *settle_time_ + 1.0))
      return;
    finished_ = true;
    const double start = start_time_ >= 0 ? start_time_ : activated_at_;
    std::vector<runtime::Figure> figures;
    const bool have_truth = std::isfinite(last_truth_ase_);
    figures.push_back({"shape_error_px", have_truth ? last_truth_ase_ : std::numeric_limits<double>::quiet_NaN(), "px"});
    figures.push_back({"measured_shape_error_px", measured_ase_, "px"});
    figures.push_back({"iterations", static_cast<double>(iterations_), "1"});
    figures.push_back({"initialisation_motions", static_cast<double>(init_motions_), "1"});
    figures.push_back({"duration_s", end_time_ - start, "s"});
    const bool success = converged_ && have_truth && last_truth_ase_ <= *success_px_;
    const std::string msg = fmt::format("{}: true average shape error {:.3f} px ({} {:.2f}), {} iterations, {:.1f} s",
                                        end_reason_, last_truth_ase_, success ? "<=" : "not <=", *success_px_,
                                        iterations_, end_time_ - start);
    log().info("{}", msg);
    close_files();
    publish_result(success, figures, have_truth ? msg : msg + "; no truth contour received");
  }

  runtime::InputPort<sensing::Contour2D>* truth_;
  runtime::InputPort<sensing::Contour2D>* truth_target_;
  runtime::InputPort<sensing::Contour2D>* target_;
  runtime::InputPort<ShapeServoStatus>* status_;
  runtime::Param<double> success_px_, max_duration_, settle_time_;
  runtime::Param<std::string> trace_file_, contour_file_;

  std::FILE* trace_ = nullptr;
  std::FILE* contours_ = nullptr;
  double activated_at_ = 0.0, start_time_ = -1.0, end_time_ = 0.0;
  double last_truth_ase_ = std::numeric_limits<double>::quiet_NaN();
  double measured_ase_ = std::numeric_limits<double>::quiet_NaN();
  ShapeServoPhase phase_ = SHAPE_SERVO_WAITING;
  std::uint32_t iterations_ = 0, init_motions_ = 0;
  bool done_pending_ = false, converged_ = false, finished_ = false, target_dumped_ = false, final_dumped_ = false;
  int dumped_iteration_ = -1;
  std::string end_reason_;
};

}  // namespace pliant::hwsim

PLIANT_REGISTER_COMPONENT(pliant::hwsim::DloMetrics, "dlo_metrics",
                          "Scores cable shape servoing against the target with the true projected centreline")
