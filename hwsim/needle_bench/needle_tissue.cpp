#include "hwsim/needle_bench/needle_tissue.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace pliant::hwsim {
namespace {

bool fail(std::string* why, const std::string& text) {
  if (why) *why = text;
  return false;
}

bool finite_positive(double v) { return std::isfinite(v) && v > 0.0; }

}  // namespace

bool InsertionUnitLimits::IsValid(std::string* why) const {
  if (!finite_positive(max_insertion_speed)) return fail(why, "max_insertion_speed must be > 0");
  if (!finite_positive(max_rotation_speed)) return fail(why, "max_rotation_speed must be > 0");
  if (!finite_positive(max_insertion_accel)) return fail(why, "max_insertion_accel must be > 0");
  if (!finite_positive(max_rotation_accel)) return fail(why, "max_rotation_accel must be > 0");
  if (!finite_positive(travel)) return fail(why, "travel must be > 0");
  if (!finite_positive(depth_resolution)) return fail(why, "depth_resolution must be > 0");
  if (!finite_positive(angle_resolution)) return fail(why, "angle_resolution must be > 0");
  return true;
}

TissueEffects TissueEffects::none() {
  TissueEffects e;
  e.torsion_deadband = e.torsion_windup_per_m = 0.0;
  e.curvature_depth_gradient = e.curvature_speed_exponent = e.curvature_engage_length = 0.0;
  e.drift_slope_sd = 0.0;
  e.slip = 0.0;
  return e;
}

bool TissueEffects::IsValid(std::string* why) const {
  auto nonneg = [](double v) { return std::isfinite(v) && v >= 0.0; };
  if (!nonneg(torsion_deadband) || torsion_deadband > M_PI) return fail(why, "torsion_deadband must be in [0, pi] rad");
  if (!nonneg(torsion_windup_per_m) || torsion_windup_per_m > 100.0)
    return fail(why, "torsion_windup_per_m must be in [0, 100] rad/m");
  if (!(std::isfinite(curvature_depth_gradient) && std::abs(curvature_depth_gradient) <= 3.0))
    return fail(why, "curvature_depth_gradient must be in [-3, 3] 1/m (kappa stays positive over 0.2 m)");
  if (!(std::isfinite(curvature_speed_exponent) && std::abs(curvature_speed_exponent) <= 1.0))
    return fail(why, "curvature_speed_exponent must be in [-1, 1]");
  if (!finite_positive(curvature_reference_speed)) return fail(why, "curvature_reference_speed must be > 0 m/s");
  if (!nonneg(curvature_engage_length) || curvature_engage_length > 0.05)
    return fail(why, "curvature_engage_length must be in [0, 0.05] m");
  if (!nonneg(drift_slope_sd) || drift_slope_sd > 0.1) return fail(why, "drift_slope_sd must be in [0, 0.1] rad");
  if (!finite_positive(drift_correlation_length)) return fail(why, "drift_correlation_length must be > 0 m");
  if (!nonneg(slip) || slip >= 0.5) return fail(why, "slip must be in [0, 0.5)");
  return true;
}

bool NeedleTissueOptions::IsValid(std::string* why) const {
  if (!(std::isfinite(radius_mean) && radius_mean >= 0.01))
    return fail(why, "radius_mean must be >= 0.01 m");
  if (!(std::isfinite(radius_sd) && radius_sd >= 0.0 && radius_sd <= 0.5 * radius_mean))
    return fail(why, "radius_sd must be in [0, radius_mean / 2]");
  if (curvature_profile.size() % 2 != 0)
    return fail(why, "curvature_profile must hold pairs 'depth_m radius_m' (even count)");
  for (std::size_t i = 0; i < curvature_profile.size(); i += 2) {
    const double d = curvature_profile[i], r = curvature_profile[i + 1];
    if (!std::isfinite(d)) return fail(why, "curvature_profile: depth of pair " + std::to_string(i / 2) + " not finite");
    if (!(std::isfinite(r) && r >= 0.005))
      return fail(why, "curvature_profile: radius of pair " + std::to_string(i / 2) + " must be >= 0.005 m");
    if (i > 0 && !(d > curvature_profile[i - 2]))
      return fail(why, "curvature_profile: depths must increase strictly (pair " + std::to_string(i / 2) + ")");
  }
  if (!(medium_min.allFinite() && medium_max.allFinite() && (medium_min.array() < medium_max.array()).all()))
    return fail(why, "medium_min must be below medium_max on every axis");
  if (!((medium_min.array() <= 0.0).all() && (medium_max.array() > 0.0).head<2>().all() && medium_max.z() > 0.0))
    return fail(why, "the entry point (task-frame origin) must lie on or in the medium");
  if (!entry_angles.allFinite() || std::abs(entry_angles.y()) >= 1.4)
    return fail(why, "entry_angles must be finite with |beta| < 1.4 rad");
  if (!(std::isfinite(coil_offset) && coil_offset >= 0.0 && coil_offset <= 0.05))
    return fail(why, "coil_offset must be in [0, 0.05] m");
  if (!finite_positive(command_timeout)) return fail(why, "command_timeout must be > 0");
  if (!effects.IsValid(why)) return false;
  return unit.IsValid(why);
}

