// needle_ekf: binds the continuous-discrete needle EKF (ekf.hpp) to the tracker and the
// insertion unit. Each tracker sample is fused at its stamp: predict from the filter time to
// the stamp with the latest unit speeds (u1 = insertion_speed, u2 = rotation_speed), then
// update. The state is published on each accepted update, and at `publish_rate` with a
// prediction to "now" whenever no update was published for a period (consumers then see
// the covariance grow and `updates` stand still). A return of the unit's depth to ~0 starts
// a new trial: the filter restarts. Frames: everything in the task frame of the
// measurements (the filter's "world" frame).
#include <cmath>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

// Include order: the Eigen-using library headers come first. The generated *TypeObject.h
// headers (pulled in by pliant_idl_traits.hpp / the runtime) put `using namespace
// eprosima::fastrtps::types;` at global scope, whose greedy operator==(T, const ReturnCode_t&)
// makes Eigen's internal enum comparisons ambiguous when Eigen is parsed after them.
#include "estimation/needle_ekf/ekf.hpp"
#include "estimation/needle_ekf/ekf_component_logic.hpp"

#include "pliant/idl/actuation_traits.hpp"
#include "pliant/idl/estimation_traits.hpp"
#include "pliant/idl/sensing_traits.hpp"
#include "pliant/idl/registry.hpp"
#include "estimation/curvature_fit/calibration_record.hpp"
#include "pliant/runtime/main.hpp"

namespace pliant::estimation {

namespace ec = ekf_component;

class NeedleEkfComponent : public runtime::Component {
 public:
  NeedleEkfComponent() {
    const NeedleEkfOptions defaults;
    measurement_ = &declare_input<sensing::TrackerMeasurement>("measurement", "tracker/measurement",
                                                               "tracker samples in the task frame (tip position)");
    unit_ = &declare_input<actuation::InsertionUnitState>("unit_state", "needle/unit_state",
                                                          "insertion unit readback: speeds (u1, u2) and depth");
    state_ = &declare_output<NeedleState>("state", "needle/state", "needle tip state estimate in the task frame");

    curvature_ = declare_parameter("curvature", 1.0 / 0.121, "nominal needle curvature kappa used by the process model")
                     .range(0.0, 1000.0)
                     .unit("1/m");
    curvature_file_ = declare_parameter("curvature_file", "",
                                        "read the nominal curvature from this calibration record (curvature_fit's "
                                        "calibration_file; it then overrides `curvature`); empty: use `curvature`");
    noise_profile_ = declare_parameter("noise_profile", "spec",
                                       "measurement noise R: spec = Aurora specification 1 mm / 0.5 deg, paper = "
                                       "the dissertation's simulations 3 mm / 1.5 deg")
                         .choices({"spec", "paper"});
    coil_offset_ = declare_parameter("coil_offset", 0.0,
                                     "sensor coil centre this far of shaft behind the tip; the tracker reports the "
                                     "tip extrapolated along the coil axis (its tip_offset: keep them equal)")
                       .range(0.0, 0.05)
                       .unit("m");
    curvature_state_ = declare_parameter("curvature_state", defaults.estimate_curvature,
                                         "estimate the relative curvature error as a 7th state (random constant per "
                                         "insertion; needle_ekf README). false: the dissertation's 6-state filter");
    curvature_sd_ = declare_parameter("curvature_sd", defaults.curvature_sd,
                                      "curvature_state: prior SD of the relative curvature error at every (re)start; "
                                      "default the trial-to-trial radius spread 0.35 / 12.1 cm")
                        .range(1e-6, 0.99);
    curvature_psd_ = declare_parameter("curvature_psd", defaults.curvature_psd,
                                       "curvature_state: random walk of the relative curvature error, variance per "
                                       "metre inserted (0: constant per insertion, a uniform medium)")
                         .min(0.0)
                         .unit("1/m");
    q_diag_ = declare_parameter("process_noise",
                                std::vector<double>(defaults.q_diag.data(), defaults.q_diag.data() + 6),
                                "process noise PSD diagonal Q: x y z (m^2/s), alpha beta gamma (rad^2/s); default "
                                "sized for ~1 mm/s insertion (needle_ekf README), scale the angles with speed")
                  .min(1e-30)  // > 0: P must stay positive definite
                  .unit("m^2/s, rad^2/s");
    p0_diag_ = declare_parameter("initial_covariance",
                                 std::vector<double>(defaults.p0_diag.data(), defaults.p0_diag.data() + 6),
                                 "initial covariance diagonal P0: x y z (m^2), alpha beta gamma (rad^2); default "
                                 "(1 mm)^2, (1 deg)^2, (1 deg)^2, (10 deg)^2")
                   .min(1e-30)
                   .unit("m^2, rad^2");
    initial_state_ = declare_parameter("initial_state", std::vector<double>(6, 0.0),
                                       "initial state x y z (mm), alpha beta gamma (deg) in the task frame; zero is the "
                                       "entry pose (the paper's experiments start near 0 0 0 3 5 5). With "
                                       "init_from_first_measurement only gamma (roll, not measured) is used");
    init_from_first_ = declare_parameter("init_from_first_measurement", true,
                                         "start (and restart, on a new trial) from the first valid measurement's "
                                         "position and axis instead of initial_state");
    publish_rate_ = declare_parameter("publish_rate", 10.0,
                                      "rate of prediction-only states while no update is published")
                        .range(0.1, 1000.0)
                        .unit("Hz");
    unit_timeout_ = declare_parameter("unit_state_timeout", 0.5,
                                      "unit readback older than this is not used for prediction (speeds taken as 0)")
                        .min(0.0)
                        .unit("s");
    gate_probability_ = declare_parameter("gate_probability", defaults.gate_probability,
                                          "chi-square innovation gate probability (1 disables the gate)")
                            .range(0.5, 1.0);
    max_rejections_ = declare_parameter("max_consecutive_rejections", 40,
                                        "restart the filter from the measurement after this many rejected samples "
                                        "in a row (the filter lost the needle); 0 = never")
                          .min(0);
    add_on_sample("fuse", *measurement_, [this](const sensing::TrackerMeasurement& m) { on_measurement(m); });
    add_on_sample("unit", *unit_, [this](const actuation::InsertionUnitState& u) { on_unit_state(u); });
    add_periodic("publish", publish_rate_, [this] { on_tick(); });
  }

