// pose_servo in-process (runtime::testing::ComponentHarness, DDS domain 92): servoes towards
// rest + target_offset in the base frame, holds (zero twist) on a stale or NaN pose and on a stop.
#include "actuation/pose_servo/pose_servo_component.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "pliant/idl/blind_fem_traits.hpp"
#include "pliant/idl/common_traits.hpp"
#include "pliant/runtime/testing.hpp"

namespace pliant::pose_servo {
namespace {

namespace rt = pliant::runtime;
constexpr int kDomain = 92;  // issue 15: 91-93

// The harness of one pose_servo instance on this test's domain with `params`.
rt::testing::HarnessOptions servo_harness(std::vector<std::pair<std::string, std::string>> params) {
  rt::testing::HarnessOptions o;
  o.name = "servo";
  o.type = "pose_servo";
  o.domain = kDomain;
  o.params = std::move(params);
  return o;
}

common::PoseStamped pose(double x, double y, double z) {
  common::PoseStamped p;
  p.header().frame_id("object");
  p.pose().position().x(x);
  p.pose().position().y(y);
  p.pose().position().z(z);
  p.pose().orientation().w(1.0);
  return p;
}

TEST(PoseServoComponent, ServoesHoldsWhenStaleOrNaNAndObeysStop) {
  rt::testing::HarnessOptions o =
      servo_harness({{"target_offset", "0.04 0 -0.02"}, {"base_R_object", "0.70710678118654752 0 0 0.70710678118654752"}});
  rt::testing::ComponentHarness h(o, make_pose_servo);
  h.activate();
  h.inject("pose", pose(0.41, 0.03, 0.06));  // the rest pose
  h.step(0.01);
  auto tw = h.outputs<common::TwistStamped>("ee_cmd_vel");
  ASSERT_FALSE(tw.empty());
  EXPECT_NEAR(tw.back().twist().linear().x(), 0.0, 1e-12);  // at rest: offset target not yet reached
  // The object's x is the base's y (90 deg about z): 0.25 * 0.04 = 0.01 m/s along +y_base.
  EXPECT_NEAR(tw.back().twist().linear().y(), 0.01, 1e-9);
  EXPECT_NEAR(tw.back().twist().linear().z(), -0.005, 1e-9);
  // Stale: no pose for longer than input_timeout (0.2 s).
  h.advance(0.3);
  h.step(0.01);
  tw = h.outputs<common::TwistStamped>("ee_cmd_vel");
  EXPECT_EQ(tw.back().twist().linear().y(), 0.0);
  // NaN pose: hold.
  h.inject("pose", pose(std::nan(""), 0.03, 0.06));
  h.step(0.01);
  tw = h.outputs<common::TwistStamped>("ee_cmd_vel");
  EXPECT_EQ(tw.back().twist().linear().y(), 0.0);
  EXPECT_EQ(tw.back().twist().linear().z(), 0.0);
  // Fresh again, then a stop.
  h.inject("pose", pose(0.43, 0.03, 0.06));
  h.step(0.01);
  tw = h.outputs<common::TwistStamped>("ee_cmd_vel");
  EXPECT_NEAR(tw.back().twist().linear().y(), 0.25 * 0.02, 1e-9);
  h.set_stop(true);
  h.step(0.01);
  tw = h.outputs<common::TwistStamped>("ee_cmd_vel");
  EXPECT_EQ(tw.back().twist().linear().y(), 0.0);
  h.set_stop(false);
  // Within 5 mm on every axis: zero.
  h.inject("pose", pose(0.448, 0.03, 0.042));
  h.step(0.01);
  tw = h.outputs<common::TwistStamped>("ee_cmd_vel");
  EXPECT_EQ(tw.back().twist().linear().y(), 0.0);
  EXPECT_EQ(tw.back().twist().linear().z(), 0.0);
}

TEST(PoseServoComponent, StopsWhileTheEstimatorSaysItsStateIsNonPhysical) {
  rt::testing::HarnessOptions o = servo_harness({{"target_offset", "0.04 0 0"}});
  rt::testing::ComponentHarness h(o, make_pose_servo);
  h.activate();
  estimation::FemMeshState m;
  m.healthy(true);
  h.inject("estimator", m);
  h.inject("pose", pose(0.41, 0.03, 0.06));
  h.step(0.01);
  auto tw = h.outputs<common::TwistStamped>("ee_cmd_vel");
  ASSERT_FALSE(tw.empty());
  EXPECT_NEAR(tw.back().twist().linear().x(), 0.01, 1e-9);
  // fem_deformation refused a step (healthy false) and holds its last good state: zero twist,
  // although the pose is fresh.
  m.healthy(false);
  m.nonphysical(1);
  h.inject("estimator", m);
  h.inject("pose", pose(0.41, 0.03, 0.06));
  h.step(0.01);
  tw = h.outputs<common::TwistStamped>("ee_cmd_vel");
  EXPECT_EQ(tw.back().twist().linear().x(), 0.0);
  // Healthy again: servoing resumes.
  m.healthy(true);
  h.inject("estimator", m);
  h.inject("pose", pose(0.41, 0.03, 0.06));
  h.step(0.01);
  tw = h.outputs<common::TwistStamped>("ee_cmd_vel");
  EXPECT_NEAR(tw.back().twist().linear().x(), 0.01, 1e-9);
}

TEST(PoseServoComponent, SettleTimeKeepsAStopBeforeTheResumeBandIsChecked) {
  rt::testing::HarnessOptions o = servo_harness({{"target_offset", "0 0 0.02"}, {"settle_time", "1.0"}});
  rt::testing::ComponentHarness h(o, make_pose_servo);
  h.activate();
  h.inject("pose", pose(0.41, 0.03, 0.06));  // the rest pose: target z 0.08
  h.step(0.01);
  auto tw = h.outputs<common::TwistStamped>("ee_cmd_vel");
  ASSERT_FALSE(tw.empty());
  EXPECT_NEAR(tw.back().twist().linear().z(), 0.25 * 0.02, 1e-9);
  h.inject("pose", pose(0.41, 0.03, 0.077));  // within 5 mm: stop
  h.step(0.01);
  tw = h.outputs<common::TwistStamped>("ee_cmd_vel");
  EXPECT_EQ(tw.back().twist().linear().z(), 0.0);
  // 0.5 s later the estimate (still catching up with the stop) says 8 mm: the stop holds.
  h.advance(0.5);
  h.inject("pose", pose(0.41, 0.03, 0.072));
  h.step(0.01);
  tw = h.outputs<common::TwistStamped>("ee_cmd_vel");
  EXPECT_EQ(tw.back().twist().linear().z(), 0.0);
  // After the settle time the same error servos again.
  h.advance(0.6);
  h.inject("pose", pose(0.41, 0.03, 0.072));
  h.step(0.01);
  tw = h.outputs<common::TwistStamped>("ee_cmd_vel");
  EXPECT_NEAR(tw.back().twist().linear().z(), 0.25 * 0.008, 1e-9);
}

// The z twist after 0.3 s of servoing on a rest pose stamped at 0 (the estimate lags the
// commanded motion), with the given lag parameters.
double twist_z_after_servoing(const std::vector<std::pair<std::string, std::string>>& lag) {
  rt::testing::HarnessOptions o = servo_harness({{"target_offset", "0 0 0.02"}});
  o.params.insert(o.params.end(), lag.begin(), lag.end());
  rt::testing::ComponentHarness h(o, make_pose_servo);
  h.activate();
  for (int i = 0; i < 30; ++i) {
    h.inject("pose", pose(0.41, 0.03, 0.06));
    h.step(0.01);
  }
  const auto tw = h.outputs<common::TwistStamped>("ee_cmd_vel");
  return tw.empty() ? std::nan("") : tw.back().twist().linear().z();
}

TEST(PoseServoComponent, LagWindowInTheObserversSamplesIsTheSameWindow) {
  const double none = twist_z_after_servoing({});
  const double seconds = twist_z_after_servoing({{"lag_window", "0.5"}});
  const double samples = twist_z_after_servoing({{"lag_window_samples", "250"}, {"force_rate", "500"}});
  EXPECT_NEAR(none, 0.25 * 0.02, 1e-12);  // no lag compensation: the full error
  // Compensated: the servo counts the motion it commanded that the estimate cannot show yet.
  EXPECT_LT(seconds, none - 1e-5);
  EXPECT_EQ(samples, seconds);
  EXPECT_NE(twist_z_after_servoing({{"lag_window_samples", "500"}, {"force_rate", "500"}}), seconds);
}

TEST(PoseServoComponent, RefusesBothLagWindows) {
  rt::testing::HarnessOptions o = servo_harness({{"lag_window", "1.0"}, {"lag_window_samples", "500"}});
  rt::testing::ComponentHarness h(o, make_pose_servo);
  EXPECT_THROW(h.configure(), rt::ConfigureError);
}

TEST(PoseServoComponent, RefusesANonUnitBaseQuaternion) {
  rt::testing::HarnessOptions o = servo_harness({{"base_R_object", "1 1 0 0"}});
  rt::testing::ComponentHarness h(o, make_pose_servo);
  EXPECT_THROW(h.configure(), rt::ConfigureError);
}

}  // namespace
}  // namespace pliant::pose_servo