NeedleTissueSim::NeedleTissueSim(NeedleTissueOptions options) : options_(std::move(options)) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("needle tissue options: " + why);
  rng_.seed(options_.seed);
  effects_rng_.seed(options_.seed ^ 0x9e3779b97f4a7c15ULL);
  reset_trial(0);
  counters_.trials = 0;
}

needle::State NeedleTissueSim::entry_state() const {
  needle::State q = needle::State::Zero();
  q.tail<3>() = options_.entry_angles;
  return q;
}

needle::CurvatureProfile NeedleTissueSim::make_profile(double radius) const {
  const auto& cp = options_.curvature_profile;
  if (cp.empty()) return needle::CurvatureProfile(1.0 / radius);
  const double scale = radius / options_.radius_mean;
  std::vector<double> breaks, kappas;
  for (std::size_t i = 0; i < cp.size(); i += 2) {
    if (i > 0) breaks.push_back(cp[i]);
    kappas.push_back(1.0 / (scale * cp[i + 1]));
  }
  return needle::CurvatureProfile(std::move(breaks), std::move(kappas));
}

double NeedleTissueSim::effect_factor(double l, double speed, bool engage) const {
  const auto& e = options_.effects;
  double f = 1.0 + e.curvature_depth_gradient * l;
  if (e.curvature_speed_exponent != 0.0 && speed > 1e-6)
    f *= std::clamp(std::pow(speed / e.curvature_reference_speed, -e.curvature_speed_exponent), 0.5, 2.0);
  if (engage && e.curvature_engage_length > 0.0) f *= 1.0 - std::exp(-l / e.curvature_engage_length);
  return std::max(0.0, f);
}

double NeedleTissueSim::torsion_band() const {
  return options_.effects.torsion_deadband + options_.effects.torsion_windup_per_m * l_;
}

void NeedleTissueSim::reset_trial(std::uint32_t trial) {
  if (l_ > 0.0 && kappa_integral_ > 0.0) finished_radii_.push_back(l_ / kappa_integral_);
  std::normal_distribution<double> normal(0.0, 1.0);
  trial_radius_ = std::max(0.25 * options_.radius_mean, options_.radius_mean + options_.radius_sd * normal(rng_));
  profile_ = make_profile(trial_radius_);
  q_ = entry_state();
  s_ = theta_ = v_ = w_ = 0.0;
  l_ = theta_tip_ = 0.0;
  drift_.setZero();
  {
    std::normal_distribution<double> n01(0.0, 1.0);
    const double sd = options_.effects.drift_slope_sd;
    drift_slope_ = Eigen::Vector2d(sd * n01(effects_rng_), sd * n01(effects_rng_));
  }
  v_cmd_ = w_cmd_ = 0.0;
  kappa_integral_ = 0.0;
  out_of_medium_ = false;
  saturated_ = false;
  trial_ = trial;
  ++counters_.trials;
  history_.clear();
  history_.push_back({0.0, q_.head<3>(), Eigen::Quaterniond(needle::rotation(q_)), 0.0});
  have_readback_ = false;
}

void NeedleTissueSim::command(double insertion_speed, double rotation_speed, std::uint32_t trial) {
  if (trial != trial_) {
    if (s_ > 0.0) {
      reset_trial(trial);
    } else {
      trial_ = trial;  // nothing inserted with this needle yet: keep its draw
    }
  }
  const auto& lim = options_.unit;
  command_clamped_ = false;
  if (!std::isfinite(insertion_speed)) {
    ++counters_.non_finite_commands;
    insertion_speed = 0.0;
  }
  if (!std::isfinite(rotation_speed)) {
    ++counters_.non_finite_commands;
    rotation_speed = 0.0;
  }
  if (insertion_speed < 0.0) {
    ++counters_.negative_insertion_commands;
    insertion_speed = 0.0;
  }
  if (insertion_speed > lim.max_insertion_speed || std::abs(rotation_speed) > lim.max_rotation_speed) {
    ++counters_.clamped_commands;
    command_clamped_ = true;
  }
  v_cmd_ = std::min(insertion_speed, lim.max_insertion_speed);
  w_cmd_ = std::clamp(rotation_speed, -lim.max_rotation_speed, lim.max_rotation_speed);
  last_command_t_ = t_;
}

