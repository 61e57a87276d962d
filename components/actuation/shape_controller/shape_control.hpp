#pragma once
// Decentralised shape control of one manipulator's contact (seed 000 ch. III eqs. 3.10-3.28,
// ch. IV eqs. 4.12-4.25). Pure Eigen, no DDS; one ContactController per arm, none talks to
// another. docs/dough.md ("Controller").
//
// Computed torque, Cartesian form (the digest's implementable reading of 3.10-3.11): with the
// contact error e = p(q) - p_d (p_d constant, p_d'' = 0)
//   v  = -K_d e' - K_p e (+ Delta v)                      desired tip acceleration
//   q''_d = J^-1 (v - J' q')                              joint acceleration that gives it
//   tau = M^(q) q''_d + C^(q, q') q' + J^T m^ v           M^, C^: the arm's specification,
//                                                        m^: one dough node's nominal mass
// G^ (the dough's force on the arm, 3.10's G) is estimated from the arm's own encoders and its
// own torque commands by a generalized-momentum observer (De Luca & Mattone 2003) on the arm's
// specification plus the held node (M_a = M^ + m^ J^T J, p_m = M_a q'):
//   r = K_O (p_m(t) - p_m(0) - int_0^t (tau + dT_a/dq + r) dt),   tau -> tau - r
// r follows the external joint torque J^T F_int through a first-order lag 1/K_O. Without it
// (g_observer = 0: G^ = 0, the earlier law) the PD spring (M_x + m^) K_p ~ 250-500 N/m works
// against the dough's viscous flow and the error decays only at K / c_dough (tens of seconds;
// 90 s at a diamond's corner, docs/dough.md "Controller"). What the observer cannot follow
// (its lag, the arm-mass error) is the Delta G the robust term is sized for.
//
// Robust term (3.25 [R], continuous saturation): with e~ = [e; e'] (3.20), B = [0; I] and P_s
// from the Lyapunov equation (A - BK)^T P_s + P_s (A - BK) = -Q_s (3.24), w = B^T P_s e~:
//   Delta v = -rho^2 w / (rho |w| + lambda),   rho = (delta1 |e~| + delta3) / (1 - delta2) (3.28)
// |Delta v| < rho always, Delta v is continuous in e~ (lambda > 0) and points against w.
//
// Estimation-based variant (ch. IV): the contact's curve parameter is estimated online,
// sigma^ with M_sigma = 1 (4.14), e^ = p(q) - c(sigma^) (4.12), J_S = [J_M, -c'(sigma^)] (4.10-4.11 [R])
//   [q''_d; sigma^''] = J_S^+ (-J_S' r' - K_d e^' - K_p e^),  J_S^+ = J_S^T (J_S J_S^T)^-1 (4.22 [R])
//   J_S' r' = J' q' - c''(sigma^) sigma^'^2                 (4.23-4.24 [R])
// Thread-safety: plain values; a controller is used by one thread.

#include <Eigen/Core>

#include <string>

#include "models/planar_arm/two_link_arm.hpp"
#include "planning/contact_planner/target_curve.hpp"

namespace pliant::shape_controller {

struct RobustOptions {
  bool enabled = false;
  double lambda = 5e-6;                                 // saturation width of 3.25 (units of rho |w|)
  Eigen::Vector2d q_s{1.0, 1e-4};                       // Q_s = diag(q_e I, q_v I) of 3.24
  double delta1 = 25.0;                                 // 1/s^2: |(I - M^-1 M^) K|, 5 % of |K|
  double delta2 = 0.05;                                 // |M^-1 M^ - I| < 1: 5 % inertia error
  double delta3 = 4.0;                                  // m/s^2: |M^-1 Delta G ...|, ~2 N of dough force per 0.5 kg
  bool IsValid(std::string* why = nullptr) const;
};

struct ControllerOptions {
  double kp = 500.0;          // 1/s^2, K_p (ch. III set 1)
  double kd = 50.0;           // 1/s, K_d
  double node_mass = 0.006;   // kg, m^ of the held dough node (nominal dough)
  double max_torque = 5.0;    // N*m per joint, outputs are saturated to it
  // Ch. IV only: a spring (1/s^2) on sigma^ - sigma0 acting in the null space of J_S, so that
  // the contact and sigma^ sliding together along the curve (which leaves e^ unchanged) do not
  // drift without bound (1/s^2 on sigma^ - sigma0, sigma a fraction of the curve); 0 = none (the
  // seed's law plus the null-space damping: the disc turns rigidly until the arms leave their
  // workspace, docs/dough.md).
  double anchor = 2000.0;
  // Bandwidth K_O (1/s) of the G^ observer; 0 = G^ = 0. 0.5 1/s, a 2 s lag: an eighth of the
  // dough's own time (c1 + c2) / k1 = 16 s, on which its force changes once the contacts are
  // near their targets, and slow against the 0.2 s settling of the arm loop, so that G^ does not
  // turn the initial transient into a push against the viscous dough (peak contact force:
  // 1 1/s 3.8-4.7 N, 10 1/s 12-15 N against 2.3-2.5 N without G^; docs/dough.md).
  double g_observer = 0.5;
  RobustOptions robust;
  bool IsValid(std::string* why = nullptr) const;
};

/// P_s of (3.24) for the Cartesian closed loop A - BK = [[0, I], [-K_p I, -K_d I]] and
/// Q_s = diag(q_e I, q_v I): symmetric positive definite. Throws std::invalid_argument
/// unless kp, kd > 0 and Q_s > 0.
Eigen::Matrix4d lyapunov_ps(double kp, double kd, const Eigen::Vector2d& q_s);
/// rho of (3.28). Throws std::invalid_argument unless 0 <= delta2 < 1.
double rho_bound(const RobustOptions& o, double error_norm);
/// Delta v of (3.25) for w = B^T P_s e~.
Eigen::Vector2d robust_term(const Eigen::Vector2d& w, double rho, double lambda);

struct ControlOutput {
  Eigen::Vector2d tau = Eigen::Vector2d::Zero();  // N*m, saturated
  Eigen::Vector2d e = Eigen::Vector2d::Zero();    // m, contact error (ch. IV: e^)
  Eigen::Vector2d edot = Eigen::Vector2d::Zero(); // m/s
  Eigen::Vector2d dv = Eigen::Vector2d::Zero();   // m/s^2, robust term (0 when off)
  Eigen::Vector2d g_hat = Eigen::Vector2d::Zero(); // N*m, observed external joint torque r (0 when off)
  bool saturated = false;
};

/// One arm's controller. The arm model (links, masses, base pose) is the arm's specification.
class ContactController {
 public:
  /// Throws std::invalid_argument for invalid options or arm parameters.
  ContactController(const planar_arm::TwoLinkParams& arm, const ControllerOptions& options);

