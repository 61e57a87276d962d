// Cutting the unit readback and the fixture frames into stations.
#include <gtest/gtest.h>

#include "estimation/needle_registration/station_collector.hpp"

namespace pliant::needle_registration {
namespace {

TEST(StationCollector, AveragesTheFramesOfARestAfterTheSettleTime) {
  CollectorOptions o;
  o.settle = 0.3;
  o.min_frames = 5;
  o.frames_per_station = 100;
  StationCollector c(o);
  c.on_unit(0.0, 0.010, 0.0, 0.5, 0.0);  // at rest at 10 mm, 0.5 rad
  for (int k = 0; k < 40; ++k) {
    const double t = 0.025 * k;
    // Frames inside the settle time carry a bias that must not be averaged in.
    const double x = t < 0.3 ? 1.0 : (k % 2 ? 0.101 : 0.099);
    c.on_frame(t, true, Eigen::Vector3d(x, 0.2, 0.3), Eigen::Vector3d(0, 0, 2));
    c.on_unit(t, 0.010, 0.0, 0.5, 0.0);
  }
  c.on_frame(0.9, false, Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ());  // missing: ignored
  c.on_unit(1.0, 0.0101, 0.001, 0.5, 0.0);  // moves
  ASSERT_EQ(c.stations().size(), 1u);
  const Station& s = c.stations()[0];
  EXPECT_DOUBLE_EQ(s.depth, 0.010);
  EXPECT_DOUBLE_EQ(s.angle, 0.5);
  EXPECT_EQ(s.frames, 28);  // t = 0.3 .. 0.975
  EXPECT_NEAR(s.position.x(), 0.1, 1e-4);
  EXPECT_NEAR(s.axis.z(), 1.0, 1e-12);  // unit axes averaged
}

TEST(StationCollector, ClosesAtFramesPerStationAndDropsShortRests) {
  CollectorOptions o;
  o.settle = 0.0;
  o.min_frames = 5;
  o.frames_per_station = 10;
  StationCollector c(o);
  c.on_unit(0.0, 0.0, 0.0, 0.0, 0.0);
  for (int k = 0; k < 30; ++k) c.on_frame(0.025 * k, true, Eigen::Vector3d(0, 0, 0), Eigen::Vector3d::UnitZ());
  ASSERT_EQ(c.stations().size(), 1u);
  EXPECT_EQ(c.stations()[0].frames, 10);
  // A pause of 3 frames between two motions: dropped.
  c.on_unit(1.0, 0.0, 0.0, 0.1, 2.0);
  c.on_unit(1.1, 0.0, 0.0, 0.2, 0.0);
  for (int k = 0; k < 3; ++k) c.on_frame(1.1 + 0.025 * k, true, Eigen::Vector3d(0, 0, 0), Eigen::Vector3d::UnitZ());
  c.on_unit(1.2, 0.0, 0.0, 0.3, 2.0);
  EXPECT_EQ(c.stations().size(), 1u);
  EXPECT_EQ(c.dropped(), 1);
  // A late frame of the closed rest is counted, not averaged into anything.
  c.on_frame(1.15, true, Eigen::Vector3d(0, 0, 0), Eigen::Vector3d::UnitZ());
  EXPECT_EQ(c.late_frames(), 1);
  // finish() closes an open rest.
  c.on_unit(2.0, 0.0, 0.0, 1.0, 0.0);
  for (int k = 0; k < 6; ++k) c.on_frame(2.0 + 0.025 * k, true, Eigen::Vector3d(1, 0, 0), Eigen::Vector3d::UnitZ());
  c.finish();
  ASSERT_EQ(c.stations().size(), 2u);
  EXPECT_DOUBLE_EQ(c.stations()[1].angle, 1.0);
}

}  // namespace
}  // namespace pliant::needle_registration
