// magnetic_tracker component logic: registration, tip offset, status mapping, tool handle
// parsing, duplicate frames, log rate limiting (tracker_conversion.hpp).
#include <gtest/gtest.h>

#include <cmath>

#include "sensing/magnetic_tracker/tracker_conversion.hpp"

using namespace pliant::sensing::tracker;
using pliant::ndi::ToolFrame;
using pliant::ndi::ToolStatus;

namespace {

constexpr double kDeg = 0.017453292519943295;

ToolFrame valid_frame(const Eigen::Vector3d& p_mm, const Eigen::Vector3d& axis) {
  ToolFrame f;
  f.handle = 0x0A;
  f.status = ToolStatus::kValid;
  f.rotation = pliant::ndi::quaternion_from_axis(axis.x(), axis.y(), axis.z());
  for (int i = 0; i < 3; ++i) f.position_mm[i] = p_mm[i];
  f.rms_error = 0.25;  // mm
  f.port_status = 0x31;
  f.frame_number = 77;
  return f;
}

Registration reg(double x, double y, double z, double r, double p, double yw) {
  auto out = registration_from_parameter({x, y, z, r, p, yw});
  EXPECT_TRUE(out.has_value());
  return *out;
}

}  // namespace

TEST(TrackerConversion, IdentityRegistrationConvertsMillimetresToMetres) {
  const auto s = to_task_frame(valid_frame({10.0, -20.0, -300.0}, {0, 0, 1}), Registration{}, 0.0);
  ASSERT_EQ(s.status, SampleStatus::kOk);
  EXPECT_NEAR(s.tip_position.x(), 0.010, 1e-12);
  EXPECT_NEAR(s.tip_position.y(), -0.020, 1e-12);
  EXPECT_NEAR(s.tip_position.z(), -0.300, 1e-12);
  EXPECT_NEAR((s.axis - Eigen::Vector3d::UnitZ()).norm(), 0.0, 1e-9);
  EXPECT_NEAR(s.rms_error, 0.25e-3, 1e-15);
  EXPECT_EQ(s.handle, 0x0A);
  EXPECT_EQ(s.frame_number, 77u);
  EXPECT_EQ(s.port_status, 0x31u);
}

TEST(TrackerConversion, TipOffsetIsAlongTheCoilAxis) {
  const Eigen::Vector3d axis = Eigen::Vector3d(1, 1, 0).normalized();
  const auto s = to_task_frame(valid_frame({0, 0, 0}, axis), Registration{}, 0.005);
  ASSERT_EQ(s.status, SampleStatus::kOk);
  EXPECT_NEAR((s.tip_position - 0.005 * axis).norm(), 0.0, 1e-9);
}

TEST(TrackerConversion, RegistrationTranslationIsInMillimetres) {
  // Task origin at tracker (0, 0, -300) mm: a coil there is at the task origin.
  const auto s = to_task_frame(valid_frame({0, 0, -300}, {0, 0, 1}), reg(0, 0, -300, 0, 0, 0), 0.0);
  EXPECT_NEAR(s.tip_position.norm(), 0.0, 1e-12);
}

