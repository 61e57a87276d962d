// needle_steering: closes the needle insertion loop with the IO-linearising steering law
// (steering_law.hpp, seed 000 ch. VI). Wiring contract: docs/needle_insertion.md.
//
// Every 1/rate s (deployment clock):
//   - done (stop rule fired earlier)           -> zero command, phase DONE (latched);
//   - stop engaged on pliant/stop              -> zero command, phase HOLDING;
//   - no estimate yet                          -> zero command, phase WAITING;
//   - estimate stale (older than max_age)      -> zero command, phase HOLDING;
//   - estimate with NaN/inf (or the law rejects it) -> zero command, HOLDING, counted;
//   - else law.step(q_est, curvature, depth)   -> saturated (u1, u2); a stop -> DONE.
// A status sample goes out with every command. Phase changes are logged once each.
#include <algorithm>
#include <cmath>
#include <optional>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "actuation/needle_steering/steering_law.hpp"
#include "pliant/idl/actuation_traits.hpp"
#include "pliant/idl/estimation_traits.hpp"
#include "estimation/curvature_fit/calibration_record.hpp"
#include "pliant/runtime/main.hpp"

namespace pliant::actuation {

namespace {

const char* phase_name(SteeringPhase p) {
  switch (p) {
    case STEERING_WAITING: return "WAITING";
    case STEERING_INSERTING: return "INSERTING";
    case STEERING_HOLDING: return "HOLDING";
    case STEERING_DONE: return "DONE";
  }
  return "?";
}

}  // namespace

class NeedleSteeringComponent : public runtime::Component {
 public:
  NeedleSteeringComponent() {
    const needle::SteeringOptions d;
    state_ = &declare_input<estimation::NeedleState>("state", "needle/state",
                                                      "estimated needle tip state (task frame), e.g. the EKF");
    unit_ = &declare_input<InsertionUnitState>("unit_state", "needle/unit_state",
                                               "insertion unit readback: inserted length for the arc-length limit");
    command_ = &declare_output<InsertionCommand>("command", "needle/command", "insertion unit command (u1, u2)");
    status_ = &declare_output<SteeringStatus>("status", "needle/steering_status",
                                              "controller phase, estimated error, rho, saturation (every cycle)");

    target_ = declare_parameter("target", std::vector<double>{0.0, 0.0, 100.0}, "target tip position, task frame")
                  .range(-1000.0, 1000.0)
                  .unit("mm");
    curvature_ = declare_parameter("curvature", 1.0 / 0.121, "controller's nominal needle curvature kappa_hat")
                     .range(1e-3, 1000.0)
                     .unit("1/m");
    curvature_file_ = declare_parameter("curvature_file", "",
                                        "read the nominal curvature from this calibration record (curvature_fit's "
                                        "calibration_file; it then overrides `curvature`); empty: use `curvature`");
    variant_ = declare_parameter("variant", "nominal", "steering law: nominal (eqs. 6.29-6.30) or robust (6.33-6.46)")
                   .choices({"nominal", "robust"});
    poles_ = declare_parameter("poles", std::vector<double>{80.0, 40.0, 0.5},
                               "closed-loop arc-length poles -c and roots of s^2 + 2 zeta w0 s + w0^2: c w0 (1/m) "
                               "zeta; used unless gains is set (README section 3)");
    gains_ = declare_parameter("gains", std::vector<double>{},
                               "explicit gains k1 k2 k3 (1/m^3 1/m^2 1/m) instead of poles; empty = from poles");
    insertion_speed_ = declare_parameter("insertion_speed", d.insertion_speed, "commanded insertion speed u1")
                           .range(1e-6, 0.1)
                           .unit("m/s");
    max_insertion_speed_ = declare_parameter("max_insertion_speed", d.max_insertion_speed,
                                             "saturation of the insertion command")
                               .range(1e-6, 0.1)
                               .unit("m/s");
    max_rotation_speed_ = declare_parameter("max_rotation_speed", d.max_rotation_speed,
                                            "saturation of the rotation command |u2|; keep it * (1/rate) << pi")
                              .range(1e-3, 100.0)
                              .unit("rad/s");
    rho_min_ = declare_parameter("rho_min", d.rho_min, "guard of the decoupling term |rho|").range(1e-12, 1.0);
    kappa_uncertainty_ = declare_parameter("kappa_uncertainty", d.kappa_uncertainty,
                                           "robust: relative curvature uncertainty bound (< 1)")
                             .range(0.0, 0.99);
    robust_lambda_ = declare_parameter("robust_lambda", d.robust_lambda, "robust: smoothing width of dv (> 0)")
                         .range(1e-9, 1e9);
    q_matched_ = declare_parameter("lyapunov_q_matched", d.lyapunov_q_matched,
                                   "robust: use the matched Q (B'P = K); false: Q = diag(lyapunov_q_diag)");
    q_diag_ = declare_parameter("lyapunov_q_diag",
                                std::vector<double>{d.lyapunov_q_diag[0], d.lyapunov_q_diag[1], d.lyapunov_q_diag[2]},
                                "robust: Q diagonal when lyapunov_q_matched is false")
                  .min(1e-12);
    stop_lead_ = declare_parameter("stop_lead", d.stop_lead, "stop when the predicted arc to closest approach <= this")
                     .range(0.0, 1.0)
                     .unit("m");
    stop_hysteresis_ = declare_parameter("stop_hysteresis", d.stop_hysteresis,
                                         "stop when the estimated error exceeds its minimum by this")
                           .range(0.0, 1.0)
                           .unit("m");
    stop_arming_depth_ = declare_parameter("stop_arming_depth", d.stop_arming_depth,
                                           "the closest-approach and error-rising stops act only past this depth "
                                           "(the estimate's entry transient)")
                             .range(0.0, 1.0)
                             .unit("m");
    stop_window_ = declare_parameter("stop_window", d.stop_window,
                                     "consecutive steps a stop condition must hold (3-5 with a noisy estimate)")
                       .range(1, 10000);
    depth_margin_ = declare_parameter("depth_margin", d.depth_margin, "stop when the tip passes the target depth by this")
                        .range(0.0, 1.0)
                        .unit("m");
    max_arc_length_ = declare_parameter("max_arc_length", d.max_arc_length, "stop above this inserted length")
                          .range(1e-4, 10.0)
                          .unit("m");
    max_age_ = declare_parameter("max_age", 0.25, "state estimate older than this (deployment clock) is stale: hold")
                   .range(1e-3, 60.0)
                   .unit("s");
    rate_ = declare_parameter("rate", 40.0, "control rate").range(1.0, 1000.0).unit("Hz");
    add_periodic("control", rate_, [this] { tick(); });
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
    needle::SteeringOptions o;
    if (!gains_->empty()) {
      PLIANT_THROW_UNLESS(gains_->size() == 3, runtime::ConfigureError,
                          "gains needs 3 numbers k1 k2 k3 (or none, to use poles), got {}", gains_->size());
      o.k1 = (*gains_)[0];
      o.k2 = (*gains_)[1];
      o.k3 = (*gains_)[2];
    } else {
      const auto& p = *poles_;
      PLIANT_THROW_UNLESS(p[0] > 0.0 && p[1] > 0.0 && p[2] > 0.0, runtime::ConfigureError,
                          "poles c w0 zeta must all be > 0, got {} {} {}", p[0], p[1], p[2]);
      o.set_poles(p[0], p[1], p[2]);
    }
    o.insertion_speed = *insertion_speed_;
    o.max_insertion_speed = *max_insertion_speed_;
    o.max_rotation_speed = *max_rotation_speed_;
    o.rho_min = *rho_min_;
    o.robust = *variant_ == "robust";
    o.kappa_uncertainty = *kappa_uncertainty_;
    o.robust_lambda = *robust_lambda_;
    o.lyapunov_q_matched = *q_matched_;
    o.lyapunov_q_diag = Eigen::Vector3d((*q_diag_)[0], (*q_diag_)[1], (*q_diag_)[2]);
    o.stop_lead = *stop_lead_;
    o.stop_hysteresis = *stop_hysteresis_;
    o.stop_arming_depth = *stop_arming_depth_;
    o.stop_window = static_cast<int>(*stop_window_);
    o.depth_margin = *depth_margin_;
    o.max_arc_length = *max_arc_length_;
    std::string why;
    PLIANT_THROW_UNLESS(o.IsValid(&why), runtime::ConfigureError, "steering options: {}", why);
    if (o.insertion_speed > o.max_insertion_speed)
      log().warn("insertion_speed {} m/s above max_insertion_speed {} m/s: saturated", o.insertion_speed,
                 o.max_insertion_speed);
    if (o.max_rotation_speed / *rate_ > 0.5)
      log().warn("max_rotation_speed / rate = {:.2f} rad per step: the bevel may alias (keep it << pi)",
                 o.max_rotation_speed / *rate_);
    target_m_ = Eigen::Vector3d((*target_)[0], (*target_)[1], (*target_)[2]) * 1e-3;
    law_ = std::make_unique<needle::SteeringLaw>(o);
    law_->reset(target_m_);
    log().info("{} law, k = ({:.4g}, {:.4g}, {:.4g}), kappa_hat = {:.4g} 1/m, target ({:.1f}, {:.1f}, {:.1f}) mm, "
               "u1 = {:.2f} mm/s",
               o.robust ? "robust" : "nominal", o.k1, o.k2, o.k3, nominal_curvature(), (*target_)[0], (*target_)[1],
               (*target_)[2], o.insertion_speed * 1e3);
  }