 private:
  void on_configure() override {
    file_kappa_.reset();
    if (!curvature_file_->empty()) {
      const auto loaded = curvature_fit::load_curvature_record(*curvature_file_);
      file_kappa_ = loaded.record.curvature;
      log().info("{}", loaded.summary);
      if (!loaded.warning.empty()) log().warn("{}", loaded.warning);
    }
    NeedleEkfOptions o;
    const auto profile = ec::noise_profile(*noise_profile_);
    PLIANT_THROW_UNLESS(profile.has_value(), runtime::ConfigureError, "noise_profile '{}' is not spec or paper",
                        *noise_profile_);
    o.position_sigma_m = profile->position_sigma_m;
    o.coil_offset = *coil_offset_;
    o.axis_sigma_rad = profile->axis_sigma_rad;
    o.angle_sigma_rad = profile->axis_sigma_rad;
    const auto q = ec::positive_diagonal(*q_diag_);
    PLIANT_THROW_UNLESS(q.has_value(), runtime::ConfigureError, "process_noise needs 6 finite values > 0");
    const auto p0 = ec::positive_diagonal(*p0_diag_);
    PLIANT_THROW_UNLESS(p0.has_value(), runtime::ConfigureError, "initial_covariance needs 6 finite values > 0");
    o.q_diag = *q;
    o.estimate_curvature = *curvature_state_;
    o.curvature_sd = *curvature_sd_;
    o.curvature_psd = *curvature_psd_;
    o.p0_diag = *p0;
    o.gate_enabled = *gate_probability_ < 1.0;
    if (o.gate_enabled) o.gate_probability = *gate_probability_;
    std::string why;
    PLIANT_THROW_UNLESS(o.IsValid(&why), runtime::ConfigureError, "invalid filter options: {}", why);
    ekf_.emplace(o);
    initialised_ = false;
    log().info("needle EKF: kappa {:.4g} 1/m (r = {:.1f} mm){}, R = {} ({} mm, {} deg), gate {}", nominal_curvature(),
               1e3 / nominal_curvature(),
               o.estimate_curvature ? fmt::format(", estimated (prior SD {:.1f} %)", 100.0 * o.curvature_sd)
                                    : std::string(", fixed"),
               *noise_profile_, o.position_sigma_m * 1e3, o.axis_sigma_rad / kDegToRad,
               o.gate_enabled ? fmt::format("p = {}", o.gate_probability) : std::string("off"));
  }

