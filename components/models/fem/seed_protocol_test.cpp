// The seed's sensing poses (seed_protocol.hpp): the counts and planes of §4.1 and the rig's
// object-to-base mapping that foam_motion's `pose` and foam_eval share.
#include "models/fem/seed_protocol.hpp"

#include <gtest/gtest.h>

namespace {
using pliant::fem::rig_object_to_base;
using pliant::fem::seed_sensing_pose;
using pliant::fem::seed_sensing_poses;

TEST(SeedProtocol, BarsHaveSixPosesInTheXzPlaneBlocksThreeAlongZ) {
  const auto bar = seed_sensing_poses("bar");
  ASSERT_EQ(bar.size(), 6u);
  for (const auto& p : bar) {
    EXPECT_EQ(p.y(), 0.0);
    EXPECT_NE(p.z(), 0.0);
  }
  const auto block = seed_sensing_poses("block");
  ASSERT_EQ(block.size(), 3u);
  for (const auto& p : block) {
    EXPECT_EQ(p.x(), 0.0);
    EXPECT_EQ(p.y(), 0.0);
    EXPECT_NE(p.z(), 0.0);
  }
  EXPECT_EQ(seed_sensing_pose("bar", 4), bar[3]);
}

TEST(SeedProtocol, AnUnknownPoseOrObjectIsRefusedByName) {
  try {
    (void)seed_sensing_pose("block", 4);
    FAIL() << "pose 4 of the block accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("1..3"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)seed_sensing_pose("bar", 0), std::invalid_argument);
  EXPECT_THROW((void)seed_sensing_poses("cube"), std::invalid_argument);
}

TEST(SeedProtocol, TheRigYawsTheObjectNinetyDegreesAboutBaseZ) {
  // Object x (along the bar) is base +y, object y is base -x, z stays z (pose_servo's base_R_object).
  EXPECT_EQ(rig_object_to_base({1.0, 0.0, 0.0}), Eigen::Vector3d(0.0, 1.0, 0.0));
  EXPECT_EQ(rig_object_to_base({0.0, 1.0, 0.0}), Eigen::Vector3d(-1.0, 0.0, 0.0));
  EXPECT_EQ(rig_object_to_base({0.0, 0.0, 1.0}), Eigen::Vector3d(0.0, 0.0, 1.0));
}
}  // namespace
