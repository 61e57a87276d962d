// shape_features: contour -> shape feature vector (Fourier, eqs. 4.2-4.7, or learned PCA
// subspace, ch. 5), for the current contour and for the target contour. Wiring contract:
// docs/dlo_shape_servo.md; model and choices: README.md.
//
// On each contour sample:
//   - not OK (NOT_FOUND / AMBIGUOUS / REJECTED / malformed): publishes features with valid =
//     false and the reason (the servo holds on invalid features); counted, logged 1st/10th/100th;
//   - fourier: least-squares fit, reconstruction error, average shape error to the target;
//   - learned: while no model exists, valid = false ("learning"); the features of the current
//     model go out at once (at a rest they close the interaction matrix's pair); the contour
//     then waits for a gripper state at least as new (dlo::AwaitCoverage, rest_pairs.hpp: the
//     frame's contour usually overtakes that state) and, if it is a rest sample (gripper state
//     stationary, README section 4), is added to the learned model; if that re-learns, the
//     target features and the features of the same contour are published again in the new
//     model (model_version, transition T; stamped with the contour's frame).
// On the target contour: its features (again after each re-learn), on the latched topic.
#include <cmath>
#include <limits>
#include <memory>
#include <string>

#include "estimation/shape_features/rest_parameters.hpp"
#include "estimation/interaction_matrix/rest_pairs.hpp"
#include "estimation/shape_features/dlo_conversions.hpp"
#include "estimation/shape_features/fourier_features.hpp"
#include "estimation/shape_features/learned_features.hpp"
#include "pliant/idl/dlo_traits.hpp"
#include "pliant/idl/shape_servo_traits.hpp"
#include "pliant/runtime/main.hpp"

namespace pliant::estimation {

class ShapeFeaturesComponent : public runtime::Component {
 public:
  ShapeFeaturesComponent() {
    const dlo::LearnedOptions ld;
    contour_ = &declare_input<sensing::Contour2D>("contour", "dlo/contour", "ordered cable contour (px)");
    target_in_ = &declare_input<sensing::Contour2D>("target_contour", "dlo/target_contour",
                                                 "target contour (px), e.g. rendered by the bench", "latched");
    state_ = &declare_input<actuation::DualGripperState>(
        "gripper_state", "dlo/gripper_state", "gripper readback: rest detection for the learned model");
    features_ = &declare_output<ShapeFeatures>("features", "dlo/features", "features of every contour");
    target_features_ = &declare_output<ShapeFeatures>("target_features", "dlo/target_features",
                                                      "features of the target contour (current model)", "latched");

    kind_ = declare_parameter("kind", "fourier", "feature type: fourier (eqs. 4.2-4.7) or learned (ch. 5 PCA)")
                .choices({"fourier", "learned"});
    order_ = declare_parameter("order", 4, "Fourier order N (4N+2 features)").range(1, 50);
    basis_ = declare_parameter("fourier_basis", "orthonormal",
                               "coefficients (eq. 4.3 as printed) or orthonormal (same fit, Q^T coordinates; README)")
                 .choices({"coefficients", "orthonormal"});
    min_rcond_ = declare_parameter("fourier_min_rcond", 1e-8, "rank test of G: accept if sigma_min/sigma_max >= this")
                     .range(1e-15, 0.5);
    ev_ = declare_parameter("explained_variance", ld.explained_variance,
                            "learned: subspace dimension k = smallest with Upsilon(k) >= this")
              .range(1e-3, 1.0);
    kmin_ = declare_parameter("min_dimension", ld.min_dimension, "learned: k >= this").range(1, 100);
    kmax_ = declare_parameter("max_dimension", ld.max_dimension, "learned: k <= this").range(1, 100);
    window_ = declare_parameter("window", ld.window, "learned: nominal pairs in the data window").range(1, 1000);
    max_window_ = declare_parameter("max_window", ld.max_window, "learned: pairs kept for extension").range(1, 10000);
    min_pairs_ = declare_parameter("min_pairs", ld.min_pairs, "learned: pairs before the first model").range(1, 1000);
    window_rcond_ = declare_parameter("window_min_rcond", ld.min_rcond, "learned: rank test of the window's motions")
                        .range(1e-9, 0.99);
    length_scale_ = declare_parameter("length_scale", ld.length_scale, "translation scale (the cable length)")
                        .range(1e-3, 100.0)
                        .unit("m");
    min_motion_ = declare_parameter("min_motion", ld.min_motion,
                                    "learned: scaled motion below which a rest contour is not kept")
                      .range(0.0, 1.0);
    adapt_ = declare_parameter("adapt", ld.adapt, "learned: re-learn the subspace at every kept rest contour");
    rest_parameters_.declare([this](auto&&... a) { return declare_parameter(std::forward<decltype(a)>(a)...); });
    add_on_sample("contour", *contour_, [this](const sensing::Contour2D& c) { on_contour(c); });
    add_on_sample("target_contour", *target_in_, [this](const sensing::Contour2D& c) { on_target(c); });
    add_on_sample("gripper_state", *state_, [this](const actuation::DualGripperState& s) {
      rest_->add_state(s.header().stamp_ns(), dlo::pose_from_msg(s));
      waiting_.release(*rest_, [this](const RestCandidate& r) { learn_at_rest(r); });
    });
  }