  void on_unit_state(const actuation::InsertionUnitState& u) {
    const bool new_trial = reset_detector_.update(u.insertion_depth());
    if (new_trial) {
      odometry_.clear();
      odometry_track_.clear();
    }
    if (!odometry_.add(static_cast<double>(u.header().stamp_ns()) * 1e-9, u.insertion_depth(), u.rotation_angle())) {
      ++odometry_drops_;
      if (ec::log_this_occurrence(odometry_drops_))
        log().warn("unit_state out of order or non-finite: not used for odometry ({} so far)", odometry_drops_);
    }
    if (new_trial && initialised_) {
      initialised_ = false;
      ++trials_;
      log().info("insertion depth back to {:.2f} mm: new trial {}, filter restarts", u.insertion_depth() * 1e3,
                 trials_);
      return;
    }
    // Without measurements (tracker gone, respawning) the filter would otherwise be predicted
    // over the whole gap at the last speeds only: with the bevel rotating under control, the
    // roll it comes back with is wrong and the first measurements are all gated out. Follow
    // the unit's speed history instead, kept kFollowLag behind so that a measurement still
    // in flight is not older than the filter time.
    constexpr std::int64_t kFollowGap = 100'000'000;  // ns without a measurement
    constexpr std::int64_t kFollowLag = 50'000'000;   // ns
    const std::int64_t target = u.header().stamp_ns() - kFollowLag;
    if (initialised_ && u.header().stamp_ns() - filter_ns_ > kFollowGap && target > filter_ns_) {
      if (predict(*ekf_, filter_ns_, target, true)) filter_ns_ = target;
    }
  }

  /// Starts the filter at stamp `t_ns` from q0 (P0 from the options).
  void start(const State& q0, std::int64_t t_ns, const char* why) {
    if (!ekf_->reset(q0)) {
      log().error("filter restart refused: q0 not finite");
      return;
    }
    initialised_ = true;
    filter_ns_ = t_ns;
    odometry_track_.clear();
    log().info("filter {} at q = [{:.2f} {:.2f} {:.2f} mm, {:.2f} {:.2f} {:.2f} deg]", why, q0[0] * 1e3, q0[1] * 1e3,
               q0[2] * 1e3, q0[3] / kDegToRad, q0[4] / kDegToRad, q0[5] / kDegToRad);
  }

  State initial_state() const { return ec::state_from_parameter(*initial_state_); }

