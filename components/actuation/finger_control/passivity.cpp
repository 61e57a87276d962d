#include "actuation/finger_control/passivity.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace pliant::finger_control {

void PassivityObserver::set_energy_reserve(double joules) {
  if (!(joules >= 0.0) || !std::isfinite(joules))
    throw std::invalid_argument("PassivityObserver::set_energy_reserve: the reserve must be finite and >= 0 J");
  reserve_ = joules;
}

PassivityStep PassivityObserver::update(double f, double v_d, double v, double dt, bool pc, double f_min, double f_max) {
  if (!std::isfinite(f) || !std::isfinite(v_d) || !std::isfinite(v))
    throw std::invalid_argument("PassivityObserver::update: non-finite force or velocity");
  if (!(dt > 0) || !std::isfinite(dt)) throw std::invalid_argument("PassivityObserver::update: dt must be > 0");
  if (!(f_min <= f_max)) throw std::invalid_argument("PassivityObserver::update: f_min > f_max");
  f = std::clamp(f, f_min, f_max);
  const double pt = f * v_d, pp = f * v;
  if (pt > 0) et1_ += dt * pt;
  if (pt < 0) et2_ -= dt * pt;
  if (pp < 0) ep1_ -= dt * pp;
  if (pp > 0) ep2_ += dt * pp;
  PassivityStep s;
  s.force_plant = s.force_trajectory = f;
  double e = energy();
  if (!pc || e >= reserve_) return s;
  // Case 2: plant side, up to the reserve.
  if (ep2_ > et1_ && v > 0.0) {
    s.alpha_plant = (reserve_ - e) / (dt * v * v);
    const double fp = std::clamp(f - s.alpha_plant * v, f_min, f);
    s.pc_force_plant = fp - f;
    s.force_plant = fp;
    dp_ += -(fp - f) * v * dt;  // >= 0: the correction opposes v
    ++plant_on_;
    e = energy();
  }
  // Case 3: trajectory side (also takes what the force clamp left over).
  if (e < 0 && et2_ > ep1_ && v_d != 0.0) {
    s.alpha_trajectory = -e / (dt * v_d * v_d);
    s.pc_force_trajectory = s.alpha_trajectory * v_d;
    s.force_trajectory = f + s.pc_force_trajectory;
    dt_ += s.alpha_trajectory * v_d * v_d * dt;
    ++traj_on_;
  }
  return s;
}

}  // namespace pliant::finger_control
