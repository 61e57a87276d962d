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
  return unit.IsValid(why);
}

NeedleTissueSim::NeedleTissueSim(NeedleTissueOptions options) : options_(std::move(options)) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("needle tissue options: " + why);
  rng_.seed(options_.seed);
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

void NeedleTissueSim::reset_trial(std::uint32_t trial) {
  if (s_ > 0.0 && kappa_integral_ > 0.0) finished_radii_.push_back(s_ / kappa_integral_);
  std::normal_distribution<double> normal(0.0, 1.0);
  trial_radius_ = std::max(0.25 * options_.radius_mean, options_.radius_mean + options_.radius_sd * normal(rng_));
  profile_ = make_profile(trial_radius_);
  q_ = entry_state();
  s_ = theta_ = v_ = w_ = 0.0;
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

double NeedleTissueSim::kappa_at_tip() const { return profile_.kappa_at(q_(2)); }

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

  double dl = 0.5 * (v_ + v_new) * dt;
  const double dth = 0.5 * (w_ + w_new) * dt;
  if (s_ + dl >= lim.travel) {
    dl = std::max(0.0, lim.travel - s_);
    v_new = 0.0;
  }
  const needle::State q_new =
      needle::propagate(q_, profile_, needle::ProfileAxis::kDepth, 0.0, dl, dth, Eigen::Vector3d::UnitZ());
  if (dl > 0.0) {
    kappa_integral_ += 0.5 * (profile_.kappa_at(q_(2)) + profile_.kappa_at(q_new(2))) * dl;
    if (!inside_medium(q_new.head<3>()) && !out_of_medium_) {
      out_of_medium_ = true;
      ++counters_.medium_exits;
      v_new = 0.0;  // the unit stops at once (limit switch / safety)
    }
  }
  q_ = q_new;
  s_ += dl;
  theta_ += dth;
  v_ = v_new;
  w_ = w_new;
  t_ += dt;
  if (dl > 0.0) {
    history_.push_back({s_, q_.head<3>(), Eigen::Quaterniond(needle::rotation(q_)), theta_});
    const double sc = s_ - options_.coil_offset;
    while (history_.size() >= 3 && history_[1].s <= sc) history_.pop_front();
  }
}

CoilPose NeedleTissueSim::coil_pose() const {
  const double sc = s_ - options_.coil_offset;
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
  // Torsionally rigid shaft: the shaft rotated by (theta - theta_at) since this point of the
  // shaft was the tip, about its own tangent.
  c.orientation = (c.orientation * Eigen::AngleAxisd(theta_ - theta_at, Eigen::Vector3d::UnitZ())).normalized();
  return c;
}

RadiusStats NeedleTissueSim::radius_stats() const {
  std::vector<double> r = finished_radii_;
  if (s_ > 0.0 && kappa_integral_ > 0.0) r.push_back(s_ / kappa_integral_);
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
