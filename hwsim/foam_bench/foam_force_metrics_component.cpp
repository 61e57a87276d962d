// foam_force_metrics: scores the force observer against the bench's true contact wrench.
// Each valid ContactWrench is compared with the truth interpolated at its stamp (both: the
// wrench the hand applies to the object, object frame, torque about its origin). Scoring
// starts `settle` after the first valid sample and ends `score_time` later with the result:
// force_rms_error_N (goal: <= force_goal), force_max_error_N, force_bias_N (mean error norm),
// truth_force_rms_N (the signal's size), torque_rms_error_Nm, samples, dropped.
#include <Eigen/Core>

#include <cmath>
#include <deque>
#include <fstream>

#include "pliant/idl/blind_fem_traits.hpp"
#include "pliant/runtime/main.hpp"

namespace pliant::hwsim {

class FoamForceMetrics : public runtime::Component {
 public:
  FoamForceMetrics() {
    declare_role(runtime::Role::kScorer);
    est_ = &declare_input<sensing::ContactWrench>("contact_wrench", "foam/contact_wrench", "the observer's estimate",
                                                 "sensor");
    truth_ = &declare_input<common::WrenchStamped>("truth_wrench", "truth/foam/contact_wrench", "TRUTH", "sensor");
    settle_ = declare_parameter("settle", 1.0, "scoring starts this long after the first valid estimate")
                  .range(0.0, 600.0)
                  .unit("s");
    score_time_ = declare_parameter("score_time", 12.0, "scored span").range(0.1, 3600.0).unit("s");
    force_goal_ = declare_parameter("force_goal", 0.05, "success iff the force RMS error is within").range(0.0, 100.0).unit("N");
    max_duration_ = declare_parameter("max_duration", 120.0, "give up (failure) after this long").range(1.0, 1e5).unit("s");
    trace_file_ = declare_parameter("trace_file", "", "CSV t, estimate F xyz, truth F xyz; empty: none");
    add_on_sample("truth_wrench", *truth_, [this](const common::WrenchStamped& w) { on_truth(w); });
    add_on_sample("contact_wrench", *est_, [this](const sensing::ContactWrench& w) { on_estimate(w); });
    add_periodic("watchdog", 2.0, [this] { watchdog(); });
  }

 private:
  struct Row {
    double t;
    Eigen::Matrix<double, 6, 1> w;
  };
  void on_configure() override {
    if (!trace_file_->empty()) {
      trace_.open(*trace_file_);
      PLIANT_THROW_UNLESS(trace_.good(), runtime::ConfigureError, "trace_file '{}' cannot be written", *trace_file_);
      trace_ << "t,fx,fy,fz,tfx,tfy,tfz\n";
    }
  }

  void on_truth(const common::WrenchStamped& s) {
    Row r;
    r.t = 1e-9 * static_cast<double>(s.header().stamp_ns());
    r.w << s.wrench().force().x(), s.wrench().force().y(), s.wrench().force().z(), s.wrench().torque().x(),
        s.wrench().torque().y(), s.wrench().torque().z();
    if (!truth_rows_.empty() && r.t <= truth_rows_.back().t) return;
    truth_rows_.push_back(r);
    while (truth_rows_.size() > 2 && truth_rows_.front().t < r.t - 5.0) truth_rows_.pop_front();
  }

  bool truth_at(double t, Eigen::Matrix<double, 6, 1>* w) const {
    if (truth_rows_.size() < 2 || t < truth_rows_.front().t || t > truth_rows_.back().t) return false;
    for (std::size_t i = truth_rows_.size() - 1; i > 0; --i)
      if (truth_rows_[i - 1].t <= t) {
        const Row &a = truth_rows_[i - 1], &b = truth_rows_[i];
        const double u = (t - a.t) / (b.t - a.t);
        *w = (1 - u) * a.w + u * b.w;
        return true;
      }
    return false;
  }

  void on_estimate(const sensing::ContactWrench& s) {
    if (done_) return;
    dropped_ = s.dropped();
    if (!s.valid()) {
      ++invalid_;
      return;
    }
    const double t = 1e-9 * static_cast<double>(s.header().stamp_ns());
    if (first_valid_ < 0) {
      first_valid_ = t;
      log().info("first valid contact wrench at {:.3f} s: scoring {:.1f} s from {:.3f} s", t, *score_time_,
                 t + *settle_);
    }
    if (t < first_valid_ + *settle_) return;
    Eigen::Matrix<double, 6, 1> truth;
    if (!truth_at(t, &truth)) {
      ++unmatched_;
      return;
    }
    Eigen::Matrix<double, 6, 1> est;
    est << s.wrench().force().x(), s.wrench().force().y(), s.wrench().force().z(), s.wrench().torque().x(),
        s.wrench().torque().y(), s.wrench().torque().z();
    const Eigen::Matrix<double, 6, 1> e = est - truth;
    sq_f_ += e.head<3>().squaredNorm();
    sq_t_ += e.tail<3>().squaredNorm();
    sq_truth_ += truth.head<3>().squaredNorm();
    sum_e_ += e.head<3>();
    max_f_ = std::max(max_f_, e.head<3>().norm());
    ++n_;
    if (trace_.is_open())
      trace_ << t << ',' << est(0) << ',' << est(1) << ',' << est(2) << ',' << truth(0) << ',' << truth(1) << ','
             << truth(2) << '\n';
    if (t >= first_valid_ + *settle_ + *score_time_) finish();
  }

  void finish() {
    done_ = true;
    const double n = static_cast<double>(std::max<std::uint64_t>(1, n_));
    const double rms = std::sqrt(sq_f_ / n);
    const bool ok = n_ > 0 && rms <= *force_goal_;
    publish_result(ok,
                   {{"force_rms_error_N", rms, "N"},
                    {"force_max_error_N", max_f_, "N"},
                    {"force_bias_N", (sum_e_ / n).norm(), "N"},
                    {"truth_force_rms_N", std::sqrt(sq_truth_ / n), "N"},
                    {"torque_rms_error_Nm", std::sqrt(sq_t_ / n), "N*m"},
                    {"samples", static_cast<double>(n_), ""},
                    {"invalid", static_cast<double>(invalid_), ""},
                    {"dropped", static_cast<double>(dropped_), ""}},
                   fmt::format("contact force RMS error {:.4f} N over {} samples (goal {:.3f} N)", rms, n_,
                               *force_goal_));
  }

  void watchdog() {
    if (done_ || now_s() < *max_duration_) return;
    done_ = true;
    publish_result(false, {{"samples", static_cast<double>(n_), ""}},
                   fmt::format("no score after {:.0f} s: {} valid estimates, {} invalid", *max_duration_, n_, invalid_));
  }

  runtime::InputPort<sensing::ContactWrench>* est_;
  runtime::InputPort<common::WrenchStamped>* truth_;
  runtime::Param<double> settle_, score_time_, force_goal_, max_duration_;
  runtime::Param<std::string> trace_file_;
  std::deque<Row> truth_rows_;
  std::ofstream trace_;
  double first_valid_ = -1, sq_f_ = 0, sq_t_ = 0, sq_truth_ = 0, max_f_ = 0;
  Eigen::Vector3d sum_e_ = Eigen::Vector3d::Zero();
  std::uint64_t n_ = 0, invalid_ = 0, unmatched_ = 0, dropped_ = 0;
  bool done_ = false;
};

}  // namespace pliant::hwsim

PLIANT_REGISTER_COMPONENT(pliant::hwsim::FoamForceMetrics, "foam_force_metrics",
                          "Scores the force observer's contact wrench against the bench's truth")