  void on_measurement(const sensing::TrackerMeasurement& m) {
    const auto& p = m.position();
    const auto& a = m.axis();
    const Eigen::Vector3d pos(p.x(), p.y(), p.z());
    const Eigen::Vector3d axis(a.x(), a.y(), a.z());
    if (m.status() != sensing::TOOL_OK) {
      ++missing_;
      if (ec::log_this_occurrence(missing_))
        log().warn("tracker sample without a pose (status {}): {} so far", static_cast<int>(m.status()), missing_);
      return;
    }
    if (!pos.allFinite() || !axis.allFinite()) {
      ++non_finite_;
      if (ec::log_this_occurrence(non_finite_))
        log().warn("tracker sample marked OK holds NaN/Inf: dropped ({} so far)", non_finite_);
      return;
    }
    const std::int64_t stamp = m.header().stamp_ns();
    const ec::StepPlan plan = ec::plan_measurement(initialised_, filter_ns_, stamp, ekf_->options().max_prediction_s);
    switch (plan.action) {
      case ec::StepAction::kInitialise:
      case ec::StepAction::kReinitialise:
        if (plan.action == ec::StepAction::kReinitialise)
          log().warn("{:.1f} s since the last filter time: restarting from the measurement", plan.dt_s);
        if (*init_from_first_) {
          start(ec::state_from_position_axis(pos, axis, initial_state()[5]), stamp, "started from the measurement");
          publish(*ekf_, stamp, 0.0);
          return;
        }
        start(initial_state(), stamp, "started from initial_state");
        break;  // and fuse this sample
      case ec::StepAction::kDropOutOfOrder:
        ++out_of_order_;
        if (ec::log_this_occurrence(out_of_order_))
          log().warn("tracker sample {:.1f} ms older than the filter time: dropped ({} so far)", -plan.dt_s * 1e3,
                     out_of_order_);
        return;
      case ec::StepAction::kPredictUpdate:
        break;
    }
    if (!predict(*ekf_, filter_ns_, stamp, true)) return;
    filter_ns_ = stamp;

    Measurement z;
    if (m.five_dof()) {
      z = Measurement::PositionAxis(pos, axis);
    } else {
      const auto& o = m.orientation();
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.linear() = Eigen::Quaterniond(o.w(), o.x(), o.y(), o.z()).normalized().toRotationMatrix();
      T.translation() = pos;
      z = Measurement::PositionEuler(pos, needle::state_from_pose(T, ekf_->state()).tail<3>());
    }
    const UpdateResult r = ekf_->update(z);
    if (r.accepted) {
      last_nis_ = r.nis;
      publish(*ekf_, stamp, r.nis);
      return;
    }
    const auto& c = ekf_->counters();
    if (ec::log_this_occurrence(c.rejected_total()))
      log().warn("measurement rejected ({}, NIS {:.1f}): {} rejected so far", to_string(r.reason), r.nis,
                 c.rejected_total());
    if (*max_rejections_ > 0 && c.consecutive_rejections >= static_cast<std::uint64_t>(*max_rejections_)) {
      log().warn("{} measurements rejected in a row: the filter lost the needle, restarting",
                 c.consecutive_rejections);
      if (*init_from_first_) start(ec::state_from_position_axis(pos, axis, ekf_->state()[5]), stamp, "restarted");
      else start(initial_state(), stamp, "restarted");
    }
  }

  /// Predicts `f` from from_ns to to_ns: with the mean speeds of the encoder-position
  /// increments over that interval when the readbacks cover it (starting where the last
  /// committed prediction ended: ec::OdometryTrack), else with the latest readback speeds
  /// (zero when stale). commit: `f` is the filter itself, not a copy. False if refused.
  bool predict(NeedleEkf& f, std::int64_t from_ns, std::int64_t to_ns, bool commit) {
    const double dt = static_cast<double>(to_ns - from_ns) * 1e-9;
    if (dt <= 0.0) return true;
    const bool has_unit = unit_->has_sample();
    const ec::Speeds readback = ec::speeds_for_prediction(has_unit, unit_->age_s(), *unit_timeout_,
                                                          has_unit ? unit_->latest().insertion_speed() : 0.0,
                                                          has_unit ? unit_->latest().rotation_speed() : 0.0);
    const ec::PredictionSpeeds u = ec::prediction_speeds(odometry_track_, odometry_, static_cast<double>(from_ns) * 1e-9,
                                                         static_cast<double>(to_ns) * 1e-9, commit, readback);
    if (!u.from_odometry && readback.stale) {
      ++stale_unit_;
      if (ec::log_this_occurrence(stale_unit_))
        log().warn("no fresh unit_state (age {:.2f} s): predicting with zero speeds ({} times)", unit_->age_s(),
                   stale_unit_);
    }
    const PredictStatus s = f.predict(u.u1, u.u2, nominal_curvature(), dt);
    if (s != PredictStatus::kOk) {
      ++predict_failures_;
      if (ec::log_this_occurrence(predict_failures_))
        log().warn("prediction by {:.3f} s: {} ({} so far)", dt, to_string(s), predict_failures_);
    }
    return s != PredictStatus::kInvalidInput;
  }

