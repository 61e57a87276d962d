#include "models/planar_arm/two_link_arm.hpp"

#include <cmath>
#include <stdexcept>

namespace pliant::planar_arm {

namespace {
bool fail(std::string* why, const char* msg) {
  if (why) *why = msg;
  return false;
}
struct Inertia {
  double a, b, c;  // M11 = a + 2 b cos q2, M12 = c + b cos q2, M22 = c
};
Inertia inertia(const TwoLinkParams& p) {
  const double lc1 = 0.5 * p.l1, lc2 = 0.5 * p.l2;
  const double i1 = p.m1 * p.l1 * p.l1 / 12.0, i2 = p.m2 * p.l2 * p.l2 / 12.0;
  // Link 2 as rod + tip mass: its mass, first and second moments about the elbow.
  const double m2 = p.m2 + p.tip_mass;
  const double s2 = p.m2 * lc2 + p.tip_mass * p.l2;                          // first moment
  const double j2 = i2 + p.m2 * lc2 * lc2 + p.tip_mass * p.l2 * p.l2;       // about the elbow
  Inertia r;
  r.c = j2;
  r.b = p.l1 * s2;
  r.a = i1 + p.m1 * lc1 * lc1 + m2 * p.l1 * p.l1 + j2;
  return r;
}
}  // namespace

bool TwoLinkParams::IsValid(std::string* why) const {
  if (!(l1 > 0 && l2 > 0 && std::isfinite(l1) && std::isfinite(l2))) return fail(why, "link lengths must be finite and > 0");
  if (!(m1 > 0 && m2 > 0 && std::isfinite(m1) && std::isfinite(m2))) return fail(why, "link masses must be finite and > 0");
  if (!(tip_mass >= 0 && std::isfinite(tip_mass))) return fail(why, "tip_mass must be finite and >= 0");
  if (!base.allFinite() || !std::isfinite(base_angle)) return fail(why, "base pose must be finite");
  return true;
}

Eigen::Vector2d forward(const TwoLinkParams& p, const Eigen::Vector2d& q) {
  const double a1 = p.base_angle + q[0], a12 = a1 + q[1];
  return p.base + Eigen::Vector2d(p.l1 * std::cos(a1) + p.l2 * std::cos(a12), p.l1 * std::sin(a1) + p.l2 * std::sin(a12));
}

Eigen::Matrix2d jacobian(const TwoLinkParams& p, const Eigen::Vector2d& q) {
  const double a1 = p.base_angle + q[0], a12 = a1 + q[1];
  Eigen::Matrix2d j;
  j << -p.l1 * std::sin(a1) - p.l2 * std::sin(a12), -p.l2 * std::sin(a12),
      p.l1 * std::cos(a1) + p.l2 * std::cos(a12), p.l2 * std::cos(a12);
  return j;
}

Eigen::Vector2d jacobian_dot_qdot(const TwoLinkParams& p, const Eigen::Vector2d& q, const Eigen::Vector2d& qd) {
  const double a1 = p.base_angle + q[0], a12 = a1 + q[1];
  const double w1 = qd[0], w12 = qd[0] + qd[1];
  return Eigen::Vector2d(-p.l1 * std::cos(a1) * w1 * w1 - p.l2 * std::cos(a12) * w12 * w12,
                         -p.l1 * std::sin(a1) * w1 * w1 - p.l2 * std::sin(a12) * w12 * w12);
}

Eigen::Matrix2d mass_matrix(const TwoLinkParams& p, const Eigen::Vector2d& q) {
  const Inertia in = inertia(p);
  const double c2 = std::cos(q[1]);
  Eigen::Matrix2d m;
  m << in.a + 2.0 * in.b * c2, in.c + in.b * c2, in.c + in.b * c2, in.c;
  return m;
}

Eigen::Vector2d coriolis(const TwoLinkParams& p, const Eigen::Vector2d& q, const Eigen::Vector2d& qd) {
  // From the Christoffel symbols of M: dM11/dq2 = -2 b s2, dM12/dq2 = -b s2.
  const double h = inertia(p).b * std::sin(q[1]);
  return Eigen::Vector2d(-h * (2.0 * qd[0] * qd[1] + qd[1] * qd[1]), h * qd[0] * qd[0]);
}

double kinetic_energy(const TwoLinkParams& p, const Eigen::Vector2d& q, const Eigen::Vector2d& qd) {
  return 0.5 * qd.dot(mass_matrix(p, q) * qd);
}

Eigen::Vector2d forward_dynamics(const TwoLinkParams& p, const Eigen::Vector2d& q, const Eigen::Vector2d& qd,
                                 const Eigen::Vector2d& tau, const Eigen::Vector2d& tip_force) {
  return mass_matrix(p, q).inverse() * (tau - jacobian(p, q).transpose() * tip_force - coriolis(p, q, qd));
}

bool inverse(const TwoLinkParams& p, const Eigen::Vector2d& tip, int elbow, Eigen::Vector2d* q) {
  const Eigen::Vector2d d = tip - p.base;
  const double r2 = d.squaredNorm();
  const double c2 = (r2 - p.l1 * p.l1 - p.l2 * p.l2) / (2.0 * p.l1 * p.l2);
  if (!(c2 >= -1.0 && c2 <= 1.0)) return false;
  const double s2 = (elbow >= 0 ? 1.0 : -1.0) * std::sqrt(std::max(0.0, 1.0 - c2 * c2));
  const double q2 = std::atan2(s2, c2);
  const double phi = std::atan2(d.y(), d.x()) - p.base_angle;
  const double q1 = phi - std::atan2(p.l2 * s2, p.l1 + p.l2 * c2);
  *q = Eigen::Vector2d(std::remainder(q1, 2.0 * M_PI), q2);
  return true;
}

TwoLinkParams ring_mounted(TwoLinkParams link, double angle, double radius, double reach, int elbow,
                           Eigen::Vector2d* q0) {
  const Eigen::Vector2d ray(std::cos(angle), std::sin(angle));
  link.base = (radius + reach) * ray;
  link.base_angle = std::remainder(angle + M_PI, 2.0 * M_PI);
  Eigen::Vector2d q;
  if (!inverse(link, radius * ray, elbow, &q))
    throw std::invalid_argument("planar_arm::ring_mounted: reach " + std::to_string(reach) +
                                " m is outside the arm's workspace");
  if (q0) *q0 = q;
  return link;
}

CartesianDynamics cartesian(const TwoLinkParams& p, const Eigen::Vector2d& q, const Eigen::Vector2d& qd) {
  CartesianDynamics c;
  c.jacobian = jacobian(p, q);
  const double det = c.jacobian.determinant();
  if (!(std::abs(det) > 1e-9)) throw std::domain_error("planar_arm::cartesian: the arm is at a kinematic singularity");
  const Eigen::Matrix2d jinv = c.jacobian.inverse();
  c.mass = jinv.transpose() * mass_matrix(p, q) * jinv;
  c.mass = 0.5 * (c.mass + c.mass.transpose());
  c.bias = jinv.transpose() * coriolis(p, q, qd) - c.mass * jacobian_dot_qdot(p, q, qd);
  return c;
}

}  // namespace pliant::planar_arm
