#include "actuation/finger_control/finger_pi.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace pliant::finger_control {

namespace {
bool fail(std::string* why, const std::string& m) {
  if (why) *why = m;
  return false;
}
}  // namespace

bool LineReference::IsValid(std::string* why) const {
  if (!start.allFinite() || !goal.allFinite()) return fail(why, "start and goal must be finite");
  if (!std::isfinite(t0) || !(duration > 0) || !std::isfinite(duration)) return fail(why, "duration must be > 0");
  return true;
}

void LineReference::evaluate(double t, Eigen::Vector2d* p, Eigen::Vector2d* v) const {
  const double tau = std::clamp((t - t0) / duration, 0.0, 1.0);
  const double s = tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
  const double ds = (t < t0 || t > t0 + duration) ? 0.0 : 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau) / duration;
  *p = start + s * (goal - start);
  *v = ds * (goal - start);
}

bool FingerPiOptions::IsValid(std::string* why) const {
  if (!(kp >= 0) || !(ki >= 0) || !std::isfinite(kp) || !std::isfinite(ki)) return fail(why, "kp, ki must be >= 0");
  if (!(max_force > 0) || !std::isfinite(max_force)) return fail(why, "max_force must be > 0");
  if (!(energy_reserve >= 0) || !std::isfinite(energy_reserve)) return fail(why, "energy_reserve must be >= 0 J");
  return true;
}

FingerPiController::FingerPiController(int fingers, FingerPiOptions options) : options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("FingerPiOptions: " + why);
  if (fingers < 1) throw std::invalid_argument("FingerPiController: needs >= 1 finger");
  integral_.assign(fingers, 0.0);
  observers_.resize(fingers);
  for (auto& o : observers_) o.set_energy_reserve(options_.energy_reserve);
  out_.forces.resize(fingers);
  out_.pi_forces.resize(fingers);
  out_.projected_error.resize(fingers);
  out_.desired_velocity.resize(fingers);
  out_.passivity.resize(fingers);
}

void FingerPiController::reset() {
  std::fill(integral_.begin(), integral_.end(), 0.0);
  for (auto& o : observers_) o.reset();
}

const FingerPiOutput& FingerPiController::step(const Eigen::Vector2d& p, const Eigen::Vector2d& p_d,
                                               const Eigen::Vector2d& p_d_dot,
                                               const std::vector<Eigen::Vector2d>& normals,
                                               const std::vector<double>& v, double dt) {
  const int n = fingers();
  if (static_cast<int>(normals.size()) != n || static_cast<int>(v.size()) != n)
    throw std::invalid_argument("FingerPiController::step: expected " + std::to_string(n) + " normals and velocities");
  if (!p.allFinite() || !p_d.allFinite() || !p_d_dot.allFinite())
    throw std::invalid_argument("FingerPiController::step: non-finite target or reference");
  if (!(dt > 0) || !std::isfinite(dt)) throw std::invalid_argument("FingerPiController::step: dt must be > 0");
  const Eigen::Vector2d e = p_d - p;
  for (int i = 0; i < n; ++i) {
    if (!normals[i].allFinite() || !std::isfinite(v[i]))
      throw std::invalid_argument("FingerPiController::step: non-finite normal or velocity of finger " + std::to_string(i));
    const double ei = e.dot(normals[i]);
    if (options_.anti_windup == AntiWindup::kConditional) {
      const double trial = options_.kp * ei + options_.ki * (integral_[i] + ei * dt);
      const bool into_low = trial < 0.0 && ei < 0.0, into_high = trial > options_.max_force && ei > 0.0;
      if (!into_low && !into_high) integral_[i] += ei * dt;
    } else {
      integral_[i] += ei * dt;
      if (options_.ki > 0.0) {
        const double bound = options_.max_force / options_.ki;
        integral_[i] = std::clamp(integral_[i], -bound, bound);
      }
    }
    const double f = std::clamp(options_.kp * ei + options_.ki * integral_[i], 0.0, options_.max_force);
    const double vd = p_d_dot.dot(normals[i]);
    const PassivityStep ps =
        observers_[i].update(f, vd, v[i], dt, options_.passivity_controller, 0.0, options_.max_force);
    out_.projected_error[i] = ei;
    out_.desired_velocity[i] = vd;
    out_.pi_forces[i] = f;
    out_.forces[i] = ps.force_plant;
    out_.passivity[i] = ps;
  }
  return out_;
}

}  // namespace pliant::finger_control
