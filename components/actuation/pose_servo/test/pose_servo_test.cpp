#include "actuation/pose_servo/pose_servo.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace pliant::pose_servo {
namespace {

const Eigen::Quaterniond I = Eigen::Quaterniond::Identity();

TEST(PoseServo, ProportionalOnPositionOnlyBySeedGains) {
  const ServoOptions o;
  const Eigen::Quaterniond tilted(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()));
  const ServoCommand c = servo_update({0, 0, 0}, I, {0.04, 0.0, -0.02}, tilted, I, true, o);
  EXPECT_FALSE(c.holding);
  EXPECT_FALSE(c.within_tolerance);
  EXPECT_LT((c.twist_object.head<3>() - Eigen::Vector3d(0.01, 0.0, -0.005)).norm(), 1e-15);
  EXPECT_EQ(c.twist_object.tail<3>(), Eigen::Vector3d::Zero());  // orientation gain 0 (seed)
  EXPECT_NEAR(c.error(3), 0.3, 1e-12);
}

TEST(PoseServo, SaturatesPerAxisAndRotatesIntoTheBase) {
  ServoOptions o;
  o.gain << 1, 1, 1, 1, 1, 1;
  o.max_linear = Eigen::Vector3d::Constant(0.05);
  const Eigen::Quaterniond base(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));
  const ServoCommand c = servo_update({0, 0, 0}, I, {0.2, 0.01, 0.0}, I, base, true, o);
  EXPECT_TRUE(c.saturated);
  EXPECT_DOUBLE_EQ(c.twist_object(0), 0.05);
  EXPECT_DOUBLE_EQ(c.twist_object(1), 0.01);
  EXPECT_LT((c.twist_base.head<3>() - Eigen::Vector3d(-0.01, 0.05, 0.0)).norm(), 1e-15);  // x_o -> y_b
}

TEST(PoseServo, StopsWithinFiveMillimetresAndOneDegreePerAxis) {
  const ServoOptions o;
  const Eigen::Quaterniond small(Eigen::AngleAxisd(0.9 * M_PI / 180, Eigen::Vector3d::UnitY()));
  const Eigen::Quaterniond big(Eigen::AngleAxisd(1.1 * M_PI / 180, Eigen::Vector3d::UnitY()));
  ServoCommand c = servo_update({0, 0, 0}, I, {0.0049, -0.0049, 0.0049}, small, I, true, o);
  EXPECT_TRUE(c.within_tolerance);
  EXPECT_EQ(c.twist_base, Vector6::Zero());
  c = servo_update({0, 0, 0}, I, {0.0051, 0, 0}, I, I, true, o);
  EXPECT_FALSE(c.within_tolerance);
  c = servo_update({0, 0, 0}, I, {0.0, 0, 0}, big, I, true, o);
  EXPECT_FALSE(c.within_tolerance);  // not within 1 deg: the error is reported, the twist is 0 (gain 0)
  EXPECT_EQ(c.twist_base, Vector6::Zero());
}

TEST(PoseServo, HoldsOnInvalidOrNaNInput) {
  const ServoOptions o;
  ServoCommand c = servo_update({0, 0, 0}, I, {0.1, 0, 0}, I, I, false, o);
  EXPECT_TRUE(c.holding);
  EXPECT_EQ(c.twist_base, Vector6::Zero());
  c = servo_update({std::nan(""), 0, 0}, I, {0.1, 0, 0}, I, I, true, o);
  EXPECT_TRUE(c.holding);
  EXPECT_EQ(c.twist_base, Vector6::Zero());
  ServoOptions bad;
  bad.gain(0) = -1;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}

TEST(PoseServo, ClosedLoopOnAnIntegratorSettlesWithoutOvershoot) {
  // Plant x' = twist (the grasp follows the arm): first-order convergence at 0.25 1/s, stop at 5 mm.
  const ServoOptions o;
  Eigen::Vector3d x(0, 0, 0);
  const Eigen::Vector3d target(0.05, 0.0, 0.08);
  double t = 0.0;
  for (; t < 60.0; t += 0.01) {
    const ServoCommand c = servo_update(x, I, target, I, I, true, o);
    if (c.within_tolerance) break;
    x += 0.01 * c.twist_object.head<3>();
  }
  EXPECT_LE(((target - x).array().abs() <= 0.005).all(), true);
  EXPECT_NEAR(t, std::log(0.08 / 0.005) / 0.25, 0.1);  // slowest axis: ln(80/5)/0.25 = 11.1 s
  EXPECT_TRUE(((target - x).array() >= 0.0).all());  // no overshoot
}

}  // namespace
}  // namespace pliant::pose_servo

