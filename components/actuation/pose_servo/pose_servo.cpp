#include "actuation/pose_servo/pose_servo.hpp"

#include <cmath>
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
  if (!std::isfinite(resume_position) || (resume_position != 0.0 && resume_position < stop_position))
    throw std::invalid_argument("ServoOptions: resume_position must be 0 or >= stop_position");
}

ServoCommand servo_update(const Eigen::Vector3d& cp, const Eigen::Quaterniond& cq, const Eigen::Vector3d& tp,
                          const Eigen::Quaterniond& tq, const Eigen::Quaterniond& base_R_object, bool valid,
                          const ServoOptions& o, bool was_within) {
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
  c.within_tolerance = (c.error.head<3>().array().abs() <= band).all() &&
                       (c.error.tail<3>().array().abs() <= o.stop_angle).all();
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

}  // namespace pliant::pose_servo