 private:
  /// A current contour waiting for the rest test (learned features).
  struct RestCandidate {
    sensing::Contour2D msg;
    dlo::Contour c;  // resampled
  };

  void on_configure() override {
    learned_mode_ = *kind_ == "learned";
    dlo::FourierOptions fo;
    fo.order = static_cast<int>(*order_);
    fo.min_rcond = *min_rcond_;
    fo.orthonormal = *basis_ == "orthonormal";
    std::string why;
    PLIANT_THROW_UNLESS(fo.IsValid(&why), runtime::ConfigureError, "fourier options: {}", why);
    fourier_ = std::make_unique<dlo::FourierFeatures>(fo);
    dlo::LearnedOptions lo;
    lo.explained_variance = *ev_;
    lo.min_dimension = static_cast<int>(*kmin_);
    lo.max_dimension = static_cast<int>(*kmax_);
    lo.window = static_cast<int>(*window_);
    lo.max_window = static_cast<int>(*max_window_);
    lo.min_pairs = static_cast<int>(*min_pairs_);
    lo.min_rcond = *window_rcond_;
    lo.length_scale = *length_scale_;
    lo.min_motion = *min_motion_;
    lo.adapt = *adapt_;
    PLIANT_THROW_UNLESS(lo.IsValid(&why), runtime::ConfigureError, "learned options: {}", why);
    learned_ = std::make_unique<dlo::LearnedFeatures>(lo);
    const dlo::RestOptions ro = rest_parameters_.options();
    PLIANT_THROW_UNLESS(ro.IsValid(&why), runtime::ConfigureError, "rest options: {}", why);
    rest_ = std::make_unique<dlo::RestDetector>(ro);
    waiting_.clear();
    log().info("{} features{}", *kind_,
               learned_mode_ ? fmt::format(" (explained variance {}, k in [{}, {}])", *ev_, *kmin_, *kmax_)
                             : fmt::format(" of order {} ({} values, {} basis)", *order_, 4 * *order_ + 2, *basis_));
  }

  void on_finalize() override {
    log().info("finalized: {} contours, {} invalid, {} fit failures, learned model version {} (k = {}), {} contours "
               "dropped waiting for a gripper state",
               contours_, invalid_, fit_failures_, learned_->version(), learned_->dimension(), waiting_.dropped());
  }

  ShapeFeatures base(const common::Header& src_header, std::uint64_t source_seq) const {
    ShapeFeatures f;
    common::Header h = src_header;  // stamp of the source frame; seq set by the port
    f.header(h);
    f.kind(learned_mode_ ? SHAPE_FEATURES_LEARNED : SHAPE_FEATURES_FOURIER);
    f.order(learned_mode_ ? static_cast<std::uint32_t>(learned_->dimension()) : static_cast<std::uint32_t>(*order_));
    f.valid(false);
    f.contour_ok(false);
    f.reconstruction_error_px(std::numeric_limits<double>::quiet_NaN());
    f.shape_error_px(std::numeric_limits<double>::quiet_NaN());
    f.explained_variance(learned_mode_ ? learned_->explained_variance() : 1.0);
    f.model_version(learned_mode_ ? learned_->version() : 0);
    f.previous_model_version(learned_mode_ ? learned_->previous_version() : 0);
    if (learned_mode_ && learned_->transition().size() > 0) {
      const Eigen::MatrixXd& T = learned_->transition();
      std::vector<double> t(static_cast<std::size_t>(T.size()));
      for (Eigen::Index i = 0; i < T.rows(); ++i)
        for (Eigen::Index j = 0; j < T.cols(); ++j) t[static_cast<std::size_t>(i * T.cols() + j)] = T(i, j);
      f.transition(std::move(t));
    }
    f.source_seq(source_seq);
    return f;
  }

  /// Features of a contour in the current model; false with *why if none can be computed.
  bool compute(const dlo::Contour& c, ShapeFeatures* f, std::string* why) {
    try {
      if (!learned_mode_) {
        const dlo::FourierFit fit = fourier_->fit(c);
        f->values(dlo::to_std(fit.s));
        f->reconstruction_error_px(fit.reconstruction_error_px);
      } else {
        if (!learned_->ready()) {
          *why = "learning the subspace: " + learned_->last_reason();
          return false;
        }
        f->values(dlo::to_std(learned_->project(c)));
        f->reconstruction_error_px(learned_->reconstruction_error(c));
      }
    } catch (const std::exception& e) {
      ++fit_failures_;
      *why = e.what();
      return false;
    }
    f->contour_points(static_cast<std::uint32_t>(c.rows()));
    f->valid(true);
    return true;
  }

