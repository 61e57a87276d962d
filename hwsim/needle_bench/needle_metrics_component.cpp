// needle_metrics: the needle bench's scorer (reads truth; never a controller). Publishes the
// task result of a steered insertion (mode insertion) or of a curvature calibration (mode
// calibration). Wiring contract: docs/needle_insertion.md.
#include <Eigen/Core>

#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "hwsim/needle_bench/nees_scorer.hpp"
#include "pliant/idl/actuation_traits.hpp"
#include "pliant/idl/estimation_traits.hpp"
#include "pliant/idl/sensing_traits.hpp"
#include "pliant/idl/system_traits.hpp"
#include "pliant/runtime/main.hpp"

namespace pliant::hwsim {

class NeedleMetrics : public runtime::Component {
 public:
  NeedleMetrics() {
    declare_role(pliant::runtime::Role::kScorer);
    truth_state_ = &declare_input<estimation::NeedleState>("truth_state", "truth/needle/state", "TRUTH: needle tip state");
    state_ = &declare_input<estimation::NeedleState>("state", "needle/state", "estimated needle state (EKF)");
    status_ = &declare_input<actuation::SteeringStatus>("status", "needle/steering_status", "steering controller status");
    unit_state_ = &declare_input<actuation::InsertionUnitState>("unit_state", "needle/unit_state", "insertion unit readback");
    curvature_ = &declare_input<estimation::NeedleCurvature>("curvature", "needle/curvature", "identified curvature");
    truth_curvature_ = &declare_input<estimation::NeedleCurvature>("truth_curvature", "truth/needle/curvature",
                                                                   "TRUTH: statistics of the true radii");
    measurement_ = &declare_input<sensing::TrackerMeasurement>(
        "measurement", "tracker/measurement", "raw tracker tip samples (the dissertation's error metric)");

    mode_ = declare_parameter("mode", "insertion", "what to score: insertion (steered) or calibration")
                .choices({"insertion", "calibration"});
    target_ = declare_parameter("target", std::vector<double>{0.0, 0.0, 100.0}, "target tip position, task frame")
                  .range(-1000.0, 1000.0)
                  .unit("mm");
    success_tolerance_mm_ = declare_parameter("success_tolerance_mm", 2.0, "insertion succeeds if the true tip error <= this")
                                .range(0.0, 1000.0)
                                .unit("mm");
    max_duration_ = declare_parameter("max_duration", 600.0, "score (insertion) or fail (calibration) after this long")
                        .range(0.1, 1e6)
                        .unit("s");
    stopped_timeout_ = declare_parameter("stopped_timeout", 5.0,
                                         "insertion: the unit stopped after inserting for this long ends the run")
                           .range(0.1, 1e4)
                           .unit("s");
    settle_time_ = declare_parameter("settle_time", 0.5, "insertion: delay between the end trigger and scoring")
                       .range(0.0, 60.0)
                       .unit("s");
    insertions_ = declare_parameter("insertions", 10, "calibration: curvature results to wait for").min(1);
    radius_tolerance_pct_ = declare_parameter("radius_tolerance_pct", 1.0, "calibration succeeds if |radius error| <= this")
                                .range(0.0, 100.0)
                                .unit("%");
    trace_file_ = declare_path_parameter("trace_file", "", "CSV trace (SI units); empty: none");
    trace_rate_ = declare_parameter("trace_rate", 10.0, "trace rows per second").range(0.1, 1000.0).unit("Hz");

    add_on_sample("status", *status_, [this](const actuation::SteeringStatus& s) { on_status(s); });
    add_on_sample("truth_state", *truth_state_, [this](const estimation::NeedleState& s) { on_truth(s); });
    add_on_sample("state", *state_, [this](const estimation::NeedleState& s) { on_estimate(s); });
    add_on_sample("curvature", *curvature_, [this](const estimation::NeedleCurvature& c) { on_curvature(c); });
    add_on_sample("measurement", *measurement_, [this](const sensing::TrackerMeasurement& m) { on_measurement(m); });
    add_periodic("evaluate", 20.0, [this] { evaluate(); });
    add_periodic("trace", trace_rate_, [this] { write_trace(); });
  }

