#include <gtest/gtest.h>

#include "hwsim/foam_bench/lwr_arm.hpp"

using namespace pliant::hwsim;

TEST(LwrArm, ZeroPoseIsStraightUpAtTheDhHeight) {
  const Eigen::Isometry3d T = LwrArm::flange_pose(Vector7d::Zero());
  EXPECT_NEAR((T.translation() - Eigen::Vector3d(0, 0, 0.3105 + 0.4 + 0.39 + 0.078)).norm(), 0.0, 1e-12);
}

TEST(LwrArm, JacobianMatchesFiniteDifferences) {
  Vector7d q;
  q << 0.3, 0.5, -0.2, -1.2, 0.4, 0.7, -0.3;
  const Eigen::Vector3d p(0.055, 0.02, 0.39);
  const Matrix67d J = LwrArm::jacobian(q, p);
  for (int i = 0; i < 7; ++i) {
    Vector7d dq = Vector7d::Zero();
    dq(i) = 1e-6;
    const Eigen::Isometry3d A = LwrArm::flange_pose(q - dq), B = LwrArm::flange_pose(q + dq);
    const Eigen::Vector3d v = ((B * p) - (A * p)) / 2e-6;
    const Eigen::AngleAxisd w(B.linear() * A.linear().transpose());
    EXPECT_NEAR((v - J.block<3, 1>(0, i)).norm(), 0.0, 1e-6);
    EXPECT_NEAR((w.angle() * w.axis() / 2e-6 - J.block<3, 1>(3, i)).norm(), 0.0, 1e-5);
  }
}

TEST(LwrArm, TwistIsTrackedInsideLimitsAndScaledAtThem) {
  LwrArmOptions o;
  o.tool_in_flange.translation() = Eigen::Vector3d(0.055, 0.02, 0.39);
  LwrArm arm(o);
  Vector7d q0;
  q0 << 0.0, 0.6, 0.0, -1.4, 0.0, 1.1, 0.0;
  Eigen::Isometry3d target = LwrArm::flange_pose(q0) * o.tool_in_flange;
  target.translation() += Eigen::Vector3d(0.02, -0.01, 0.03);
  const Vector7d q = arm.inverse_kinematics(target, q0);
  arm.set_joint_positions(q);
  EXPECT_NEAR((arm.tool().translation() - target.translation()).norm(), 0.0, 1e-6);
  // 1 s at 2 cm/s along x: the tool moves 2 cm (minus the servo lag's 0.02 s * 2 cm/s).
  Vector6d tw = Vector6d::Zero();
  tw(0) = 0.02;
  const Eigen::Vector3d p0 = arm.tool().translation();
  for (int k = 0; k < 500; ++k) {
    arm.command(tw, 0.002 * k);
    arm.step(0.002, 0.002 * k);
  }
  const Eigen::Vector3d d = arm.tool().translation() - p0;
  EXPECT_NEAR(d.x(), 0.02 - 0.02 * 0.02, 2e-4);
  EXPECT_NEAR(d.y(), 0.0, 2e-4);
  EXPECT_NEAR(d.z(), 0.0, 2e-4);
  EXPECT_FALSE(arm.limited());
  // A 5 m/s command is scaled to the joint velocity limits.
  tw(0) = 5.0;
  arm.command(tw, 1.0);
  arm.step(0.002, 1.0);
  EXPECT_TRUE(arm.limited());
  for (int i = 0; i < 7; ++i) EXPECT_LE(std::abs(arm.qdot()(i)), o.qdot_max(i) + 1e-9);
  // NaN refused; no command for longer than the timeout: the arm stops.
  tw(0) = std::nan("");
  EXPECT_FALSE(arm.command(tw, 1.002));
  for (int k = 0; k < 300; ++k) arm.step(0.002, 1.002 + 0.002 * k);
  EXPECT_LT(arm.qdot().norm(), 1e-6);
  EXPECT_EQ(arm.timeouts(), 1u);
}
