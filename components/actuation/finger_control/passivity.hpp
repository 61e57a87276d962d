#pragma once
// Passivity observer (PO, seed 000 ch. V eqs. 5.17-5.24) and passivity controller (PC,
// eqs. 5.25-5.29) of one finger, seen as a 2-port between the trajectory side (desired
// velocity v_d = p_d' . n_i, eq. 5.16) and the plant side (contact velocity v along the
// inner normal n_i). Pure, no DDS.
//
// At each control step k (period dt) with the controller force f >= 0:
//   power in from the trajectory  p_t = f v_d,  power out to the plant  p_p = f v
//   E^T1 += dt p_t if p_t > 0;  E^T2 -= dt p_t if p_t < 0   (5.19, 5.20)
//   E^P1 -= dt p_p if p_p < 0;  E^P2 += dt p_p if p_p > 0   (5.21, 5.22)
//   E = E^T1 - E^T2 + E^P1 - E^P2 + D^T + D^P                (5.17, 5.24)
// D^T, D^P: the energy the PC dissipated so far (the alpha v^2 terms of 5.24, with dt).
// E >= 0 is passivity (5.18, 5.23). With the PC on and E < 0 (series damping, impedance
// causality, 5.25):
//   case 2, E^P2 > E^T1 (energy leaves towards the plant): plant-side damping
//     alpha_p = -E / (dt v^2), f^P = f - alpha_p v (5.26, 5.28, 5.29)
//   case 3, E^T2 > E^P1 (energy leaves towards the trajectory): trajectory-side damping
//     alpha_t = -E / (dt v_d^2), f^T = f + alpha_t v_d (5.27-5.29)
// Signs: each correction removes alpha v^2 dt from the port it acts on (the digest's [R]
// form writes f^p = alpha_2 v; with its alpha >= 0 that would add energy at the plant port,
// so the sign is chosen dissipative here). The units follow "apply dT consistently": alpha in
// N*s/m. Push-only fingers: the plant-side correction only ever lowers the push, f^P in
// [f_min, f], so it acts while the contact moves inwards (v > 0, energy leaving to the
// plant); with v <= 0 the plant port returns energy by itself this step. (Letting it also
// raise the push when v < 0 is equally dissipative, but alpha = -E/(dt v^2) then spikes the
// finger force as v crosses zero.) When the clamp keeps the plant side from dissipating all
// of -E, the rest goes to the trajectory side if case 3 holds.
// Discrete order within a step: (1) the observer books this step's port flows, (2) case 2,
// (3) case 3, (4) what is still missing goes back through the port this step's loss left by
// (plant if v > 0, then trajectory if v_d < 0), whatever the case test said. The case test
// compares sums over the whole run, so it can name the port that did not lose this step's
// energy (case 2 holds while the contact moves outwards and case 3 fails because P1 is
// large): without (4) E dips below 0 (README, "Order within a step, and why E dipped"). With
// E >= 0 before the step and f_min = 0, what is missing is at most this step's outflow
// (f v dt with v > 0, -f v_d dt with v_d < 0), so (4) always restores E >= 0, with f^P in
// [0, f] and (4)'s f^T in [0, f] (case 3 with v_d > 0 raises f^T above f, as 5.27 does). E < 0
// remains only when it was negative before the step (PC switched on late) and is reported,
// never hidden. f^T is the force the 2-port reflects to the reference generator; only f^P
// is commanded to the finger. All corrections of a step are booked in the same step (the
// chapter's (5.24) adds alpha(k-1) v(k-1)^2 at k: the same sum, one sample later).
//
// Thread-safety: a plain value; one per finger.

#include <string>

namespace pliant::finger_control {

struct PassivityStep {
  double force_plant = 0.0;       // N, f^P (commanded), in [f_min, f_max]
  double force_trajectory = 0.0;  // N, f^T
  double alpha_plant = 0.0;       // N*s/m, alpha_p of this step (0: inactive)
  double alpha_trajectory = 0.0;  // N*s/m
  double pc_force_plant = 0.0;    // N, f^p = f^P - f
  double pc_force_trajectory = 0.0;  // N, f^t = f^T - f
};

class PassivityObserver {
 public:
  /// One step. f: controller force (N, finite); v_d, v (m/s, finite); dt > 0 (s); pc: the
  /// controller is switched on; [f_min, f_max]: the plant force limits (f_min <= f <= f_max
  /// is expected; f is clamped first). Throws std::invalid_argument on non-finite input or
  /// dt <= 0.
  PassivityStep update(double f, double v_d, double v, double dt, bool pc, double f_min, double f_max);
  /// Reset keeps the energy reserve.
  void reset() {
    const double r = reserve_;
    *this = PassivityObserver();
    reserve_ = r;
  }
  /// Energy reserve R (J, >= 0, default 0 = the chapter's PC): the plant side acts whenever
  /// E < R (case 2 and v > 0), restoring E to R. The trajectory side and step (4) act only
  /// for E < 0. Not needed for E >= 0 (step (4) ensures it); kept to compare. Throws
  /// std::invalid_argument if R is negative or not finite.
  void set_energy_reserve(double joules);
  double energy_reserve() const { return reserve_; }

  /// E = T1 - T2 + P1 - P2 + D^T + D^P (J), kept as a running sum (equal up to rounding).
  double energy() const { return e_; }
  double energy_t1() const { return et1_; }
  double energy_t2() const { return et2_; }
  double energy_p1() const { return ep1_; }
  double energy_p2() const { return ep2_; }
  double dissipated_trajectory() const { return dt_; }  // J
  double dissipated_plant() const { return dp_; }       // J
  /// Steps on which each side's PC acted.
  long plant_activations() const { return plant_on_; }
  long trajectory_activations() const { return traj_on_; }
  /// Steps on which step (4) acted: the chapter's case test alone would have left E < 0.
  long outflow_port_activations() const { return outflow_port_on_; }

 private:
  double et1_ = 0, et2_ = 0, ep1_ = 0, ep2_ = 0, dt_ = 0, dp_ = 0, e_ = 0, reserve_ = 0;
  long plant_on_ = 0, traj_on_ = 0, outflow_port_on_ = 0;
};

}  // namespace pliant::finger_control
