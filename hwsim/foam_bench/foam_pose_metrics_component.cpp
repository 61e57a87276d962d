// foam_pose_metrics: scores the blind pose control (deployments/foam_pose_control.xml, seed 002
// §5.2-5.3, issue 15). The controlled pose is the grasp triangle's (the seed's pose nodes are
// its contact nodes); its truth is the truth mesh's grasp centroid (truth/foam/mesh, object
// frame). The rest is the true centroid when the hand closes (arm/state.grasped), the target
// rest + `target_mm` (object frame, the same displacement the servo is given). From the grasp on:
//   final_error_mm  mean |true - target| over the last `window` s before `duration`;
//   settling_s      from the grasp to the time the true error last entered `band_mm` and stayed
//                   (NaN and failure if it is outside at the end);
//   overshoot_mm    max over the run of (true - rest) . u - |target| (u = target / |target|), >= 0;
//   est_error_mm    mean |estimated pose - true| over the same last window (the sensing error
//                   the servo cannot see).
// success iff final_error_mm <= tolerance_mm and settling_s <= settle_limit. `trace_file`: CSV
// t, true xyz, estimated xyz, target xyz (m, object frame) at the truth mesh's rate.
#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "pliant/idl/blind_fem_traits.hpp"
#include "pliant/idl/foam_bench_traits.hpp"
#include "pliant/runtime/errors.hpp"
#include "pliant/runtime/main.hpp"

namespace pliant::hwsim {

class FoamPoseMetrics : public runtime::Component {
 public:
  FoamPoseMetrics() {
    declare_role(runtime::Role::kScorer);
    truth_ = &declare_input<estimation::FemMeshState>("truth_mesh", "truth/foam/mesh", "TRUTH mesh", "sensor");
    arm_ = &declare_input<actuation::ArmState>("arm_state", "arm/state", "arm state (grasped flag)", "sensor");
    pose_ = &declare_input<common::PoseStamped>("pose", "foam/pose", "the estimator's pose (for est_error_mm, trace)",
                                                "sensor");
    target_ = declare_parameter("target_mm", std::vector<double>{0.0, 0.0, 30.0}, "target displacement, object frame")
                  .unit("mm");
    duration_ = declare_parameter("duration", 30.0, "result at this time").range(1.0, 1e5).unit("s");
    window_ = declare_parameter("window", 1.0, "final error averaged over this span before duration").range(0.05, 1e4).unit("s");
    band_ = declare_parameter("band_mm", 5.0, "settling band on the true error").range(0.01, 1e4).unit("mm");
    tolerance_ = declare_parameter("tolerance_mm", 5.0, "success iff the final error is within").range(0.0, 1e4).unit("mm");
    settle_limit_ = declare_parameter("settle_limit", 20.0, "success iff settled within").range(0.0, 1e5).unit("s");
    trace_file_ = declare_path_parameter("trace_file", "", "CSV trace; empty: none");
    add_on_sample("truth_mesh", *truth_, [this](const estimation::FemMeshState& m) { on_truth(m); });
    add_on_sample("arm_state", *arm_, [this](const actuation::ArmState& a) { on_arm(a); });
    add_periodic("check", 10.0, [this] { check(); });
  }
  ~FoamPoseMetrics() override {
    if (trace_) std::fclose(trace_);
  }

