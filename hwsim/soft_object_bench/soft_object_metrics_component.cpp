// soft_object_metrics: the soft-object bench's scorer (reads truth; never a controller).
// After `duration` it publishes the internal-point task result: target_error_mm (true target
// to goal, last sample), final_mean_error_mm (mean true target over the last second to
// goal), min_observer_energy_J (over fingers and time; per finger min_observer_energy_finger<i>_J
// and fingers_with_negative_energy, the chapter's per-finger statement), peak_force_N, rms_force_N (applied
// finger forces over fingers and time), max_cross_track_error_mm (distance of the true
// target from the straight line through the reference's first point and the goal: the
// sideways error a path plot shows, without the lag and overshoot along the path) and
// diagnostics. Optionally writes a CSV trace for
// tools/internal_point_eval. Wiring contract: docs/internal_point.md.
#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <limits>
#include <optional>
#include <string>

#include "hwsim/soft_object_bench/soft_object_sim.hpp"
#include "pliant/idl/soft_object_traits.hpp"
#include "pliant/idl/system_traits.hpp"
#include "pliant/runtime/main.hpp"

namespace pliant::hwsim {

class SoftObjectMetrics : public runtime::Component {
 public:
  SoftObjectMetrics() {
    declare_role(pliant::runtime::Role::kScorer);
    truth_ = &declare_input<sensing::PointObservation>("truth_target", "truth/soft_object/target",
                                                       "TRUTH: exact target point", "sensor");
    reference_ = &declare_input<actuation::TargetReference>("reference", "soft_object/reference",
                                                            "controller's desired target point");
    finger_state_ = &declare_input<actuation::FingerState>("finger_state", "soft_object/finger_state",
                                                           "finger readback (applied forces)");
    passivity_ = &declare_input<actuation::PassivityStatus>("passivity", "soft_object/passivity",
                                                            "per-finger observer energies and PC forces");
    goal_ = declare_parameter("goal", std::vector<double>{0.005, 0.005}, "goal of the target point").range(-1.0, 1.0).unit("m");
    duration_ = declare_parameter("duration", 12.0, "score after this long (deployment clock, from activation)")
                    .range(0.1, 1e5)
                    .unit("s");
    tolerance_mm_ = declare_parameter("success_tolerance_mm", 0.1, "success if the final true error <= this")
                        .range(0.0, 1000.0)
                        .unit("mm");
    trace_file_ = declare_path_parameter("trace_file", "", "CSV trace (SI units); empty: none");
    trace_rate_ = declare_parameter("trace_rate", 50.0, "trace rows per second").range(0.1, 1000.0).unit("Hz");

    add_on_sample("finger_state", *finger_state_, [this](const actuation::FingerState& s) { on_finger_state(s); });
    add_on_sample("passivity", *passivity_, [this](const actuation::PassivityStatus& s) { on_passivity(s); });
    add_on_sample("truth_target", *truth_, [this](const sensing::PointObservation& t) { on_truth(t); });
    add_periodic("evaluate", 20.0, [this] { evaluate(); });
    add_periodic("trace", trace_rate_, [this] { write_trace(); });
  }

 private:
  void on_configure() override {
    goal_m_ = Eigen::Vector2d((*goal_)[0], (*goal_)[1]);
    if (!trace_file_->empty()) {
      trace_ = std::fopen(trace_file_->c_str(), "w");
      PLIANT_THROW_UNLESS(trace_ != nullptr, runtime::ConfigureError, "cannot write trace_file '{}'", *trace_file_);
    }
  }
  void on_activate() override { activated_at_ = now_s(); }
  void on_finalize() override { close_trace(); }

  void on_finger_state(const actuation::FingerState& s) {
    if (done_) return;
    for (double f : s.forces()) {
      if (!std::isfinite(f)) continue;
      peak_force_ = std::max(peak_force_, f);
      sum_f2_ += f * f;
      ++force_samples_;
    }
  }