TEST(TrackerConversion, RollPitchYawOrderIsRzRyRx) {
  // R = Rz(90) Rx(90) maps task z to tracker +x and task y to tracker +z. (The other order,
  // Rx(90) Rz(90), would map task z to tracker -y.)
  const Registration r = reg(0, 0, 0, 90, 0, 90);
  const Eigen::Matrix3d R = r.rotation;
  EXPECT_NEAR((R * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitX()).norm(), 0.0, 1e-12);
  EXPECT_NEAR((R * Eigen::Vector3d::UnitY() - Eigen::Vector3d::UnitZ()).norm(), 0.0, 1e-12);

  const auto s = to_task_frame(valid_frame({10, 0, 0}, {1, 0, 0}), r, 0.0);
  ASSERT_EQ(s.status, SampleStatus::kOk);
  EXPECT_NEAR((s.tip_position - Eigen::Vector3d(0, 0, 0.010)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((s.axis - Eigen::Vector3d::UnitZ()).norm(), 0.0, 1e-9);
  // The task-frame orientation carries the task-frame axis.
  EXPECT_NEAR((s.orientation * Eigen::Vector3d::UnitZ() - s.axis).norm(), 0.0, 1e-9);
}

TEST(TrackerConversion, PitchAndYawSigns) {
  // Pitch +90 about y takes task z to tracker +x; yaw +90 about z takes task x to tracker +y.
  EXPECT_NEAR((reg(0, 0, 0, 0, 90, 0).rotation * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitX()).norm(), 0.0,
              1e-12);
  EXPECT_NEAR((reg(0, 0, 0, 0, 0, 90).rotation * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 0.0,
              1e-12);
}

TEST(TrackerConversion, RoundTripThroughAGeneralRegistration) {
  // Place a tip and heading in the task frame, move them to the tracker frame as a bench
  // would (coil behind the tip), convert back.
  const Registration r = reg(12.5, -40.0, -310.0, 10.0, -25.0, 140.0);
  const double offset = 0.005;
  const Eigen::Vector3d tip_task(0.004, -0.012, 0.085);
  const Eigen::Vector3d axis_task = Eigen::Vector3d(0.05, 0.2, 1.0).normalized();
  const Eigen::Vector3d axis_tr = r.rotation * axis_task;
  const Eigen::Vector3d coil_tr = r.rotation * tip_task + r.translation - offset * axis_tr;
  const auto s = to_task_frame(valid_frame(coil_tr * 1e3, axis_tr), r, offset);
  ASSERT_EQ(s.status, SampleStatus::kOk);
  EXPECT_NEAR((s.tip_position - tip_task).norm(), 0.0, 1e-9);
  EXPECT_NEAR((s.axis - axis_task).norm(), 0.0, 1e-9);
  EXPECT_NEAR(s.axis.norm(), 1.0, 1e-12);
}

TEST(TrackerConversion, NonOkStatusesCarryNoPose) {
  ToolFrame f = valid_frame({1, 2, 3}, {0, 0, 1});
  f.status = ToolStatus::kMissing;
  f.port_status = 0x31;
  auto s = to_task_frame(f, Registration{}, 0.005);
  EXPECT_EQ(s.status, SampleStatus::kMissing);
  EXPECT_FALSE(s.tip_position.allFinite());
  EXPECT_FALSE(s.axis.allFinite());
  EXPECT_FALSE(std::isfinite(s.rms_error));

  f.port_status = 0x31 | pliant::ndi::port_status::kOutOfVolume;
  s = to_task_frame(f, Registration{}, 0.005);
  EXPECT_EQ(s.status, SampleStatus::kOutOfVolume);
  EXPECT_FALSE(s.tip_position.allFinite());

  // A transform the device reports while flagging it out of volume is not a valid pose.
  f.status = ToolStatus::kValid;
  s = to_task_frame(f, Registration{}, 0.005);
  EXPECT_EQ(s.status, SampleStatus::kOutOfVolume);
  EXPECT_FALSE(s.tip_position.allFinite());

  f.port_status = 0x31;
  f.status = ToolStatus::kDisabled;
  EXPECT_EQ(to_task_frame(f, Registration{}, 0.0).status, SampleStatus::kDisabled);
  f.status = ToolStatus::kUnoccupied;
  EXPECT_EQ(to_task_frame(f, Registration{}, 0.0).status, SampleStatus::kDisabled);
}

TEST(TrackerConversion, GarbageInAValidFrameIsMissing) {
  ToolFrame f = valid_frame({1, 2, 3}, {0, 0, 1});
  f.position_mm[1] = std::nan("");
  EXPECT_EQ(to_task_frame(f, Registration{}, 0.0).status, SampleStatus::kMissing);
  f = valid_frame({1, 2, 3}, {0, 0, 1});
  f.rotation = {0, 0, 0, 0};
  EXPECT_EQ(to_task_frame(f, Registration{}, 0.0).status, SampleStatus::kMissing);
}

TEST(TrackerConversion, UnnormalisedQuaternionGivesAUnitAxis) {
  ToolFrame f = valid_frame({0, 0, 0}, Eigen::Vector3d(0, 1, 1).normalized());
  f.rotation.w *= 1.01;  // TX rounding leaves quaternions slightly off unit length
  f.rotation.x *= 1.01;
  const auto s = to_task_frame(f, Registration{}, 0.0);
  ASSERT_EQ(s.status, SampleStatus::kOk);
  EXPECT_NEAR(s.axis.norm(), 1.0, 1e-12);
}

TEST(TrackerConversion, RegistrationParameterIsChecked) {
  std::string why;
  EXPECT_FALSE(registration_from_parameter({0, 0, 0, 0, 0}, &why).has_value());
  EXPECT_NE(why.find("6 numbers"), std::string::npos);
  EXPECT_FALSE(registration_from_parameter({0, 0, std::nan(""), 0, 0, 0}, &why).has_value());
  const auto r = registration_from_parameter({1, 2, 3, 0, 0, 0});
  ASSERT_TRUE(r.has_value());
  EXPECT_NEAR((r->translation - Eigen::Vector3d(0.001, 0.002, 0.003)).norm(), 0.0, 1e-15);
  // Roll +90 about x takes task y to tracker +z.
  EXPECT_NEAR((rotation_from_rpy(90 * kDeg, 0, 0) * Eigen::Vector3d::UnitY() - Eigen::Vector3d::UnitZ()).norm(), 0.0,
              1e-12);
}

TEST(TrackerConversion, ToolHandleParameter) {
  EXPECT_EQ(parse_tool_handle("auto")->size(), 0u);
  EXPECT_EQ(parse_tool_handle("")->size(), 0u);
  EXPECT_EQ(parse_tool_handle("0A")->at(0), 0x0A);
  EXPECT_EQ(parse_tool_handle("0x0b")->at(0), 0x0B);
  EXPECT_EQ(parse_tool_handle("ff")->at(0), 0xFF);
  std::string why;
  EXPECT_FALSE(parse_tool_handle("zz", &why).has_value());
  EXPECT_NE(why.find("zz"), std::string::npos);
  EXPECT_FALSE(parse_tool_handle("100").has_value());
  EXPECT_FALSE(parse_tool_handle("00").has_value());
  EXPECT_FALSE(parse_tool_handle("0x").has_value());
}

TEST(TrackerConversion, DuplicateFramesAreDroppedPerHandle) {
  DuplicateFrameFilter f;
  EXPECT_TRUE(f.is_new(0x0A, 5));
  EXPECT_FALSE(f.is_new(0x0A, 5));
  EXPECT_TRUE(f.is_new(0x0B, 5));
  EXPECT_TRUE(f.is_new(0x0A, 6));
  EXPECT_TRUE(f.is_new(0x0A, 0));  // numbering restarted (TSTART after a reconnect)
  f.clear();
  EXPECT_TRUE(f.is_new(0x0A, 0));
}

TEST(TrackerConversion, RateLimiter) {
  RateLimiter r(5.0);
  EXPECT_TRUE(r.allow(100.0));
  EXPECT_FALSE(r.allow(101.0));
  EXPECT_FALSE(r.allow(104.9));
  EXPECT_TRUE(r.allow(105.0));
  EXPECT_EQ(r.suppressed(), 2u);
}
