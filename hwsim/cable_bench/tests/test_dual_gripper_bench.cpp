// Dual-gripper cable bench physics: velocity and workspace limits, watchdog, taut cable stops
// the arms, random targets within the drawing ranges.
#include <gtest/gtest.h>

#include <cmath>

#include "hwsim/cable_bench/dual_gripper_bench.hpp"

namespace pliant::hwsim {
namespace {

constexpr double kDt = 0.01;

TEST(DualGripperBench, FollowsCommandWithinLimits) {
  DualGripperOptions o;
  DualGripperBench b(o);
  const double x0 = b.right().x;
  double t = 0.0;
  for (int i = 0; i < 100; ++i, t += kDt) {
    b.command({0, 0, 0}, {0.01, 0.0, 0.0}, t);
    EXPECT_FALSE(b.step(t, kDt));
  }
  EXPECT_NEAR(b.right().x - x0, 0.01, 1e-9);
  EXPECT_NEAR(b.right_velocity().x, 0.01, 1e-9);
  // Beyond the speed limit: clipped and flagged.
  b.command({0.0, 1.0, 0.0}, {0, 0, 0}, t);
  EXPECT_TRUE(b.step(t, kDt));
  EXPECT_NEAR(b.left_velocity().y, o.max_linear_speed, 1e-9);
  EXPECT_EQ(b.counters().clipped_velocity, 1u);
}

TEST(DualGripperBench, StaleCommandStops) {
  DualGripperOptions o;
  DualGripperBench b(o);
  b.command({0.01, 0, 0}, {0, 0, 0}, 0.0);
  b.step(0.0, kDt);
  EXPECT_NEAR(b.left_velocity().x, 0.01, 1e-9);
  const double x = b.left().x;
  b.step(o.command_timeout + 0.01, kDt);  // no command since t = 0
  EXPECT_EQ(b.left_velocity().x, 0.0);
  EXPECT_EQ(b.left().x, x);
  EXPECT_EQ(b.counters().stale_steps, 1u);
}

TEST(DualGripperBench, TautCableStopsTheArms) {
  DualGripperOptions o;
  DualGripperBench b(o);
  double t = 0.0;
  for (int i = 0; i < 2000; ++i, t += kDt) {  // pull apart for 20 s at 5 cm/s
    b.command({-0.05, 0, 0}, {0.05, 0, 0}, t);
    b.step(t, kDt);
  }
  const double d = b.right().x - b.left().x;
  EXPECT_LT(d, o.cable.length);
  EXPECT_GT(d, 0.95 * o.cable.length);
  EXPECT_TRUE(b.saturated());
  EXPECT_GT(b.counters().infeasible + b.counters().solve_failures, 0u);
  EXPECT_EQ(b.right_velocity().x, 0.0);
}

TEST(DualGripperBench, WorkspaceClipsAndNonFiniteIsZero) {
  DualGripperOptions o;
  o.workspace_half_y = 0.01;
  DualGripperBench b(o);
  double t = 0;
  for (int i = 0; i < 100; ++i, t += kDt) {
    b.command({0, 0.05, 0}, {0, 0.05, 0}, t);
    b.step(t, kDt);
  }
  EXPECT_NEAR(b.left().y, 0.01, 1e-12);
  EXPECT_GT(b.counters().clipped_workspace, 0u);
  b.command({std::nan(""), 0, 0}, {0, 0, 0}, t);
  b.step(t, kDt);
  EXPECT_EQ(b.counters().non_finite, 1u);
  EXPECT_EQ(b.left_velocity().x, 0.0);
}

TEST(DualGripperBench, RandomTargetsWithinRanges) {
  DualGripperOptions o;
  std::mt19937_64 rng(7);
  const double L = o.cable.length;
  for (int k = 0; k < 10; ++k) {
    const CableTarget t = DualGripperBench::draw_target(o, rng, 0.15, 30.0 * M_PI / 180.0, 100, nullptr);
    EXPECT_LE(std::abs(t.left.x - o.left_start.x), 0.15 * L);
    EXPECT_LE(std::abs(t.right.y - o.right_start.y), 0.15 * L);
    EXPECT_LE(std::abs(t.left.theta - o.left_start.theta), 30.0 * M_PI / 180.0);
    ASSERT_EQ(t.centreline.size(), 100u);
    EXPECT_NEAR(t.centreline.front().x(), t.left.x, 1e-12);
    EXPECT_NEAR((t.centreline.back() - Eigen::Vector2d(t.right.x, t.right.y)).norm(), 0.0, 1e-8);
  }
  EXPECT_THROW(DualGripperBench::draw_target(o, rng, 0.15, 0.5, 100, [](const auto&) { return false; }, 5),
               std::runtime_error);
}

// Given poses reach the same shape as the draw that produced them; unreachable poses say why.
TEST(DualGripperBench, TargetAtGivenPoses) {
  DualGripperOptions o;
  std::mt19937_64 rng(3);
  const CableTarget drawn = DualGripperBench::draw_target(o, rng, 0.15, 0.5, 100, nullptr);
  const CableTarget given = DualGripperBench::target_at(o, drawn.left, drawn.right, 100);
  ASSERT_EQ(given.centreline.size(), 100u);
  for (std::size_t i = 0; i < 100; ++i) EXPECT_NEAR((given.centreline[i] - drawn.centreline[i]).norm(), 0.0, 1e-12);
  EXPECT_GT(given.energy, 0.0);  // a bent shape, the one the centreline samples
  EXPECT_NEAR(given.energy, drawn.energy, 1e-12 * drawn.energy);
  auto message = [&](GripperPose l, GripperPose r) {
    try {
      DualGripperBench::target_at(o, l, r, 100);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no throw");
  };
  EXPECT_NE(message({-0.3, 0, 0}, {0.3, 0, 0}).find("target poses"), std::string::npos);  // 0.6 m apart > L
  EXPECT_NE(message({-0.1, 0.3, 0}, {0.1, 0, 0}).find("outside the workspace"), std::string::npos);
}

}  // namespace
}  // namespace pliant::hwsim
