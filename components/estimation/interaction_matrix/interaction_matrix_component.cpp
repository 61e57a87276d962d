// interaction_matrix: estimates L_hat (delta_s = L_hat delta_r, eq. 4.8) from the features and
// the gripper readback by the receding-window least squares of ch. 4.3 (or Broyden, for
// comparison). Wiring contract: docs/dlo_shape_servo.md; choices: README.md.
//
// Gripper-state samples feed the rest detector. A valid features sample waits until a gripper
// state at least as new has arrived (dlo::AwaitCoverage, rest_pairs.hpp: the frame's features
// usually overtake that state; judged on arrival they were never a rest sample on the lockstep
// clock and only sometimes on free), then, in stamp order, first goes through
// the model check (learned features: a new model_version remaps the window with the sample's
// transition, or resets it). A features sample at a rest then either sets the reference (first
// rest, same rest again, or after a model change) or closes a pair (delta_s, delta_r) with it;
// the pair updates the estimate. An InteractionMatrix goes out after every rest sample
// processed (header.stamp = that features sample's stamp: the servo waits for it before the
// next motion) and after a model change.
#include <cmath>
#include <memory>
#include <string>

#include "estimation/shape_features/rest_parameters.hpp"
#include "estimation/interaction_matrix/interaction_estimator.hpp"
#include "estimation/interaction_matrix/rest_pairs.hpp"
#include "estimation/shape_features/dlo_conversions.hpp"
#include "pliant/idl/dlo_traits.hpp"
#include "pliant/idl/shape_servo_traits.hpp"
#include "pliant/runtime/main.hpp"

namespace pliant::estimation {

namespace {
InteractionMatrixMode to_idl(dlo::EstimatorMode m) {
  switch (m) {
    case dlo::EstimatorMode::kInitialising: return INTERACTION_INITIALISING;
    case dlo::EstimatorMode::kRecedingWindow: return INTERACTION_RECEDING_WINDOW;
    case dlo::EstimatorMode::kWindowExtended: return INTERACTION_WINDOW_EXTENDED;
    case dlo::EstimatorMode::kTikhonov: return INTERACTION_TIKHONOV;
    case dlo::EstimatorMode::kBroyden: return INTERACTION_BROYDEN;
  }
  return INTERACTION_INITIALISING;
}
}  // namespace

class InteractionMatrixComponent : public runtime::Component {
 public:
  InteractionMatrixComponent() {
    const dlo::InteractionOptions d;
    features_ = &declare_input<ShapeFeatures>("features", "dlo/features", "shape features of every contour");
    state_ = &declare_input<actuation::DualGripperState>("gripper_state", "dlo/gripper_state",
                                                         "gripper readback: poses at rest (delta_r)");
    matrix_ = &declare_output<InteractionMatrix>("matrix", "dlo/interaction_matrix",
                                                 "L_hat, conditioning and one-step prediction error");
    method_ = declare_parameter("method", "receding_window", "receding_window (ch. 4.3) or broyden (comparison)")
                  .choices({"receding_window", "broyden"});
    window_ = declare_parameter("window", d.window, "M, pairs in the nominal window").range(6, 1000);
    max_window_ = declare_parameter("max_window", d.max_window, "pairs kept for window extension").range(6, 10000);
    min_pairs_ = declare_parameter("min_pairs", d.min_pairs, "no estimate before this many pairs").range(1, 1000);
    length_scale_ = declare_parameter("length_scale", d.length_scale, "translation scale (the cable length)")
                        .range(1e-3, 100.0)
                        .unit("m");
    min_rcond_ = declare_parameter("min_rcond", d.min_rcond, "rank test: sigma6/sigma1 of the scaled R >= this")
                     .range(1e-9, 0.99);
    deficiency_ = declare_parameter("deficiency", "extend_then_tikhonov",
                                    "rank test failure: extend, tikhonov (eq. 4.11) or extend_then_tikhonov")
                      .choices({"extend", "tikhonov", "extend_then_tikhonov"});
    tikhonov_ = declare_parameter("tikhonov", d.tikhonov, "Tikhonov lambda relative to sigma1(R)^2").range(1e-12, 10.0);
    min_motion_ = declare_parameter("min_motion", d.min_motion, "scaled motion below which no pair is formed")
                      .range(0.0, 1.0);
    beta_ = declare_parameter("broyden_beta", d.broyden_beta, "Broyden gain beta").range(1e-6, 1.999);
    rest_parameters_.declare([this](auto&&... a) { return declare_parameter(std::forward<decltype(a)>(a)...); });
    add_on_sample("gripper_state", *state_, [this](const actuation::DualGripperState& s) {
      if (!rest_->add_state(s.header().stamp_ns(), dlo::pose_from_msg(s))) ++bad_states_;
      waiting_.release(*rest_, [this](const ShapeFeatures& f) { on_features(f); });
    });
    add_on_sample("features", *features_, [this](const ShapeFeatures& f) {
      if (!f.valid()) {
        ++invalid_features_;
        return;
      }
      if (waiting_.offer(f.header().stamp_ns(), f, *rest_, [this](const ShapeFeatures& w) { on_features(w); }) &&
          (waiting_.dropped() == 1 || waiting_.dropped() % 100 == 0))
        log().warn("features dropped unjudged ({} so far): no gripper state as new as {} waiting frames",
                   waiting_.dropped(), waiting_.waiting());
    });
  }