  void on_activate() override {
    // Re-activation starts a fresh insertion only if none finished; a DONE stays DONE.
    if (phase_ != STEERING_DONE) set_phase(STEERING_WAITING, "activated");
  }

  void on_deactivate() override { publish(0.0, 0.0, last_error_, last_rho_, false); }

  void on_finalize() override {
    log().info("finalized: phase {}, {} invalid estimates held, {} stale periods, {} saturated steps", phase_name(phase_),
               invalid_estimates_, stale_periods_, saturated_steps_);
  }

  /// Age of the newest estimate: the later of its arrival and its stamp (a sample stamped
  /// long ago is stale even if it just arrived).
  double state_age() const {
    const double arrival = state_->age_s();
    const std::int64_t stamp = state_->latest().header().stamp_ns();
    if (stamp <= 0) return arrival;
    return std::max(arrival, static_cast<double>(now_ns() - stamp) * 1e-9);
  }

  void tick() {
    if (phase_ == STEERING_DONE) {
      publish(0.0, 0.0, last_error_, last_rho_, false);
      return;
    }
    if (stop_engaged()) {
      hold("stop engaged");
      return;
    }
    if (!state_->has_sample()) {
      set_phase(STEERING_WAITING, "no state estimate yet");
      publish(0.0, 0.0, std::numeric_limits<double>::quiet_NaN(), 0.0, false);
      return;
    }
    if (state_age() > *max_age_) {
      ++stale_periods_;
      hold(fmt::format("state estimate stale (older than {} s)", *max_age_));
      return;
    }
    const auto& s = state_->latest();
    needle::State q;
    for (int i = 0; i < 6; ++i) q[i] = s.q()[static_cast<std::size_t>(i)];
    if (!q.allFinite()) {
      count_invalid("non-finite state estimate");
      return;
    }
    double depth = std::numeric_limits<double>::quiet_NaN();
    if (unit_->has_sample() && !unit_->stale(*max_age_) && std::isfinite(unit_->latest().insertion_depth())) {
      depth = unit_->latest().insertion_depth();
    } else if (std::isfinite(s.insertion_depth())) {
      depth = s.insertion_depth();
    }
    const needle::Command c = law_->step(q, nominal_curvature(), depth);
    last_error_ = c.error;
    last_rho_ = c.rho;
    if (c.stop) {
      set_phase(STEERING_DONE,
                fmt::format("stop rule: {} at estimated error {:.2f} mm (depth {:.1f} mm)",
                            needle::to_string(c.reason), c.error * 1e3, depth * 1e3));
      publish(0.0, 0.0, c.error, c.rho, false);
      return;
    }
    if (c.reason == needle::SteeringReason::kInvalidInput) {
      count_invalid("estimate rejected by the law (|beta| near pi/2 or invalid curvature)");
      return;
    }
    set_phase(STEERING_INSERTING, "closing the loop");
    if (c.saturated) ++saturated_steps_;
    publish(c.u1, c.u2, c.error, c.rho, c.saturated);
  }

