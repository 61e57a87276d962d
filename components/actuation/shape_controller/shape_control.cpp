#include "actuation/shape_controller/shape_control.hpp"

#include <Eigen/LU>

#include <cmath>
#include <stdexcept>

namespace pliant::shape_controller {

namespace {
bool fail(std::string* why, const std::string& msg) {
  if (why) *why = msg;
  return false;
}
}  // namespace

bool RobustOptions::IsValid(std::string* why) const {
  if (!(lambda > 0) || !std::isfinite(lambda)) return fail(why, "robust lambda must be finite and > 0");
  if (!(q_s.minCoeff() > 0) || !q_s.allFinite()) return fail(why, "robust Q_s entries must be finite and > 0");
  if (!(delta1 >= 0 && delta3 >= 0) || !std::isfinite(delta1) || !std::isfinite(delta3))
    return fail(why, "robust delta1, delta3 must be finite and >= 0");
  if (!(delta2 >= 0 && delta2 < 1)) return fail(why, "robust delta2 must lie in [0, 1) (3.27 needs 1 - delta2 > 0)");
  return true;
}

bool ControllerOptions::IsValid(std::string* why) const {
  if (!(kp > 0 && kd > 0) || !std::isfinite(kp) || !std::isfinite(kd)) return fail(why, "kp and kd must be finite and > 0");
  if (!(node_mass >= 0) || !std::isfinite(node_mass)) return fail(why, "node_mass must be finite and >= 0");
  if (!(max_torque > 0) || !std::isfinite(max_torque)) return fail(why, "max_torque must be finite and > 0");
  if (!(anchor >= 0) || !std::isfinite(anchor)) return fail(why, "anchor must be finite and >= 0");
  if (!(g_observer >= 0) || !std::isfinite(g_observer)) return fail(why, "g_observer must be finite and >= 0");
  return robust.IsValid(why);
}

Eigen::Matrix4d lyapunov_ps(double kp, double kd, const Eigen::Vector2d& q_s) {
  if (!(kp > 0 && kd > 0) || !(q_s.minCoeff() > 0)) throw std::invalid_argument("lyapunov_ps: needs kp, kd > 0 and Q_s > 0");
  Eigen::Matrix4d a = Eigen::Matrix4d::Zero();
  a.topRightCorner<2, 2>().setIdentity();
  a.bottomLeftCorner<2, 2>() = -kp * Eigen::Matrix2d::Identity();
  a.bottomRightCorner<2, 2>() = -kd * Eigen::Matrix2d::Identity();
  Eigen::Matrix4d q = Eigen::Matrix4d::Zero();
  q.diagonal() << q_s[0], q_s[0], q_s[1], q_s[1];
  // vec(A^T P + P A) = (I (x) A^T + A^T (x) I) vec(P), column-major vec.
  Eigen::Matrix<double, 16, 16> k = Eigen::Matrix<double, 16, 16>::Zero();
  const Eigen::Matrix4d at = a.transpose();
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      k.block<4, 4>(4 * j, 4 * i) += at(j, i) * Eigen::Matrix4d::Identity();  // A^T (x) I
    }
  for (int i = 0; i < 4; ++i) k.block<4, 4>(4 * i, 4 * i) += at;  // I (x) A^T
  Eigen::Matrix<double, 16, 1> rhs;
  for (int c = 0; c < 4; ++c) rhs.segment<4>(4 * c) = -q.col(c);
  const Eigen::Matrix<double, 16, 1> vp = k.fullPivLu().solve(rhs);
  Eigen::Matrix4d p;
  for (int c = 0; c < 4; ++c) p.col(c) = vp.segment<4>(4 * c);
  return 0.5 * (p + p.transpose());
}

double rho_bound(const RobustOptions& o, double error_norm) {
  if (!(o.delta2 >= 0 && o.delta2 < 1)) throw std::invalid_argument("rho_bound: delta2 must lie in [0, 1)");
  return (o.delta1 * error_norm + o.delta3) / (1.0 - o.delta2);
}

