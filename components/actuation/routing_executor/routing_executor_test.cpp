// The executor's core without DDS (routing_executor.hpp): the pose-error velocity law, the path
// follower and the stall of a primitive whose gripper stops (a taut cable).
#include "actuation/routing_executor/routing_executor.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace pliant::actuation::routing {
namespace {

TEST(PoseVelocity, EveryAxisArrivesAtOnceWithinThePerAxisLimits) {
  FollowerOptions o;
  // 40 mm in x, 10 mm in y, 0.1 rad: x is the longest (0.8 s at 0.05 m/s).
  const Velocity2 v = pose_velocity({0, 0, 0}, {0.04, -0.01, 0.1}, 0.0, o);
  EXPECT_DOUBLE_EQ(v.vx, 0.05);
  EXPECT_DOUBLE_EQ(v.vy, -0.0125);
  EXPECT_DOUBLE_EQ(v.w, 0.125);
  // A rotation of 1 rad dominates: 2 s at 0.5 rad/s.
  const Velocity2 r = pose_velocity({0, 0, 3.0}, {0.01, 0, 3.0 + 1.0 - 2 * M_PI}, 0.0, o);
  EXPECT_DOUBLE_EQ(r.w, 0.5) << "the angle error is wrapped";
  EXPECT_DOUBLE_EQ(r.vx, 0.005);
  // Near the goal the time constant bounds the speed: e / 0.15 s.
  const Velocity2 g = pose_velocity({0, 0, 0}, {0.003, 0, 0}, o.time_constant, o);
  EXPECT_DOUBLE_EQ(g.vx, 0.003 / 0.15);
  EXPECT_TRUE(pose_velocity({1, 2, 3}, {1, 2, 3}, 0.0, o).zero());
}

TEST(PathFollower, PassesIntermediateWaypointsAndStopsAtTheLast) {
  PathFollower f;
  f.reset({{0, 0, 0}, {0.02, 0, 0}, {0.02, 0.02, 0}});
  Pose2 m;
  int steps = 0;
  for (; steps < 500 && !f.done(); ++steps) {
    const Velocity2 v = f.step(m);
    EXPECT_LE(std::abs(v.vx), 0.05 + 1e-12);
    EXPECT_LE(std::abs(v.vy), 0.05 + 1e-12);
    m.x += v.vx * 0.01;
    m.y += v.vy * 0.01;
  }
  ASSERT_TRUE(f.done());
  EXPECT_NEAR(m.x, 0.02, 0.0015);
  EXPECT_NEAR(m.y, 0.02, 0.0015);
  // 2 x 20 mm at 50 mm/s = 0.8 s, plus the approach of the last pose (~0.3 s).
  EXPECT_GT(steps, 75);
  EXPECT_LT(steps, 130);
  EXPECT_TRUE(f.step(m).zero());
}

TEST(RoutingExecutor, AStalledPrimitiveEndsItsContactAndIsVerified) {
  ExecutorOptions o;
  o.max_replans = 0;
  RoutingExecutor ex(o, {{0, 1, M_PI / 2}});
  Plan p;
  p.ok = true;
  p.primitives = {{PrimitiveKind::kMove, 0, true, {{0, 0, 0}, {0.1, 0, 0}}},
                  {PrimitiveKind::kHoldRotate, 0, true, {{0.1, 0, 0}, {0.1, 0, 1.0}}}};
  std::int64_t t = 0;
  const std::int64_t dt = 20'000'000;
  ex.observe_plan(p, t);
  ViewObservation v;
  v.ok = true;
  v.contacts = {{0, true, 1, M_PI / 2}};
  for (int k = 0; k < 200 && ex.phase() != Phase::kVerifying; ++k, t += dt) {
    ex.observe_pose({0, 0, 0}, t);  // the arm does not move
    v.stamp_ns = t;
    ex.observe_view(v, t);
    const auto out = ex.tick(t, false);
    if (ex.phase() == Phase::kExecuting) {
      EXPECT_GT(out.m.vx, 0.0);
    }
  }
  ASSERT_EQ(ex.phase(), Phase::kVerifying);
  EXPECT_EQ(ex.stalls(), 1u);
  EXPECT_EQ(ex.primitive(), 1u) << "skips to the contact's last primitive";
  EXPECT_EQ(ex.status().reason, "contact 0: primitive 0 (move) stalled at waypoint 1 of 2");
  // The view shows the contact made anyway: DONE after the settle.
  for (int k = 0; k < 50 && ex.phase() == Phase::kVerifying; ++k, t += dt) {
    ex.observe_pose({0, 0, 0}, t);
    v.stamp_ns = t;
    ex.observe_view(v, t);
    EXPECT_TRUE(ex.tick(t, false).m.zero());
  }
  EXPECT_EQ(ex.phase(), Phase::kDone);
  EXPECT_EQ(ex.status().contacts_made, 1u);
}

TEST(RoutingExecutor, InvalidOptionsAreRefusedNamingThem) {
  ExecutorOptions o;
  o.wrap_tolerance = 0;
  EXPECT_THROW(RoutingExecutor(o, {}), std::invalid_argument);
  o = {};
  o.follower.goal_tolerance = 0.01;
  try {
    RoutingExecutor ex(o, {});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "follower options: need goal_tolerance <= waypoint_tolerance");
  }
}

}  // namespace
}  // namespace pliant::actuation::routing