  void on_passivity(const actuation::PassivityStatus& s) {
    if (done_) return;
    if (finger_min_energy_.size() < s.energy().size())
      finger_min_energy_.resize(s.energy().size(), std::numeric_limits<double>::infinity());
    for (std::size_t i = 0; i < s.energy().size(); ++i) {
      const double e = s.energy()[i];
      if (!std::isfinite(e)) continue;
      min_energy_ = std::min(min_energy_, e);
      finger_min_energy_[i] = std::min(finger_min_energy_[i], e);
    }
    for (double f : s.force_plant()) max_plant_pc_ = std::max(max_plant_pc_, std::abs(f));
    for (double f : s.force_trajectory()) max_traj_pc_ = std::max(max_traj_pc_, std::abs(f));
    ++passivity_samples_;
  }

  void on_truth(const sensing::PointObservation& t) {
    if (done_ || !t.valid()) return;
    recent_.push_back({now_s(), Eigen::Vector2d(t.position().x(), t.position().y())});
    while (!recent_.empty() && recent_.front().first < now_s() - 1.0) recent_.pop_front();
    if (!reference_->has_sample()) return;
    const auto& ref = reference_->latest();
    // Pair the truth with the reference at the truth's stamp: when reference samples come late
    // (a loaded machine delays the trajectory's publisher), the newest one is carried forward
    // along its own velocity instead of being compared, stale, with a target that moved on.
    const double lag_s = std::clamp(1e-9 * static_cast<double>(t.header().stamp_ns() - ref.header().stamp_ns()), 0.0, 1.0);
    const Eigen::Vector2d r(ref.position().x() + ref.velocity().x() * lag_s,
                            ref.position().y() + ref.velocity().y() * lag_s);
    const double e = std::hypot(t.position().x() - r.x(), t.position().y() - r.y());
    if (std::isfinite(e)) max_tracking_ = std::max(max_tracking_, e);
    if (!path_start_) path_start_ = Eigen::Vector2d(ref.position().x(), ref.position().y());
    const double d = cross_track_distance(recent_.back().second, *path_start_, goal_m_);
    if (std::isfinite(d)) max_cross_track_ = std::max(max_cross_track_, d);
  }

  void evaluate() {
    if (done_ || now_s() - activated_at_ < *duration_) return;
    done_ = true;
    close_trace();
    if (!truth_->has_sample() || !truth_->latest().valid()) {
      publish_result(false, {}, "no truth_target received: cannot score");
      return;
    }
    const auto& p = truth_->latest().position();
    const double err_mm = std::hypot(p.x() - goal_m_.x(), p.y() - goal_m_.y()) * 1e3;
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (const auto& [t, q] : recent_) mean += q;
    const double mean_err_mm =
        recent_.empty() ? std::numeric_limits<double>::quiet_NaN() : (mean / recent_.size() - goal_m_).norm() * 1e3;
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const double rms = force_samples_ ? std::sqrt(sum_f2_ / force_samples_) : nan;
    const double min_e = passivity_samples_ ? min_energy_ : nan;
    std::vector<runtime::Figure> figures{{"target_error_mm", err_mm, "mm"},
                                               {"final_mean_error_mm", mean_err_mm, "mm"},
                                               {"min_observer_energy_J", min_e, "J"},
                                               {"peak_force_N", force_samples_ ? peak_force_ : nan, "N"},
                                               {"rms_force_N", rms, "N"},
                                               {"max_tracking_error_mm", max_tracking_ * 1e3, "mm"},
                                               {"max_cross_track_error_mm", path_start_ ? max_cross_track_ * 1e3 : nan, "mm"},
                                               {"max_plant_pc_force_N", max_plant_pc_, "N"},
                                               {"max_trajectory_pc_force_N", max_traj_pc_, "N"}};
    // The chapter states its tasks' passivity per finger ("the POs of fingers 2 and 3 go
    // negative"): each finger's minimum and how many went below zero.
    int negative_fingers = 0;
    for (std::size_t i = 0; i < finger_min_energy_.size(); ++i) {
      const double e = std::isfinite(finger_min_energy_[i]) ? finger_min_energy_[i] : nan;
      figures.push_back({fmt::format("min_observer_energy_finger{}_J", i + 1), e, "J"});
      if (e < 0.0) ++negative_fingers;
    }
    if (passivity_samples_) figures.push_back({"fingers_with_negative_energy", double(negative_fingers), "1"});
    const bool success = err_mm <= *tolerance_mm_;
    const std::string msg = fmt::format(
        "final target error {:.4f} mm ({} {:.3f} mm), min observer energy {:.3g} J, peak force {:.3f} N, rms {:.3f} N",
        err_mm, success ? "<=" : ">", *tolerance_mm_, min_e, peak_force_, rms);
    log().info("{}", msg);
    publish_result(success, figures, msg);
  }