  void count_invalid(const std::string& why) {
    ++invalid_estimates_;
    if (invalid_estimates_ == 1 || invalid_estimates_ == 10 || invalid_estimates_ % 100 == 0)
      log().warn("{} (occurrence {}): holding", why, invalid_estimates_);
    hold(why);
  }

  void hold(const std::string& why) {
    set_phase(STEERING_HOLDING, why);
    publish(0.0, 0.0, last_error_, last_rho_, false);
  }

  void set_phase(SteeringPhase p, const std::string& why) {
    if (p == phase_ && why == reason_) return;
    const bool phase_changed = p != phase_;
    phase_ = p;
    reason_ = why;
    if (!phase_changed) return;  // same phase, new reason: status carries it, no log spam
    if (p == STEERING_HOLDING) log().warn("phase HOLDING: {}", why);
    else log().info("phase {}: {}", phase_name(p), why);
  }

  void publish(double u1, double u2, double error, double rho, bool saturated) {
    InsertionCommand cmd;
    cmd.header(make_header("needle_unit"));
    cmd.insertion_speed(u1);
    cmd.rotation_speed(u2);
    cmd.trial(kTrial);
    command_->write(cmd);

    SteeringStatus st;
    st.header(make_header("task"));
    st.phase(phase_);
    common::Vector3 t;
    t.x(target_m_.x());
    t.y(target_m_.y());
    t.z(target_m_.z());
    st.target(t);
    st.estimated_error(error);
    st.rho(rho);
    st.saturated(saturated);
    st.reason(reason_);
    status_->write(st);
  }