  /// Ch. III: drive the tip to p_d (fixed) from joint positions q and velocities qd; dt (s) is
  /// the time since the previous call (the G^ observer integrates the torque it returned then
  /// over it; ignored on the first call after construction or reset_observer()).
  ControlOutput compute(const Eigen::Vector2d& q, const Eigen::Vector2d& qd, const Eigen::Vector2d& p_d, double dt);
  /// Forget the observer's history (after torques this controller did not command, e.g. a
  /// hold): it restarts from the next call's momentum with r = 0.
  void reset_observer() { observer_started_ = false; }

  /// Ch. IV: the estimation-based variant on `curve`, with sigma^ starting at sigma0 (the
  /// planner's). Advance it by dt with the newest encoders; returns the torques.
  void start_estimation(const contact_planner::TargetCurve* curve, double sigma0);
  ControlOutput compute_estimated(const Eigen::Vector2d& q, const Eigen::Vector2d& qd, double dt);
  double sigma_hat() const { return sigma_; }
  double sigma_hat_rate() const { return sigma_dot_; }

  const Eigen::Matrix4d& ps() const { return ps_; }
  const planar_arm::TwoLinkParams& arm() const { return arm_; }
  const ControllerOptions& options() const { return options_; }

 private:
  ControlOutput torques(const Eigen::Vector2d& q, const Eigen::Vector2d& qd, const Eigen::Vector2d& qdd,
                        const Eigen::Vector2d& pdd, ControlOutput out) const;
  Eigen::Vector2d dv(const Eigen::Vector2d& e, const Eigen::Vector2d& edot) const;
  Eigen::Vector2d observe(const Eigen::Vector2d& q, const Eigen::Vector2d& qd, double dt);
  void observed(const Eigen::Vector2d& q, const Eigen::Vector2d& qd, const ControlOutput& out);
  planar_arm::TwoLinkParams arm_;
  ControllerOptions options_;
  Eigen::Matrix4d ps_;
  const contact_planner::TargetCurve* curve_ = nullptr;
  double sigma_ = 0.0, sigma_dot_ = 0.0, sigma0_ = 0.0;
  bool observer_started_ = false;
  Eigen::Vector2d p0_ = Eigen::Vector2d::Zero(), integral_ = Eigen::Vector2d::Zero(), pending_ = Eigen::Vector2d::Zero();
};

/// The observer's model: momentum M_a(q) q' and dT_a/dq (the arm's specification plus a point
/// mass node_mass at the tip), exposed for the unit test.
Eigen::Vector2d observer_momentum(const planar_arm::TwoLinkParams& arm, double node_mass, const Eigen::Vector2d& q,
                                  const Eigen::Vector2d& qd);
Eigen::Vector2d observer_kinetic_gradient(const planar_arm::TwoLinkParams& arm, double node_mass, const Eigen::Vector2d& q,
                                          const Eigen::Vector2d& qd);

/// J_S(q, sigma) = [J_M(q), -c'(sigma)] (2x3): e' = J_S [q'; sigma'] for e = p(q) - c(sigma).
Eigen::Matrix<double, 2, 3> shape_jacobian(const planar_arm::TwoLinkParams& arm, const contact_planner::TargetCurve& curve,
                                           const Eigen::Vector2d& q, double sigma);

}  // namespace pliant::shape_controller
