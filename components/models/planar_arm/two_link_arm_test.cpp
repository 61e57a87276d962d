// Two-link arm: energy conservation without torque, Jacobians against finite differences,
// inverse kinematics round trip, Cartesian form against the joint-space dynamics.
#include <gtest/gtest.h>

#include <cmath>

#include "models/planar_arm/two_link_arm.hpp"

namespace pa = pliant::planar_arm;

namespace {
pa::TwoLinkParams arm() {
  pa::TwoLinkParams p;
  p.l1 = 0.1;
  p.l2 = 0.08;
  p.m1 = 0.5;
  p.m2 = 0.3;
  p.tip_mass = 0.05;
  p.base = {0.12, -0.03};
  p.base_angle = 0.7;
  return p;
}

// Classical RK4 on (q, q') with zero torque.
void rk4(const pa::TwoLinkParams& p, Eigen::Vector2d& q, Eigen::Vector2d& qd, double h) {
  const Eigen::Vector2d z = Eigen::Vector2d::Zero();
  auto acc = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return pa::forward_dynamics(p, a, b, z); };
  const Eigen::Vector2d k1q = qd, k1v = acc(q, qd);
  const Eigen::Vector2d k2q = qd + 0.5 * h * k1v, k2v = acc(q + 0.5 * h * k1q, qd + 0.5 * h * k1v);
  const Eigen::Vector2d k3q = qd + 0.5 * h * k2v, k3v = acc(q + 0.5 * h * k2q, qd + 0.5 * h * k2v);
  const Eigen::Vector2d k4q = qd + h * k3v, k4v = acc(q + h * k3q, qd + h * k3v);
  q += h / 6.0 * (k1q + 2 * k2q + 2 * k3q + k4q);
  qd += h / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v);
}
}  // namespace

TEST(TwoLinkArm, EnergyIsConservedWithoutTorque) {
  const auto p = arm();
  Eigen::Vector2d q(0.3, 1.1), qd(4.0, -7.0);
  const double e0 = pa::kinetic_energy(p, q, qd);
  double worst = 0.0;
  for (int i = 0; i < 4000; ++i) {  // 2 s, several whirls of the elbow
    rk4(p, q, qd, 5e-4);
    worst = std::max(worst, std::abs(pa::kinetic_energy(p, q, qd) - e0) / e0);
  }
  EXPECT_LT(worst, 1e-7);
  // A wrong Coriolis term (e.g. its sign flipped) breaks the conservation by orders more.
  EXPECT_GT(std::abs(q[1] - 1.1), 0.5) << "the elbow must have moved for the check to mean anything";
}

TEST(TwoLinkArm, MassMatrixIsSymmetricPositiveDefinite) {
  const auto p = arm();
  for (double q2 = -3.0; q2 <= 3.0; q2 += 0.5) {
    const Eigen::Matrix2d m = pa::mass_matrix(p, {0.2, q2});
    EXPECT_DOUBLE_EQ(m(0, 1), m(1, 0));
    EXPECT_GT(m(0, 0), 0.0);
    EXPECT_GT(m.determinant(), 0.0);
  }
}

TEST(TwoLinkArm, JacobiansMatchFiniteDifferences) {
  const auto p = arm();
  const Eigen::Vector2d q(0.4, -1.2), qd(1.3, -0.6);
  const double h = 1e-6;
  Eigen::Matrix2d fd;
  for (int k = 0; k < 2; ++k) {
    Eigen::Vector2d dq = Eigen::Vector2d::Zero();
    dq[k] = h;
    fd.col(k) = (pa::forward(p, q + dq) - pa::forward(p, q - dq)) / (2 * h);
  }
  EXPECT_LT((fd - pa::jacobian(p, q)).norm(), 1e-8);
  // J' q' = d/dt (J q') along q' at fixed q'.
  const Eigen::Vector2d jdqd = (pa::jacobian(p, q + h * qd) * qd - pa::jacobian(p, q - h * qd) * qd) / (2 * h);
  EXPECT_LT((jdqd - pa::jacobian_dot_qdot(p, q, qd)).norm(), 1e-7);
}

TEST(TwoLinkArm, InverseKinematicsRoundTripsOnBothBranches) {
  const auto p = arm();
  for (int elbow : {+1, -1}) {
    const Eigen::Vector2d q(0.5, elbow * 1.3);
    Eigen::Vector2d back;
    ASSERT_TRUE(pa::inverse(p, pa::forward(p, q), elbow, &back));
    EXPECT_NEAR(back[0], q[0], 1e-12);
    EXPECT_NEAR(back[1], q[1], 1e-12);
  }
  Eigen::Vector2d untouched(9.0, 9.0);
  EXPECT_FALSE(pa::inverse(p, p.base + Eigen::Vector2d(0.5, 0.0), +1, &untouched));
  EXPECT_EQ(untouched[0], 9.0);
}

TEST(TwoLinkArm, CartesianFormAgreesWithJointDynamics) {
  const auto p = arm();
  const Eigen::Vector2d q(0.2, 1.4), qd(0.9, -2.1), tau(0.3, -0.1), f(1.5, -0.7);
  const Eigen::Vector2d qdd = pa::forward_dynamics(p, q, qd, tau, f);
  const Eigen::Vector2d pdd = pa::jacobian(p, q) * qdd + pa::jacobian_dot_qdot(p, q, qd);
  const auto c = pa::cartesian(p, q, qd);
  const Eigen::Vector2d pdd_x = c.mass.inverse() * (c.jacobian.transpose().inverse() * tau - c.bias - f);
  EXPECT_LT((pdd - pdd_x).norm(), 1e-10 * (1.0 + pdd.norm()));
  EXPECT_THROW(pa::cartesian(p, {0.2, 0.0}, qd), std::domain_error);  // stretched: singular
}