  // The bench starts a fresh insertion on a new trial number; steering runs one insertion.
  static constexpr std::uint32_t kTrial = 1;

  runtime::InputPort<estimation::NeedleState>* state_;
  runtime::InputPort<InsertionUnitState>* unit_;
  runtime::OutputPort<InsertionCommand>* command_;
  runtime::OutputPort<SteeringStatus>* status_;
  runtime::Param<std::vector<double>> target_, poles_, gains_, q_diag_;
  runtime::Param<double> curvature_, insertion_speed_, max_insertion_speed_, max_rotation_speed_, rho_min_,
      kappa_uncertainty_, robust_lambda_, stop_lead_, stop_hysteresis_, stop_arming_depth_, depth_margin_, max_arc_length_, max_age_,
      rate_;
  runtime::Param<std::string> curvature_file_;
  std::optional<double> file_kappa_;  // set from curvature_file at configure
  double nominal_curvature() const { return file_kappa_ ? *file_kappa_ : *curvature_; }
  runtime::Param<std::string> variant_;
  runtime::Param<bool> q_matched_;
  runtime::Param<std::int64_t> stop_window_;

  std::unique_ptr<needle::SteeringLaw> law_;
  Eigen::Vector3d target_m_ = Eigen::Vector3d::Zero();
  SteeringPhase phase_ = STEERING_WAITING;
  std::string reason_;
  double last_error_ = std::numeric_limits<double>::quiet_NaN();
  double last_rho_ = 0.0;
  std::uint64_t invalid_estimates_ = 0, stale_periods_ = 0, saturated_steps_ = 0;
};

}  // namespace pliant::actuation

PLIANT_REGISTER_COMPONENT(pliant::actuation::NeedleSteeringComponent, "needle_steering",
                          "Bevel-tip needle steering: IO-linearising law (nominal or robust) from the state estimate")