Eigen::Vector2d robust_term(const Eigen::Vector2d& w, double rho, double lambda) {
  return -rho * rho * w / (rho * w.norm() + lambda);
}

ContactController::ContactController(const planar_arm::TwoLinkParams& arm, const ControllerOptions& options)
    : arm_(arm), options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("ControllerOptions: " + why);
  if (!arm_.IsValid(&why)) throw std::invalid_argument("arm: " + why);
  ps_ = lyapunov_ps(options_.kp, options_.kd, options_.robust.q_s);
}

Eigen::Vector2d ContactController::dv(const Eigen::Vector2d& e, const Eigen::Vector2d& edot) const {
  if (!options_.robust.enabled) return Eigen::Vector2d::Zero();
  Eigen::Vector4d et;
  et << e, edot;
  const Eigen::Vector2d w = ps_.bottomRows<2>() * et;  // B^T P_s e~
  return robust_term(w, rho_bound(options_.robust, et.norm()), options_.robust.lambda);
}

ControlOutput ContactController::torques(const Eigen::Vector2d& q, const Eigen::Vector2d& qd, const Eigen::Vector2d& qdd,
                                         const Eigen::Vector2d& pdd, ControlOutput out) const {
  const Eigen::Matrix2d j = planar_arm::jacobian(arm_, q);
  Eigen::Vector2d tau = planar_arm::mass_matrix(arm_, q) * qdd + planar_arm::coriolis(arm_, q, qd) +
                        j.transpose() * (options_.node_mass * pdd) - out.g_hat;
  for (int k = 0; k < 2; ++k) {
    if (!std::isfinite(tau[k])) tau[k] = 0.0;
    if (std::abs(tau[k]) > options_.max_torque) {
      tau[k] = std::copysign(options_.max_torque, tau[k]);
      out.saturated = true;
    }
  }
  out.tau = tau;
  return out;
}

Eigen::Vector2d observer_momentum(const planar_arm::TwoLinkParams& arm, double node_mass, const Eigen::Vector2d& q,
                                  const Eigen::Vector2d& qd) {
  const Eigen::Matrix2d j = planar_arm::jacobian(arm, q);
  return planar_arm::mass_matrix(arm, q) * qd + node_mass * j.transpose() * (j * qd);
}

Eigen::Vector2d observer_kinetic_gradient(const planar_arm::TwoLinkParams& arm, double node_mass, const Eigen::Vector2d& q,
                                          const Eigen::Vector2d& qd) {
  auto t = [&](const Eigen::Vector2d& x) {
    return planar_arm::kinetic_energy(arm, x, qd) + 0.5 * node_mass * (planar_arm::jacobian(arm, x) * qd).squaredNorm();
  };
  const double h = 1e-6;
  Eigen::Vector2d g;
  for (int k = 0; k < 2; ++k) {
    Eigen::Vector2d dq = Eigen::Vector2d::Zero();
    dq[k] = h;
    g[k] = (t(q + dq) - t(q - dq)) / (2 * h);
  }
  return g;
}

// r of the generalized-momentum observer at this call: the torque of the previous call acted
// over dt since then (sample and hold), integrated with that call's dT/dq and r.
Eigen::Vector2d ContactController::observe(const Eigen::Vector2d& q, const Eigen::Vector2d& qd, double dt) {
  if (!(options_.g_observer > 0)) return Eigen::Vector2d::Zero();
  const Eigen::Vector2d pm = observer_momentum(arm_, options_.node_mass, q, qd);
  if (!observer_started_ || !(dt >= 0) || !std::isfinite(dt)) {
    observer_started_ = true;
    p0_ = pm;
    integral_.setZero();
    pending_.setZero();
    return Eigen::Vector2d::Zero();
  }
  integral_ += dt * pending_;
  return options_.g_observer * (pm - p0_ - integral_);
}

void ContactController::observed(const Eigen::Vector2d& q, const Eigen::Vector2d& qd, const ControlOutput& out) {
  if (!(options_.g_observer > 0)) return;
  pending_ = out.tau + observer_kinetic_gradient(arm_, options_.node_mass, q, qd) + out.g_hat;
  if (!pending_.allFinite()) observer_started_ = false;
}