 private:
  void on_configure() override {
    target_m_ = Eigen::Vector3d((*target_)[0], (*target_)[1], (*target_)[2]) * 1e-3;
    calibration_ = *mode_ == "calibration";
    if (!trace_file_->empty()) {
      trace_ = std::fopen(trace_file_->c_str(), "w");
      PLIANT_THROW_UNLESS(trace_ != nullptr, runtime::ConfigureError, "cannot write trace_file '{}'", *trace_file_);
      std::fprintf(trace_,
                   "t_s,true_x_m,true_y_m,true_z_m,est_x_m,est_y_m,est_z_m,target_x_m,target_y_m,target_z_m,"
                   "true_error_m,estimated_error_m\n");
    }
  }
  void on_activate() override { activated_at_ = last_moving_ = now_s(); }
  void on_finalize() override { close_trace(); }

  static bool tip_of(const estimation::NeedleState& s, Eigen::Vector3d* p) {
    *p = Eigen::Vector3d(s.q()[0], s.q()[1], s.q()[2]);
    return p->allFinite();
  }
  bool true_tip(Eigen::Vector3d* p) const { return truth_state_->has_sample() && tip_of(truth_state_->latest(), p); }
  bool estimated_tip(Eigen::Vector3d* p) const { return state_->has_sample() && tip_of(state_->latest(), p); }

  void on_status(const actuation::SteeringStatus& s) {
    if (!calibration_ && s.phase() == actuation::STEERING_DONE)
      trigger(fmt::format("steering done ({})", s.reason().empty() ? "no reason given" : s.reason()));
  }

  static NeesScorer::State q_of(const estimation::NeedleState& s) {
    NeesScorer::State q;
    for (int i = 0; i < 6; ++i) q[i] = s.q()[static_cast<std::size_t>(i)];
    return q;
  }
  static double stamp_s(const estimation::NeedleState& s) { return static_cast<double>(s.header().stamp_ns()) * 1e-9; }
  void on_truth(const estimation::NeedleState& s) { nees_.add_truth(stamp_s(s), q_of(s)); }
  // Estimates are scored while the needle is in the medium and the insertion has not ended.
  void on_estimate(const estimation::NeedleState& s) {
    if (calibration_ || triggered_ || !(s.insertion_depth() > 1e-3)) return;
    NeesScorer::Covariance P;
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < 6; ++j) P(i, j) = s.covariance()[static_cast<std::size_t>(6 * i + j)];
    nees_.add_estimate(stamp_s(s), q_of(s), P);
  }

  // The dissertation scored its experiments "from raw sensor values": the tracker's tip
  // (registration and tip offset applied, no filter). Kept: the latest sample, and the mean
  // of the samples after the end of the insertion (the needle stands still while settling).
  void on_measurement(const sensing::TrackerMeasurement& m) {
    if (calibration_ || done_ || m.status() != sensing::TOOL_OK) return;
    const Eigen::Vector3d p(m.position().x(), m.position().y(), m.position().z());
    if (!p.allFinite()) return;
    last_sensor_tip_ = p;
    have_sensor_tip_ = true;
    if (triggered_) {
      settled_sensor_sum_ += p;
      ++settled_sensor_n_;
    }
  }

  void on_curvature(const estimation::NeedleCurvature& c) {
    ++curvature_results_;
    log().info("curvature result {}: radius {:.2f} mm (SE {:.2f}, SD {:.2f}) over {} insertions", curvature_results_,
               c.radius() * 1e3, c.radius_se() * 1e3, c.radius_sd() * 1e3, c.insertions());
  }

  // `at`: when the insertion ended (default now).
  void trigger(const std::string& why, double at = -1.0) {
    if (triggered_ || done_) return;
    triggered_ = true;
    trigger_time_ = at >= 0.0 ? at : now_s();
    trigger_reason_ = why;
    log().info("end of insertion: {}", why);
  }

