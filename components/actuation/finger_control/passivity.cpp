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
  // E as its own running sum (the same value as T1 - T2 + P1 - P2 + D^T + D^P): a correction
  // of exactly -E then leaves exactly 0, where re-summing six accumulators leaves rounding
  // residue of either sign (~1e-23 J).
  e_ += dt * pt;
  e_ -= dt * pp;
  PassivityStep s;
  s.force_plant = s.force_trajectory = f;
  if (!pc || e_ >= reserve_) return s;

  // What each side can still take back this step. Plant: lowering the push to f_min while the
  // contact moves inwards removes up to (f - f_min) v dt. Trajectory: f^T = f + alpha_t v_d.
  double plant_room = v > 0.0 ? (f - f_min) * v * dt : 0.0, plant_taken = 0.0, traj_taken = 0.0;
  auto plant = [&](double need) {
    const double d = std::min(need, plant_room);
    if (!(d > 0.0)) return;
    plant_room -= d;
    plant_taken += d;
    e_ += d;
  };
  auto trajectory = [&](double need) {
    if (!(need > 0.0) || v_d == 0.0) return;
    traj_taken += need;
    e_ += need;
  };
  // Case 2 (5.26): the plant side, up to the reserve.
  if (ep2_ > et1_) plant(reserve_ - e_);
  // Case 3 (5.27): the trajectory side, also what the push-only clamp left over.
  if (e_ < 0.0 && et2_ > ep1_) trajectory(-e_);
  // The case test compares the sums over the whole run; this step's loss may have left through
  // the other port (the plant side cannot act while the contact moves outwards, case 3 fails
  // because P1 is large). With E >= 0 before the step, what is left is at most this step's
  // outflow through the ports (f v dt with v > 0, -f v_d dt with v_d < 0), so the side it
  // left through can always take it back: f^P stays in [f_min, f], f^T in [0, f].
  if (e_ < 0.0) {
    const double before = plant_taken + traj_taken;
    plant(-e_);
    if (e_ < 0.0 && v_d < 0.0) trajectory(-e_);
    if (plant_taken + traj_taken > before) ++outflow_port_on_;
  }
  if (plant_taken > 0.0) {
    s.alpha_plant = plant_taken / (dt * v * v);
    s.force_plant = std::clamp(f - plant_taken / (dt * v), f_min, f);
    s.pc_force_plant = s.force_plant - f;
    dp_ += plant_taken;
    ++plant_on_;
  }
  if (traj_taken > 0.0) {
    s.alpha_trajectory = traj_taken / (dt * v_d * v_d);
    s.pc_force_trajectory = s.alpha_trajectory * v_d;
    s.force_trajectory = f + s.pc_force_trajectory;
    dt_ += traj_taken;
    ++traj_on_;
  }
  return s;
}

}  // namespace pliant::finger_control