  void on_tick() {
    const std::int64_t now = now_ns();
    if (!initialised_) {
      if (!*init_from_first_ && clock().has_started()) start(initial_state(), now, "started from initial_state");
      if (!initialised_) return;
    }
    const double period_ns = 1e9 / *publish_rate_;
    if (published_ && static_cast<double>(now - last_publish_ns_) < period_ns) return;
    // Prediction-only state, on a copy: later (slightly older) measurements must still fuse.
    NeedleEkf copy = *ekf_;
    std::int64_t stamp = filter_ns_;
    if (now > filter_ns_ && predict(copy, filter_ns_, now, false)) stamp = now;
    publish(copy, stamp, last_nis_);
  }

  void publish(const NeedleEkf& f, std::int64_t stamp_ns, double nis) {
    NeedleState s;
    s.header(make_header("task"));
    s.header().stamp_ns(stamp_ns);
    const State& q = f.state();
    for (int i = 0; i < 6; ++i) s.q()[i] = q[i];
    ec::pack_row_major(f.covariance(), s.covariance().data());
    s.curvature(nominal_curvature() * f.curvature_scale());  // the estimate with curvature_state
    s.insertion_depth(unit_->has_sample() ? unit_->latest().insertion_depth() : 0.0);
    s.nis(nis);
    const auto& c = f.counters();
    s.updates(static_cast<std::uint32_t>(c.updates_accepted));
    s.rejected(static_cast<std::uint32_t>(c.rejected_total() + missing_ + non_finite_ + out_of_order_));
    state_->write(s);
    published_ = true;
    last_publish_ns_ = now_ns();
  }

  runtime::InputPort<sensing::TrackerMeasurement>* measurement_;
  runtime::InputPort<actuation::InsertionUnitState>* unit_;
  runtime::OutputPort<NeedleState>* state_;
  runtime::Param<double> curvature_;
  runtime::Param<std::string> curvature_file_;
  std::optional<double> file_kappa_;  // set from curvature_file at configure
  double nominal_curvature() const { return file_kappa_ ? *file_kappa_ : *curvature_; }
  runtime::Param<std::string> noise_profile_;
  runtime::Param<std::vector<double>> q_diag_;
  runtime::Param<bool> curvature_state_;
  runtime::Param<double> curvature_sd_;
  runtime::Param<double> curvature_psd_;
  runtime::Param<std::vector<double>> p0_diag_;
  runtime::Param<std::vector<double>> initial_state_;
  runtime::Param<bool> init_from_first_;
  runtime::Param<double> publish_rate_;
  runtime::Param<double> unit_timeout_;
  runtime::Param<double> coil_offset_;
  runtime::Param<double> gate_probability_;
  runtime::Param<std::int64_t> max_rejections_;

  std::optional<NeedleEkf> ekf_;
  bool initialised_ = false;
  std::int64_t filter_ns_ = 0;
  double last_nis_ = 0.0;
  bool published_ = false;
  std::int64_t last_publish_ns_ = 0;
  ec::DepthResetDetector reset_detector_;
  std::uint64_t trials_ = 0;
  ec::EncoderOdometry odometry_;
  ec::OdometryTrack odometry_track_;
  std::uint64_t odometry_drops_ = 0;
  std::uint64_t missing_ = 0, non_finite_ = 0, out_of_order_ = 0, stale_unit_ = 0, predict_failures_ = 0;
};

}  // namespace pliant::estimation

PLIANT_REGISTER_COMPONENT(pliant::estimation::NeedleEkfComponent, "needle_ekf",
                          "Needle tip pose EKF (seed 000 app. C) from tracker samples and unit speeds")