  void evaluate() {
    if (done_) return;
    const double now = now_s();
    if (calibration_) {
      evaluate_calibration(now);
      return;
    }
    if (unit_state_->has_sample()) {
      const auto& u = unit_state_->latest();
      if (std::isfinite(u.insertion_depth()) && u.insertion_depth() > 1e-5 && motion_start_ < 0) motion_start_ = now;
      const bool moving = std::abs(u.insertion_speed()) > 1e-6 || std::abs(u.rotation_speed()) > 1e-4;
      if (moving || !(u.insertion_depth() > 1e-3)) last_moving_ = now;
      if (u.at_travel_limit()) trigger("the unit reached the end of its travel");
      if (u.insertion_depth() > 1e-3 && now - last_moving_ >= *stopped_timeout_)
        trigger(fmt::format("the unit stopped for {} s", *stopped_timeout_), last_moving_);
    }
    if (now - activated_at_ >= *max_duration_) trigger(fmt::format("max_duration ({} s) elapsed", *max_duration_));
    if (triggered_ && now - trigger_time_ >= *settle_time_) finish_insertion();
  }

  void finish_insertion() {
    done_ = true;
    Eigen::Vector3d tip, est;
    if (!true_tip(&tip)) {
      publish_result(false, {}, fmt::format("{}; no truth_state received: cannot score", trigger_reason_));
      close_trace();
      return;
    }
    const double tip_error_mm = (tip - target_m_).norm() * 1e3;
    double depth_mm = truth_state_->latest().insertion_depth() * 1e3;
    if (unit_state_->has_sample() && std::isfinite(unit_state_->latest().insertion_depth()))
      depth_mm = unit_state_->latest().insertion_depth() * 1e3;
    const double start = motion_start_ >= 0 ? motion_start_ : activated_at_;
    std::vector<runtime::Figure> figures{{"tip_error_mm", tip_error_mm, "mm"}};
    const bool have_estimate = estimated_tip(&est);
    if (have_estimate) {
      figures.push_back({"estimated_error_mm", (est - target_m_).norm() * 1e3, "mm"});
      figures.push_back({"estimate_vs_truth_mm", (est - tip).norm() * 1e3, "mm"});
    }
    if (have_sensor_tip_) {
      figures.push_back({"sensor_tip_error_mm", (last_sensor_tip_ - target_m_).norm() * 1e3, "mm"});
      if (settled_sensor_n_ > 0)
        figures.push_back({"sensor_tip_error_settled_mm",
                           (settled_sensor_sum_ / static_cast<double>(settled_sensor_n_) - target_m_).norm() * 1e3,
                           "mm"});
    }
    figures.push_back({"depth_mm", depth_mm, "mm"});
    figures.push_back({"duration_s", trigger_time_ - start, "s"});
    if (nees_.count() > 0) {
      // EKF consistency along this insertion: mean NEES (6 if consistent) and the share
      // of estimates inside the chi2(6) 95 % region (0.95 if consistent).
      figures.push_back({"nees_mean", nees_.mean(), ""});
      figures.push_back({"nees_share_in_95", nees_.share_inside(), ""});
      figures.push_back({"nees_samples", static_cast<double>(nees_.count()), ""});
    }
    const bool success = tip_error_mm <= *success_tolerance_mm_;
    const std::string msg =
        fmt::format("{}: tip error {:.2f} mm ({} {:.2f} mm){}", trigger_reason_, tip_error_mm,
                    success ? "<=" : ">", *success_tolerance_mm_, have_estimate ? "" : "; no estimate received");
    log().info("{}", msg);
    close_trace();
    publish_result(success, figures, msg);
  }

  void evaluate_calibration(double now) {
    const auto need = static_cast<std::uint64_t>(*insertions_);
    const bool enough = curvature_->has_sample() &&
                        (curvature_results_ >= need || curvature_->latest().insertions() >= need);
    if (enough && ready_since_ < 0) ready_since_ = now;
    const bool truth_ready = truth_curvature_->has_sample() && truth_curvature_->latest().insertions() >= need;
    // The truth is published at 1 Hz: give it a few seconds to include the last trial.
    if (enough && (truth_ready || now - ready_since_ > 5.0)) {
      finish_calibration();
      return;
    }
    if (now - activated_at_ >= *max_duration_) {
      done_ = true;
      close_trace();
      publish_result(false, {{"curvature_results", static_cast<double>(curvature_results_), "1"}},
                     fmt::format("max_duration ({} s) elapsed with {} of {} curvature results", *max_duration_,
                                 curvature_results_, need));
    }
  }