 private:
  void on_configure() override {
    dlo::InteractionOptions o;
    o.method = *method_ == "broyden" ? dlo::InteractionOptions::Method::kBroyden
                                     : dlo::InteractionOptions::Method::kRecedingWindow;
    o.window = static_cast<int>(*window_);
    o.max_window = static_cast<int>(*max_window_);
    o.min_pairs = static_cast<int>(*min_pairs_);
    o.length_scale = *length_scale_;
    o.min_rcond = *min_rcond_;
    o.deficiency = *deficiency_ == "extend"     ? dlo::InteractionOptions::Deficiency::kExtend
                   : *deficiency_ == "tikhonov" ? dlo::InteractionOptions::Deficiency::kTikhonov
                                                : dlo::InteractionOptions::Deficiency::kExtendThenTikhonov;
    o.tikhonov = *tikhonov_;
    o.min_motion = *min_motion_;
    o.broyden_beta = *beta_;
    std::string why;
    PLIANT_THROW_UNLESS(o.IsValid(&why), runtime::ConfigureError, "interaction options: {}", why);
    est_ = std::make_unique<dlo::InteractionEstimator>(o);
    const dlo::RestOptions ro = rest_parameters_.options();
    PLIANT_THROW_UNLESS(ro.IsValid(&why), runtime::ConfigureError, "rest options: {}", why);
    rest_ = std::make_unique<dlo::RestDetector>(ro);
    waiting_.clear();
    log().info("{} estimator, window {} (max {}), length scale {} m{}", *method_, o.window, o.max_window,
               o.length_scale, o.method == dlo::InteractionOptions::Method::kBroyden
                                   ? fmt::format(", beta {}", o.broyden_beta)
                                   : "");
  }

  void on_finalize() override {
    log().info("finalized: {} pairs, mean relative one-step prediction error {:.4f} over {} predictions, {} resets, "
               "{} invalid feature samples, {} bad states, {} features dropped waiting for a gripper state",
               est_->pairs(), predictions_ ? prediction_sum_ / static_cast<double>(predictions_) : 0.0, predictions_,
               resets_, invalid_features_, bad_states_, waiting_.dropped());
  }