double NeedleTissueSim::kappa_at_tip() const { return profile_.kappa_at(q_(2)) * effect_factor(l_, v_, true); }

bool NeedleTissueSim::inside_medium(const Eigen::Vector3d& p) const {
  constexpr double eps = 1e-9;
  return (p.array() >= options_.medium_min.array() - eps).all() &&
         (p.array() <= options_.medium_max.array() + eps).all();
}

void NeedleTissueSim::step(double dt) {
  if (!(dt > 0.0) || !std::isfinite(dt)) return;
  const auto& lim = options_.unit;
  const bool stale = command_stale();
  if (stale && !was_stale_) ++counters_.watchdog_stops;
  was_stale_ = stale;
  if (stale) command_clamped_ = false;

  const bool hold = stale || stop_;
  const double v_target = (hold || out_of_medium_ || at_travel_limit()) ? 0.0 : v_cmd_;
  const double w_target = hold ? 0.0 : w_cmd_;
  const double dv_max = lim.max_insertion_accel * dt, dw_max = lim.max_rotation_accel * dt;
  double v_new = v_ + std::clamp(v_target - v_, -dv_max, dv_max);
  const double w_new = w_ + std::clamp(w_target - w_, -dw_max, dw_max);
  saturated_ = command_clamped_ || std::abs(v_target - v_) > dv_max || std::abs(w_target - w_) > dw_max;
  v_new = std::max(0.0, v_new);

  double ds = 0.5 * (v_ + v_new) * dt;  // carriage advance
  const double dth = 0.5 * (w_ + w_new) * dt;
  if (s_ + ds >= lim.travel) {
    ds = std::max(0.0, lim.travel - s_);
    v_new = 0.0;
  }
  const auto& fx = options_.effects;
  const double dl = ds * (1.0 - fx.slip);  // tip advance
  // Torsion: the tip roll follows the base only at the edge of the wind-up dead band.
  const double band = fx.torsion_deadband + fx.torsion_windup_per_m * (l_ + dl);
  const double theta_new = theta_ + dth;
  const double theta_tip_new = std::clamp(theta_tip_, theta_new - band, theta_new + band);
  const double dth_tip = theta_tip_new - theta_tip_;
  // Curvature effects: one factor per step (at the step's mid arc length and mean speed);
  // a 200 Hz step advances <= 50 um, where the factor changes by < 1e-5.
  const double factor = effect_factor(l_ + 0.5 * dl, 0.5 * (v_ + v_new), true);
  needle::State q_new;
  if (factor == 1.0) {
    q_new = needle::propagate(q_, profile_, needle::ProfileAxis::kDepth, 0.0, dl, dth_tip, Eigen::Vector3d::UnitZ());
  } else {
    std::vector<double> kappas = profile_.kappas();
    for (double& k : kappas) k *= factor;
    const needle::CurvatureProfile scaled(profile_.breaks(), std::move(kappas));
    q_new = needle::propagate(q_, scaled, needle::ProfileAxis::kDepth, 0.0, dl, dth_tip, Eigen::Vector3d::UnitZ());
  }
  if (dl > 0.0 && fx.drift_slope_sd > 0.0) {
    // Ornstein-Uhlenbeck slope in arc length (exact discretisation), integrated sideways.
    std::normal_distribution<double> n01(0.0, 1.0);
    const double a = std::exp(-dl / fx.drift_correlation_length);
    const double b = fx.drift_slope_sd * std::sqrt(1.0 - a * a);
    const Eigen::Vector2d slope_new = a * drift_slope_ + b * Eigen::Vector2d(n01(effects_rng_), n01(effects_rng_));
    const Eigen::Vector2d dp = 0.5 * (drift_slope_ + slope_new) * dl;
    q_new(0) += dp.x();
    q_new(1) += dp.y();
    drift_ += dp;
    drift_slope_ = slope_new;
  }
  if (dl > 0.0) {
    // The truth radius leaves the entry transient out, as the calibration protocol does
    // (its fits start at 10 mm depth): it is the curvature the needle steers with.
    kappa_integral_ += 0.5 * (profile_.kappa_at(q_(2)) + profile_.kappa_at(q_new(2))) *
                       effect_factor(l_ + 0.5 * dl, 0.5 * (v_ + v_new), false) * dl;
    if (!inside_medium(q_new.head<3>()) && !out_of_medium_) {
      out_of_medium_ = true;
      ++counters_.medium_exits;
      v_new = 0.0;  // the unit stops at once (limit switch / safety)
    }
  }
  q_ = q_new;
  s_ += ds;
  l_ += dl;
  theta_ = theta_new;
  theta_tip_ = theta_tip_new;
  v_ = v_new;
  w_ = w_new;
  t_ += dt;
  if (dl > 0.0) {
    history_.push_back({l_, q_.head<3>(), Eigen::Quaterniond(needle::rotation(q_)), theta_tip_});
    const double sc = l_ - options_.coil_offset;
    while (history_.size() >= 3 && history_[1].s <= sc) history_.pop_front();
  }
}