  void finish_calibration() {
    done_ = true;
    close_trace();
    const auto& c = curvature_->latest();
    if (!truth_curvature_->has_sample() || !(truth_curvature_->latest().radius() > 0)) {
      publish_result(false, {{"radius_mm", c.radius() * 1e3, "mm"}}, "no truth_curvature received: cannot score");
      return;
    }
    const auto& t = truth_curvature_->latest();
    const double err_pct = 100.0 * (c.radius() - t.radius()) / t.radius();
    const bool success = std::isfinite(err_pct) && std::abs(err_pct) <= *radius_tolerance_pct_;
    const std::vector<runtime::Figure> figures{
        {"radius_mm", c.radius() * 1e3, "mm"},          {"radius_se_mm", c.radius_se() * 1e3, "mm"},
        {"radius_sd_mm", c.radius_sd() * 1e3, "mm"},    {"true_radius_mm", t.radius() * 1e3, "mm"},
        {"true_radius_sd_mm", t.radius_sd() * 1e3, "mm"}, {"radius_error_pct", err_pct, "%"},
        {"insertions", static_cast<double>(c.insertions()), "1"}};
    const std::string msg = fmt::format(
        "radius {:.2f} +- {:.2f} mm (SD {:.2f}) vs true {:.2f} mm over {} trials: error {:.2f} % ({} {:.2f} %)",
        c.radius() * 1e3, c.radius_se() * 1e3, c.radius_sd() * 1e3, t.radius() * 1e3, t.insertions(), err_pct,
        success ? "<=" : ">", *radius_tolerance_pct_);
    log().info("{}", msg);
    publish_result(success, figures, msg);
  }

  void write_trace() {
    if (!trace_ || done_) return;
    Eigen::Vector3d tip, est;
    if (!true_tip(&tip)) return;
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const bool have_est = estimated_tip(&est);
    if (!have_est) est.setConstant(nan);
    std::fprintf(trace_, "%.6f,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n", now_s(), tip.x(), tip.y(),
                 tip.z(), est.x(), est.y(), est.z(), target_m_.x(), target_m_.y(), target_m_.z(),
                 (tip - target_m_).norm(), have_est ? (est - target_m_).norm() : nan);
  }

  void close_trace() {
    if (trace_) {
      std::fclose(trace_);
      trace_ = nullptr;
    }
  }

  runtime::InputPort<estimation::NeedleState>* truth_state_;
  runtime::InputPort<estimation::NeedleState>* state_;
  runtime::InputPort<actuation::SteeringStatus>* status_;
  runtime::InputPort<actuation::InsertionUnitState>* unit_state_;
  runtime::InputPort<estimation::NeedleCurvature>* curvature_;
  runtime::InputPort<estimation::NeedleCurvature>* truth_curvature_;
  runtime::InputPort<sensing::TrackerMeasurement>* measurement_;
  runtime::Param<std::string> mode_, trace_file_;
  runtime::Param<std::vector<double>> target_;
  runtime::Param<double> success_tolerance_mm_, max_duration_, stopped_timeout_, settle_time_, radius_tolerance_pct_,
      trace_rate_;
  runtime::Param<std::int64_t> insertions_;

  Eigen::Vector3d target_m_ = Eigen::Vector3d::Zero();
  bool calibration_ = false;
  bool triggered_ = false, done_ = false;
  double trigger_time_ = 0.0, activated_at_ = 0.0;
  double motion_start_ = -1.0, last_moving_ = 0.0, ready_since_ = -1.0;
  std::string trigger_reason_;
  std::uint64_t curvature_results_ = 0;
  std::FILE* trace_ = nullptr;
  NeesScorer nees_;
  Eigen::Vector3d last_sensor_tip_ = Eigen::Vector3d::Zero(), settled_sensor_sum_ = Eigen::Vector3d::Zero();
  bool have_sensor_tip_ = false;
  int settled_sensor_n_ = 0;
};

}  // namespace pliant::hwsim

PLIANT_REGISTER_COMPONENT(pliant::hwsim::NeedleMetrics, "needle_metrics",
                          "Scores needle insertions (tip error) and calibrations (radius error) from truth")