  void publish_contour_features(const sensing::Contour2D& msg, const dlo::Contour& c) {
    ShapeFeatures f = base(msg.header(), msg.header().seq());
    f.contour_ok(true);
    std::string why;
    if (!compute(c, &f, &why)) {
      f.reason(why);
    } else if (have_target_ && target_.rows() == c.rows()) {
      f.shape_error_px(dlo::average_shape_error(c, target_));
    }
    features_->write(f);
  }

  void on_contour(const sensing::Contour2D& msg) {
    ++contours_;
    dlo::Contour c;
    std::string why;
    if (!dlo::contour_from_msg(msg, &c, &why)) {
      ++invalid_;
      if (invalid_ == 1 || invalid_ == 10 || invalid_ % 100 == 0)
        log().warn("invalid contour (occurrence {}): {}", invalid_, why);
      ShapeFeatures f = base(msg.header(), msg.header().seq());
      f.reason(why);
      features_->write(f);
      return;
    }
    c = dlo::resample_arc_length(c, static_cast<int>(c.rows()));  // image arc length (contour.hpp)
    publish_contour_features(msg, c);
    if (!learned_mode_) return;
    if (waiting_.offer(msg.header().stamp_ns(), RestCandidate{msg, c}, *rest_,
                       [this](const RestCandidate& r) { learn_at_rest(r); }) &&
        (waiting_.dropped() == 1 || waiting_.dropped() % 100 == 0))
      log().warn("contours dropped before the rest test ({} so far): no gripper state as new as {} waiting frames",
                 waiting_.dropped(), waiting_.waiting());
  }

  /// A contour covered by the gripper states seen: a rest sample feeds the learned model.
  void learn_at_rest(const RestCandidate& r) {
    const sensing::Contour2D& msg = r.msg;
    const dlo::Contour& c = r.c;
    const auto pose = rest_->rest_pose_at(msg.header().stamp_ns());
    if (!pose) return;
    bool relearned = false;
    try {
      relearned = learned_->add_sample(c, *pose);
    } catch (const std::exception& e) {
      log().warn("learned model reset: {}", e.what());
      learned_->reset();
      return;
    }
    if (!relearned) return;
    if (learned_->version() == 1 || learned_->version() % 10 == 0)
      log().info("learned subspace version {}: k = {}, Upsilon(k) = {:.6f} over {} pairs", learned_->version(),
                 learned_->dimension(), learned_->explained_variance(), learned_->window_used());
    publish_target();
    publish_contour_features(msg, c);  // same rest contour in the new model: the new reference
  }

  void on_target(const sensing::Contour2D& msg) {
    std::string why;
    dlo::Contour c;
    if (!dlo::contour_from_msg(msg, &c, &why)) {
      log().warn("target contour unusable: {}", why);
      return;
    }
    target_ = dlo::resample_arc_length(c, static_cast<int>(c.rows()));  // same parametrisation as contours
    target_header_ = msg.header();
    have_target_ = true;
    log().info("target contour: {} points", c.rows());
    publish_target();
  }

  void publish_target() {
    if (!have_target_) return;
    ShapeFeatures f = base(target_header_, target_header_.seq());
    f.contour_ok(true);
    std::string why;
    if (!compute(target_, &f, &why)) f.reason(why);
    else f.shape_error_px(0.0);
    target_features_->write(f);
  }

  runtime::InputPort<sensing::Contour2D>* contour_;
  runtime::InputPort<sensing::Contour2D>* target_in_;
  runtime::InputPort<actuation::DualGripperState>* state_;
  runtime::OutputPort<ShapeFeatures>* features_;
  runtime::OutputPort<ShapeFeatures>* target_features_;
  runtime::Param<std::string> kind_, basis_;
  runtime::Param<std::int64_t> order_, kmin_, kmax_, window_, max_window_, min_pairs_;
  runtime::Param<double> min_rcond_, ev_, window_rcond_, length_scale_, min_motion_;
  dlo::RestParameters rest_parameters_;
  runtime::Param<bool> adapt_;

  bool learned_mode_ = false;
  std::unique_ptr<dlo::FourierFeatures> fourier_;
  std::unique_ptr<dlo::LearnedFeatures> learned_;
  std::unique_ptr<dlo::RestDetector> rest_;
  dlo::AwaitCoverage<RestCandidate> waiting_;
  dlo::Contour target_;
  common::Header target_header_;
  bool have_target_ = false;
  std::uint64_t contours_ = 0, invalid_ = 0, fit_failures_ = 0;
};

}  // namespace pliant::estimation

PLIANT_REGISTER_COMPONENT(pliant::estimation::ShapeFeaturesComponent, "shape_features",
                          "Cable contour -> Fourier (eqs. 4.2-4.7) or learned (ch. 5) shape features")