CoilPose NeedleTissueSim::coil_pose() const {
  const double sc = l_ - options_.coil_offset;
  CoilPose c;
  double theta_at = 0.0;
  if (sc <= 0.0) {
    // Still on the straight shaft behind the entry.
    const needle::State q0 = entry_state();
    const Eigen::Matrix3d r0 = needle::rotation(q0);
    c.position = q0.head<3>() + sc * r0.col(2);
    c.orientation = Eigen::Quaterniond(r0);
    theta_at = 0.0;
  } else {
    std::size_t i = 0;
    while (i + 2 < history_.size() && history_[i + 1].s < sc) ++i;
    const Sample& a = history_[i];
    const Sample& b = history_[std::min(i + 1, history_.size() - 1)];
    const double span = b.s - a.s;
    const double f = span > 1e-15 ? std::clamp((sc - a.s) / span, 0.0, 1.0) : 0.0;
    c.position = a.p + f * (b.p - a.p);
    c.orientation = a.r.slerp(f, b.r);
    theta_at = a.theta + f * (b.theta - a.theta);
  }
  // The shaft near the tip rotated by (tip angle now - tip angle then) since this point of
  // the shaft was the tip, about its own tangent (the wind-up sits along the whole shaft;
  // its share over the last coil_offset is neglected).
  c.orientation = (c.orientation * Eigen::AngleAxisd(theta_tip_ - theta_at, Eigen::Vector3d::UnitZ())).normalized();
  return c;
}

RadiusStats NeedleTissueSim::radius_stats() const {
  std::vector<double> r = finished_radii_;
  if (l_ > 0.0 && kappa_integral_ > 0.0) r.push_back(l_ / kappa_integral_);
  RadiusStats st;
  st.count = static_cast<std::uint32_t>(r.size());
  if (r.empty()) return st;
  double sum = 0.0;
  for (double x : r) sum += x;
  st.mean = sum / static_cast<double>(r.size());
  if (r.size() >= 2) {
    double ss = 0.0;
    for (double x : r) ss += (x - st.mean) * (x - st.mean);
    st.sd = std::sqrt(ss / static_cast<double>(r.size() - 1));
  }
  return st;
}

UnitReadback NeedleTissueSim::read_encoders() {
  const auto& lim = options_.unit;
  UnitReadback rb;
  rb.insertion_depth = std::round(s_ / lim.depth_resolution) * lim.depth_resolution;
  rb.rotation_angle = std::round(theta_ / lim.angle_resolution) * lim.angle_resolution;
  if (have_readback_ && t_ > last_read_t_) {
    const double dt = t_ - last_read_t_;
    rb.insertion_speed = (rb.insertion_depth - last_read_depth_) / dt;
    rb.rotation_speed = (rb.rotation_angle - last_read_angle_) / dt;
  } else if (have_readback_) {
    return last_readback_;
  }
  rb.saturated = saturated_;
  rb.at_travel_limit = at_travel_limit();
  have_readback_ = true;
  last_read_t_ = t_;
  last_read_depth_ = rb.insertion_depth;
  last_read_angle_ = rb.rotation_angle;
  last_readback_ = rb;
  return rb;
}

Eigen::Isometry3d pose_from_xyz_rpy(const std::vector<double>& v) {
  if (v.size() != 6) throw std::invalid_argument("pose needs 6 numbers: x y z (mm) roll pitch yaw (deg)");
  for (double x : v)
    if (!std::isfinite(x)) throw std::invalid_argument("pose numbers must be finite");
  constexpr double deg = M_PI / 180.0;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(v[0], v[1], v[2]) * 1e-3;
  T.linear() = (Eigen::AngleAxisd(v[5] * deg, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(v[4] * deg, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(v[3] * deg, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  return T;
}

}  // namespace pliant::hwsim
