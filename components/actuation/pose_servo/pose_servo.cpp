#include "actuation/pose_servo/pose_servo.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <stdexcept>

namespace pliant::pose_servo {

void ServoOptions::validate() const {
  if (!gain.allFinite() || (gain.array() < 0.0).any()) throw std::invalid_argument("ServoOptions: gains must be finite and >= 0");
  if (!max_linear.allFinite() || (max_linear.array() <= 0.0).any())
    throw std::invalid_argument("ServoOptions: max_linear must be > 0 per axis");
  if (!max_angular.allFinite() || (max_angular.array() <= 0.0).any())
    throw std::invalid_argument("ServoOptions: max_angular must be > 0 per axis");
  if (!(stop_position >= 0.0) || !std::isfinite(stop_position)) throw std::invalid_argument("ServoOptions: stop_position must be >= 0");
  if (!(stop_angle >= 0.0) || !std::isfinite(stop_angle)) throw std::invalid_argument("ServoOptions: stop_angle must be >= 0");
  if (!(max_linear_acceleration >= 0.0) || !std::isfinite(max_linear_acceleration))
    throw std::invalid_argument("ServoOptions: max_linear_acceleration must be >= 0");
  if (!std::isfinite(resume_position) || (resume_position != 0.0 && resume_position < stop_position))
    throw std::invalid_argument("ServoOptions: resume_position must be 0 or >= stop_position");
  if (!(settle_time >= 0.0) || !std::isfinite(settle_time)) throw std::invalid_argument("ServoOptions: settle_time must be >= 0");
}

ServoCommand servo_update(const Eigen::Vector3d& cp, const Eigen::Quaterniond& cq, const Eigen::Vector3d& tp,
                          const Eigen::Quaterniond& tq, const Eigen::Quaterniond& base_R_object, bool valid,
                          const ServoOptions& o, bool was_within, double stopped_for) {
  ServoCommand c;
  const bool finite = cp.allFinite() && tp.allFinite() && cq.coeffs().allFinite() && tq.coeffs().allFinite() &&
                      base_R_object.coeffs().allFinite() && cq.norm() > 0.5 && tq.norm() > 0.5;
  if (!valid || !finite) {
    c.holding = true;
    return c;
  }
  c.error.head<3>() = tp - cp;
  Eigen::Quaterniond d = tq.normalized() * cq.normalized().conjugate();
  if (d.w() < 0.0) d.coeffs() = -d.coeffs();
  const Eigen::AngleAxisd aa(d);
  c.error.tail<3>() = aa.angle() * aa.axis();
  const double band = was_within && o.resume_position > 0.0 ? o.resume_position : o.stop_position;
  c.within_tolerance = (was_within && stopped_for < o.settle_time) ||
                       ((c.error.head<3>().array().abs() <= band).all() &&
                        (c.error.tail<3>().array().abs() <= o.stop_angle).all());
  if (c.within_tolerance) return c;
  c.twist_object = o.gain.cwiseProduct(c.error);
  for (int i = 0; i < 6; ++i) {
    const double lim = i < 3 ? o.max_linear(i) : o.max_angular(i - 3);
    if (std::abs(c.twist_object(i)) > lim) {
      c.twist_object(i) = std::copysign(lim, c.twist_object(i));
      c.saturated = true;
    }
  }
  const Eigen::Matrix3d R = base_R_object.normalized().toRotationMatrix();
  c.twist_base.head<3>() = R * c.twist_object.head<3>();
  c.twist_base.tail<3>() = R * c.twist_object.tail<3>();
  return c;
}

ServoCommand limit_acceleration(const ServoCommand& desired, const Vector6& previous, double dt,
                                const Eigen::Quaterniond& base_R_object, const ServoOptions& o) {
  if (desired.holding || o.max_linear_acceleration <= 0.0 || !(dt > 0.0) || !previous.allFinite()) return desired;
  ServoCommand c = desired;
  const double step = o.max_linear_acceleration * dt;
  for (int i = 0; i < 3; ++i)
    c.twist_object(i) = previous(i) + std::clamp(desired.twist_object(i) - previous(i), -step, step);
  const Eigen::Matrix3d R = base_R_object.normalized().toRotationMatrix();
  c.twist_base.head<3>() = R * c.twist_object.head<3>();
  c.twist_base.tail<3>() = R * c.twist_object.tail<3>();
  return c;
}

CommandHistory::CommandHistory(double window, double keep) : window_(window), keep_(keep) {
  if (!(window > 0.0) || !std::isfinite(window)) throw std::invalid_argument("CommandHistory: window must be > 0");
  if (!(keep >= window) || !std::isfinite(keep)) throw std::invalid_argument("CommandHistory: keep must be >= window");
}

void CommandHistory::add(double t, const Eigen::Vector3d& v) {
  if (!std::isfinite(t) || !v.allFinite()) return;
  if (seg_.empty()) {
    seg_.push_back({t, Eigen::Vector3d::Zero(), v});
    return;
  }
  const Segment& last = seg_.back();
  if (t < last.t) return;
  seg_.push_back({t, last.p + last.v * (t - last.t), v});
  // Keep one segment that starts at or before the cut, so position() stays exact after it.
  while (seg_.size() > 1 && seg_[1].t <= t - keep_) seg_.pop_front();
}

Eigen::Vector3d CommandHistory::position(double t) const {
  if (seg_.empty() || t <= seg_.front().t) return seg_.empty() ? Eigen::Vector3d::Zero() : seg_.front().p;
  auto it = std::upper_bound(seg_.begin(), seg_.end(), t, [](double x, const Segment& s) { return x < s.t; });
  const Segment& s = *std::prev(it);
  return s.p + s.v * (t - s.t);
}

Eigen::Vector3d CommandHistory::mean(double a, double b, double now) const {
  // p is piecewise linear in t, with its breaks at the segments' starts: the trapezoid rule
  // over those pieces is exact. After `now` the integrand, p(now) - p(now), is zero.
  const double hi = std::min(b, now);
  if (!(hi > a)) return Eigen::Vector3d::Zero();
  // Relative to p(now): a window over which nothing was commanded sums exact zeros.
  const Eigen::Vector3d p_now = position(now);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  double t0 = a;
  Eigen::Vector3d f0 = position(a) - p_now;
  for (const Segment& s : seg_) {
    if (s.t <= t0) continue;
    if (s.t >= hi) break;
    const Eigen::Vector3d f1 = s.p - p_now;  // position(s.t) is s.p
    sum += 0.5 * (f0 + f1) * (s.t - t0);
    t0 = s.t;
    f0 = f1;
  }
  sum += 0.5 * (f0 + (position(hi) - p_now)) * (hi - t0);
  return sum / (b - a);
}

Eigen::Vector3d CommandHistory::correction(double now, double stamp) const {
  if (seg_.empty() || !std::isfinite(now) || !std::isfinite(stamp)) return Eigen::Vector3d::Zero();
  return -mean(stamp - 0.5 * window_, stamp + 0.5 * window_, now);
}

}  // namespace pliant::pose_servo