ControlOutput ContactController::compute(const Eigen::Vector2d& q, const Eigen::Vector2d& qd, const Eigen::Vector2d& p_d,
                                         double dt) {
  ControlOutput out;
  out.g_hat = observe(q, qd, dt);
  const Eigen::Matrix2d j = planar_arm::jacobian(arm_, q);
  out.e = planar_arm::forward(arm_, q) - p_d;
  out.edot = j * qd;
  out.dv = dv(out.e, out.edot);
  const Eigen::Vector2d v = -options_.kd * out.edot - options_.kp * out.e + out.dv;
  const Eigen::Vector2d qdd = j.inverse() * (v - planar_arm::jacobian_dot_qdot(arm_, q, qd));
  out = torques(q, qd, qdd, v, out);
  observed(q, qd, out);
  return out;
}

void ContactController::start_estimation(const contact_planner::TargetCurve* curve, double sigma0) {
  if (!curve) throw std::invalid_argument("start_estimation: no curve");
  curve_ = curve;
  sigma_ = sigma0;
  sigma0_ = sigma0;
  sigma_dot_ = 0.0;
}

ControlOutput ContactController::compute_estimated(const Eigen::Vector2d& q, const Eigen::Vector2d& qd, double dt) {
  if (!curve_) throw std::logic_error("compute_estimated: start_estimation first");
  ControlOutput out;
  out.g_hat = observe(q, qd, dt);
  const Eigen::Matrix2d j = planar_arm::jacobian(arm_, q);
  const Eigen::Vector2d c1 = curve_->d1(sigma_);
  out.e = planar_arm::forward(arm_, q) - curve_->point(sigma_);
  out.edot = j * qd - c1 * sigma_dot_;
  const Eigen::Matrix<double, 2, 3> js = shape_jacobian(arm_, *curve_, q, sigma_);
  const Eigen::Vector2d jsdot_rdot = planar_arm::jacobian_dot_qdot(arm_, q, qd) - curve_->d2(sigma_) * sigma_dot_ * sigma_dot_;
  const Eigen::Matrix<double, 3, 2> pinv = js.transpose() * (js * js.transpose()).inverse();
  out.dv = dv(out.e, out.edot);
  // The minimum-norm solution leaves the null space of J_S (the contact sliding along the
  // curve with sigma^) undamped; a K_d damping of r' projected onto it keeps the drift the
  // dough's unmodelled drag excites from running the arm out of its workspace (docs/dough.md).
  Eigen::Vector3d rd(qd[0], qd[1], sigma_dot_);
  const Eigen::Matrix3d null = Eigen::Matrix3d::Identity() - pinv * js;
  // The anchor pulls sigma^ back to sigma0 along the null space (sigma^ and the contact together).
  double ds = sigma_ - sigma0_;
  ds -= std::round(ds);
  const Eigen::Vector3d rdd = pinv * (-jsdot_rdot - options_.kd * out.edot - options_.kp * out.e + out.dv) -
                              null * (options_.kd * rd + Eigen::Vector3d(0.0, 0.0, options_.anchor * ds));
  // sigma^ dynamics (4.14, M_sigma = 1), semi-implicit Euler.
  sigma_dot_ += dt * rdd[2];
  sigma_ += dt * sigma_dot_;
  sigma_ -= std::floor(sigma_);
  const Eigen::Vector2d qdd = rdd.head<2>();
  const Eigen::Vector2d pdd = j * qdd + planar_arm::jacobian_dot_qdot(arm_, q, qd);
  out = torques(q, qd, qdd, pdd, out);
  observed(q, qd, out);
  return out;
}

Eigen::Matrix<double, 2, 3> shape_jacobian(const planar_arm::TwoLinkParams& arm, const contact_planner::TargetCurve& curve,
                                           const Eigen::Vector2d& q, double sigma) {
  Eigen::Matrix<double, 2, 3> js;
  js.leftCols<2>() = planar_arm::jacobian(arm, q);
  js.col(2) = -curve.d1(sigma);
  return js;
}

}  // namespace pliant::shape_controller