namespace pliant::pose_servo {
namespace {
TEST(PoseServo, ResumeBandHoldsTheStopUntilTheErrorLeavesIt) {
  ServoOptions o;
  o.stop_position = 0.002;
  o.resume_position = 0.004;
  const Eigen::Quaterniond Id = Eigen::Quaterniond::Identity();
  // Moving: 3 mm is outside the stop band.
  EXPECT_FALSE(servo_update({0, 0, 0}, Id, {0, 0, 0.003}, Id, Id, true, o, false).within_tolerance);
  // Stopped: 3 mm stays stopped (inside the resume band), 4.5 mm servos again.
  ServoCommand c = servo_update({0, 0, 0}, Id, {0, 0, 0.003}, Id, Id, true, o, true);
  EXPECT_TRUE(c.within_tolerance);
  EXPECT_EQ(c.twist_base, Vector6::Zero());
  EXPECT_FALSE(servo_update({0, 0, 0}, Id, {0, 0, 0.0045}, Id, Id, true, o, true).within_tolerance);
  o.resume_position = 0.001;
  EXPECT_THROW(o.validate(), std::invalid_argument);
}

TEST(PoseServo, SettleTimeKeepsAStopBeforeTheResumeBandDecides) {
  ServoOptions o;
  o.stop_position = 0.001;
  o.resume_position = 0.003;
  o.settle_time = 1.2;
  // 4 mm is outside the resume band: moving, it servos; stopped 0.5 s ago, the stop is kept
  // (zero twist, the error still reported); stopped 1.2 s ago, the band decides and it servos.
  EXPECT_FALSE(servo_update({0, 0, 0}, I, {0, 0, 0.004}, I, I, true, o, false, 0.5).within_tolerance);
  const ServoCommand kept = servo_update({0, 0, 0}, I, {0, 0, 0.004}, I, I, true, o, true, 0.5);
  EXPECT_TRUE(kept.within_tolerance);
  EXPECT_EQ(kept.twist_object, Vector6::Zero());
  EXPECT_EQ(kept.twist_base, Vector6::Zero());
  EXPECT_DOUBLE_EQ(kept.error(2), 0.004);
  const ServoCommand resumed = servo_update({0, 0, 0}, I, {0, 0, 0.004}, I, I, true, o, true, 1.2);
  EXPECT_FALSE(resumed.within_tolerance);
  EXPECT_DOUBLE_EQ(resumed.twist_object(2), 0.25 * 0.004);
  // Invalid input still holds at once, settling or not.
  EXPECT_TRUE(servo_update({0, 0, 0}, I, {0, 0, 0.004}, I, I, false, o, true, 0.5).holding);
  o.settle_time = -1.0;
  EXPECT_THROW(o.validate(), std::invalid_argument);
}
}  // namespace
}  // namespace pliant::pose_servo

namespace pliant::pose_servo {
namespace {
TEST(PoseServo, CommandHistoryCorrectsAMovingAverageOfTheMotionExactly) {
  // 20 mm/s along z for 1 s from t = 1, then still. An estimate of the position averaged over
  // W = 1 s around its stamp s is mean(p, s - 0.5, s + 0.5); estimate + correction = p(now).
  CommandHistory h(1.0);
  const double dt = 0.01;
  for (int k = 0; k <= 400; ++k) {
    const double t = k * dt;
    h.add(t, Eigen::Vector3d(0, 0, t >= 1.0 - 1e-9 && t < 2.0 - 1e-9 ? 0.02 : 0.0));
  }
  EXPECT_NEAR(h.position(1.5).z(), 0.010, 1e-12);
  EXPECT_NEAR(h.position(3.0).z(), 0.020, 1e-12);
  auto true_p = [](double t) { return 0.02 * std::clamp(t - 1.0, 0.0, 1.0); };
  auto averaged = [&](double s) {  // the estimate: the true position averaged over the window
    double sum = 0.0;
    const int n = 1000;
    for (int i = 0; i < n; ++i) sum += true_p(s - 0.5 + (i + 0.5) / n);
    return sum / n;
  };
  for (double now : {1.3, 1.7, 2.0, 2.4, 2.9}) {
    const double stamp = now - 0.5;  // the window ends at the newest sample
    EXPECT_NEAR(averaged(stamp) + h.correction(now, stamp).z(), true_p(now), 1e-5) << "now " << now;
  }
  // Still for a whole window: the correction is exactly zero, the estimate alone decides.
  EXPECT_EQ(h.correction(3.5, 3.0), Eigen::Vector3d::Zero());
  // Nothing commanded yet, out-of-order and non-finite input: no correction, no throw.
  CommandHistory e(0.5);
  EXPECT_EQ(e.correction(1.0, 0.5), Eigen::Vector3d::Zero());
  e.add(1.0, {0.01, 0, 0});
  e.add(0.5, {1.0, 0, 0});
  e.add(NAN, {1.0, 0, 0});
  EXPECT_NEAR(e.position(2.0).x(), 0.01, 1e-12);
  EXPECT_THROW(CommandHistory(0.0), std::invalid_argument);
  EXPECT_THROW(CommandHistory(1.0, 0.5), std::invalid_argument);
}

TEST(PoseServo, AccelerationLimitRampsTheTwistButNeverDelaysAHold) {
  ServoOptions o;
  o.gain << 3, 3, 3, 0, 0, 0;
  o.max_linear_acceleration = 0.2;
  const Eigen::Quaterniond Id = Eigen::Quaterniond::Identity();
  const Eigen::Quaterniond yaw(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));
  const ServoCommand want = servo_update({0, 0, 0}, Id, {0.03, 0, 0.03}, Id, yaw, true, o);
  ASSERT_NEAR(want.twist_object(2), 0.09, 1e-12);
  const ServoCommand c = limit_acceleration(want, Vector6::Zero(), 0.01, yaw, o);
  EXPECT_NEAR(c.twist_object(0), 0.002, 1e-12);  // 0.2 m/s^2 x 10 ms
  EXPECT_NEAR(c.twist_object(2), 0.002, 1e-12);
  EXPECT_NEAR(c.twist_base(1), 0.002, 1e-12);    // rotated again: object x is base y
  ServoCommand hold;
  hold.holding = true;
  Vector6 moving = Vector6::Zero();
  moving(2) = 0.05;
  EXPECT_EQ(limit_acceleration(hold, moving, 0.01, Id, o).twist_object, Vector6::Zero());
  o.max_linear_acceleration = 0.0;
  EXPECT_EQ(limit_acceleration(want, Vector6::Zero(), 0.01, yaw, o).twist_object, want.twist_object);
  o.max_linear_acceleration = -1.0;
  EXPECT_THROW(o.validate(), std::invalid_argument);
}
}  // namespace
}  // namespace pliant::pose_servo