  /// A valid features sample, covered by the gripper states seen (AwaitCoverage).
  void on_features(const ShapeFeatures& f) {
    std::string why;
    Eigen::MatrixXd T;
    if (!f.transition().empty()) {
      const auto cols = f.transition().size() / std::max<std::size_t>(1, f.values().size());
      if (cols * f.values().size() == f.transition().size()) {
        T.resize(static_cast<Eigen::Index>(f.values().size()), static_cast<Eigen::Index>(cols));
        for (Eigen::Index i = 0; i < T.rows(); ++i)
          for (Eigen::Index j = 0; j < T.cols(); ++j) T(i, j) = f.transition()[static_cast<std::size_t>(i * T.cols() + j)];
      }
    }
    const auto action = tracker_.on_model(f.model_version(), f.previous_model_version(), T, est_.get(), &why);
    if (action == dlo::PairTracker::ModelAction::kReset) {
      ++resets_;
      reason_ = why;
      log().warn("{}", why);
    }
    const Eigen::VectorXd s = dlo::vector_from(f.values());
    if (!s.allFinite() || s.size() == 0) {
      ++invalid_features_;
      return;
    }
    if (est_->rows() != 0 && s.size() != est_->rows()) {
      // Same model version but another size (e.g. the feature node was restarted): start over.
      est_->reset();
      tracker_.reset();
      ++resets_;
      reason_ = fmt::format("feature size changed to {}: reset", s.size());
      log().warn("{}", reason_);
    }
    const auto pose = rest_->rest_pose_at(f.header().stamp_ns());
    if (!pose) {
      if (action != dlo::PairTracker::ModelAction::kSame) publish(f);
      return;
    }
    if (auto pair = tracker_.on_rest(s, *pose, f.header().stamp_ns(), *est_)) {
      const dlo::PairUpdate u = est_->add_pair(pair->ds, pair->dr);
      if (!u.accepted) {
        log().warn("pair refused: {}", u.reason);
      } else if (u.predicted) {
        last_error_ = u.prediction_error;
        last_error_rel_ = u.prediction_error_relative;
        prediction_sum_ += u.prediction_error_relative;
        ++predictions_;
      }
      if (est_->valid() && !was_valid_)
        log().info("interaction matrix valid after {} pairs ({}, window {}, cond {:.3g})", est_->pairs(),
                   dlo::to_string(est_->mode()), est_->window_size(), est_->condition_number());
      if (est_->mode() != last_mode_ && was_valid_)
        log().info("mode {}: {}", dlo::to_string(est_->mode()), est_->reason());
      was_valid_ = est_->valid();
      last_mode_ = est_->mode();
    }
    publish(f);
  }

  void publish(const ShapeFeatures& f) {
    InteractionMatrix m;
    common::Header h = f.header();
    m.header(h);
    m.mode(to_idl(est_->mode()));
    m.valid(est_->valid());
    m.reason(est_->reason().empty() ? reason_ : est_->reason());
    m.rows(static_cast<std::uint32_t>(est_->rows()));
    m.cols(6);
    if (est_->valid()) {
      const Eigen::MatrixXd L = est_->L();
      std::vector<double> data(static_cast<std::size_t>(L.size()));
      for (Eigen::Index i = 0; i < L.rows(); ++i)
        for (Eigen::Index j = 0; j < 6; ++j) data[static_cast<std::size_t>(i * 6 + j)] = L(i, j);
      m.data(std::move(data));
    }
    m.condition_number(est_->condition_number());
    m.window_condition_number(est_->window_condition_number());
    m.prediction_error(last_error_);
    m.prediction_error_relative(last_error_rel_);
    m.window_size(static_cast<std::uint32_t>(est_->window_size()));
    m.window_capacity(static_cast<std::uint32_t>(est_->options().window));
    m.pairs(static_cast<std::uint32_t>(est_->pairs()));
    m.regularisation(est_->regularisation());
    m.broyden_beta(est_->options().method == dlo::InteractionOptions::Method::kBroyden ? est_->options().broyden_beta
                                                                                       : 0.0);
    m.model_version(tracker_.version());
    m.last_pair_stamp_ns(tracker_.last_pair_stamp_ns());
    matrix_->write(m);
  }

  runtime::InputPort<ShapeFeatures>* features_;
  runtime::InputPort<actuation::DualGripperState>* state_;
  runtime::OutputPort<InteractionMatrix>* matrix_;
  runtime::Param<std::string> method_, deficiency_;
  runtime::Param<std::int64_t> window_, max_window_, min_pairs_;
  runtime::Param<double> length_scale_, min_rcond_, tikhonov_, min_motion_, beta_;
  dlo::RestParameters rest_parameters_;

  std::unique_ptr<dlo::InteractionEstimator> est_;
  std::unique_ptr<dlo::RestDetector> rest_;
  dlo::AwaitCoverage<ShapeFeatures> waiting_;
  dlo::PairTracker tracker_;
  std::string reason_;
  double last_error_ = 0.0, last_error_rel_ = 0.0, prediction_sum_ = 0.0;
  std::uint64_t predictions_ = 0, resets_ = 0, invalid_features_ = 0, bad_states_ = 0;
  bool was_valid_ = false;
  dlo::EstimatorMode last_mode_ = dlo::EstimatorMode::kInitialising;
};

}  // namespace pliant::estimation

PLIANT_REGISTER_COMPONENT(pliant::estimation::InteractionMatrixComponent, "interaction_matrix",
                          "Receding-window (ch. 4.3) or Broyden estimate of the cable's interaction matrix")