 private:
  void on_configure() override {
    PLIANT_THROW_UNLESS(target_->size() == 3, runtime::ConfigureError, "target_mm needs 3 values, got {}", target_->size());
    offset_ = 1e-3 * Eigen::Vector3d((*target_)[0], (*target_)[1], (*target_)[2]);
    if (!trace_file_->empty()) {
      trace_ = std::fopen(trace_file_->c_str(), "w");
      PLIANT_THROW_UNLESS(trace_ != nullptr, runtime::ConfigureError, "cannot write trace_file '{}'",
                          std::string(*trace_file_));
      std::fprintf(trace_, "t,true_x,true_y,true_z,est_x,est_y,est_z,target_x,target_y,target_z\n");
    }
  }
  void on_arm(const actuation::ArmState& a) {
    if (a.grasped() && !grasped_ && have_truth_) {
      grasped_ = true;
      t0_ = 1e-9 * static_cast<double>(a.header().stamp_ns());
      rest_ = truth_pos_;
      target_pos_ = rest_ + offset_;
      log().info("grasp at t = {:.2f} s: true rest ({:.4f}, {:.4f}, {:.4f}) m", t0_, rest_.x(), rest_.y(), rest_.z());
    }
  }
  void on_truth(const estimation::FemMeshState& m) {
    truth_pos_ = Eigen::Vector3d(m.pose().position().x(), m.pose().position().y(), m.pose().position().z());
    have_truth_ = true;
    if (!grasped_ || done_) return;
    const double t = 1e-9 * static_cast<double>(m.header().stamp_ns());
    const double e = (truth_pos_ - target_pos_).norm();
    if (e > 1e-3 * *band_) t_out_ = t;
    if (offset_.norm() > 0.0)
      overshoot_ = std::max(overshoot_, (truth_pos_ - rest_).dot(offset_.normalized()) - offset_.norm());
    Eigen::Vector3d est = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
    if (pose_->has_sample()) {
      const auto& p = pose_->latest().pose().position();
      est = Eigen::Vector3d(p.x(), p.y(), p.z());
    }
    if (t >= *duration_ - *window_) {
      sum_err_ += e;
      ++n_;
      if (est.allFinite()) {
        sum_est_ += (est - truth_pos_).norm();
        ++n_est_;
      }
    }
    if (trace_)
      std::fprintf(trace_, "%.4f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f\n", t, truth_pos_.x(), truth_pos_.y(),
                   truth_pos_.z(), est.x(), est.y(), est.z(), target_pos_.x(), target_pos_.y(), target_pos_.z());
  }
  void check() {
    if (done_ || now_s() < *duration_) return;
    done_ = true;
    if (trace_) std::fflush(trace_);
    if (!grasped_ || n_ == 0) {
      publish_result(false, {}, grasped_ ? "no truth mesh in the scored window" : "the hand never closed");
      return;
    }
    const double final_mm = 1e3 * sum_err_ / static_cast<double>(n_);
    const bool settled = final_mm <= *band_ && std::isfinite(t_out_);
    const double settling = settled ? std::max(0.0, t_out_ - t0_) : std::numeric_limits<double>::quiet_NaN();
    const double est_mm = n_est_ ? 1e3 * sum_est_ / static_cast<double>(n_est_) : std::numeric_limits<double>::quiet_NaN();
    const bool ok = final_mm <= *tolerance_ && settled && settling <= *settle_limit_;
    publish_result(ok,
                   {{"final_error_mm", final_mm, "mm"},
                    {"settling_s", settling, "s"},
                    {"overshoot_mm", 1e3 * std::max(0.0, overshoot_), "mm"},
                    {"est_error_mm", est_mm, "mm"},
                    {"target_mm", 1e3 * offset_.norm(), "mm"}},
                   fmt::format("true pose {:.1f} mm from the target, settled in {:.1f} s, overshoot {:.1f} mm", final_mm,
                               settling, 1e3 * std::max(0.0, overshoot_)));
  }

  runtime::InputPort<estimation::FemMeshState>* truth_;
  runtime::InputPort<actuation::ArmState>* arm_;
  runtime::InputPort<common::PoseStamped>* pose_;
  runtime::Param<std::vector<double>> target_;
  runtime::Param<double> duration_, window_, band_, tolerance_, settle_limit_;
  runtime::Param<std::string> trace_file_;
  Eigen::Vector3d offset_ = Eigen::Vector3d::Zero(), truth_pos_ = Eigen::Vector3d::Zero(),
                  rest_ = Eigen::Vector3d::Zero(), target_pos_ = Eigen::Vector3d::Zero();
  double t0_ = 0.0, t_out_ = 0.0, overshoot_ = 0.0, sum_err_ = 0.0, sum_est_ = 0.0;
  std::uint64_t n_ = 0, n_est_ = 0;
  bool have_truth_ = false, grasped_ = false, done_ = false;
  std::FILE* trace_ = nullptr;
};

}  // namespace pliant::hwsim

PLIANT_REGISTER_COMPONENT(pliant::hwsim::FoamPoseMetrics, "foam_pose_metrics",
                          "Scores the blind pose control: true grasp pose against the target (seed 002 section 5.2-5.3)")