  void write_trace() {
    if (!trace_ || done_ || !truth_->has_sample() || !reference_->has_sample() || !finger_state_->has_sample()) return;
    const auto& t = truth_->latest().position();
    const auto& r = reference_->latest().position();
    const auto& fs = finger_state_->latest();
    const std::size_t n = fs.forces().size();
    if (!header_written_) {
      std::fprintf(trace_, "t_s,true_x_m,true_y_m,ref_x_m,ref_y_m");
      for (std::size_t i = 0; i < n; ++i) std::fprintf(trace_, ",angle%zu_rad,force%zu_N", i, i);
      for (std::size_t i = 0; i < n; ++i) std::fprintf(trace_, ",energy%zu_J,pc_plant%zu_N,pc_traj%zu_N", i, i, i);
      std::fprintf(trace_, "\n");
      header_written_ = true;
      trace_fingers_ = n;
    }
    if (n != trace_fingers_) return;
    std::fprintf(trace_, "%.4f,%.9g,%.9g,%.9g,%.9g", now_s() - activated_at_, t.x(), t.y(), r.x(), r.y());
    for (std::size_t i = 0; i < n; ++i) std::fprintf(trace_, ",%.6f,%.6g", fs.angles()[i], fs.forces()[i]);
    const bool have_p = passivity_->has_sample() && passivity_->latest().energy().size() == n;
    for (std::size_t i = 0; i < n; ++i) {
      if (have_p) {
        const auto& ps = passivity_->latest();
        const double fp = i < ps.force_plant().size() ? ps.force_plant()[i] : 0.0;
        const double ft = i < ps.force_trajectory().size() ? ps.force_trajectory()[i] : 0.0;
        std::fprintf(trace_, ",%.6g,%.6g,%.6g", ps.energy()[i], fp, ft);
      } else {
        std::fprintf(trace_, ",nan,nan,nan");
      }
    }
    std::fprintf(trace_, "\n");
  }

  void close_trace() {
    if (trace_) {
      std::fclose(trace_);
      trace_ = nullptr;
    }
  }

  runtime::InputPort<sensing::PointObservation>* truth_;
  runtime::InputPort<actuation::TargetReference>* reference_;
  runtime::InputPort<actuation::FingerState>* finger_state_;
  runtime::InputPort<actuation::PassivityStatus>* passivity_;
  runtime::Param<std::vector<double>> goal_;
  runtime::Param<double> duration_, tolerance_mm_, trace_rate_;
  runtime::Param<std::string> trace_file_;

  Eigen::Vector2d goal_m_ = Eigen::Vector2d::Zero();
  double activated_at_ = 0.0;
  bool done_ = false, header_written_ = false;
  std::size_t trace_fingers_ = 0;
  double peak_force_ = 0.0, sum_f2_ = 0.0, min_energy_ = std::numeric_limits<double>::infinity();
  std::vector<double> finger_min_energy_;  // J, per finger over time
  double max_plant_pc_ = 0.0, max_traj_pc_ = 0.0, max_tracking_ = 0.0, max_cross_track_ = 0.0;
  std::optional<Eigen::Vector2d> path_start_;  // the reference's first point
  std::uint64_t force_samples_ = 0, passivity_samples_ = 0;
  std::deque<std::pair<double, Eigen::Vector2d>> recent_;  // truth over the last second
  std::FILE* trace_ = nullptr;
};

}  // namespace pliant::hwsim

PLIANT_REGISTER_COMPONENT(pliant::hwsim::SoftObjectMetrics, "soft_object_metrics",
                          "Scores the internal-point task (target error, observer energies, finger forces) from truth")
