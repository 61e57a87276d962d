// cable_routing in-process (runtime::testing::ComponentHarness, DDS domain 73): a usable view
// and a gripper state become a latched plan (revision 0); a replan plans from the current view
// (revision + 1, from the requested contact, or earlier if the view shows it lost); unusable
// views are dropped and counted; no view after a replan request: NO_VIEW; a task naming a pin
// the view lacks: INFEASIBLE with the reason; a malformed task fails configure.
#include "planning/cable_routing/cable_routing_component.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "planning/cable_routing/routing_planner.hpp"
#include "pliant/idl/dlo_traits.hpp"
#include "pliant/idl/routing_traits.hpp"
#include "pliant/runtime/testing.hpp"

namespace pliant::planning::routing {
namespace {

namespace rt = pliant::runtime;
constexpr int kDomain = 73;  // issue 16: cable_routing planner

actuation::DualGripperState grippers(const Pose2& f, const Pose2& m) {
  actuation::DualGripperState s;
  s.header().frame_id("bench");
  s.left_pose().x(f.x);
  s.left_pose().y(f.y);
  s.left_pose().theta(f.theta);
  s.right_pose().x(m.x);
  s.right_pose().y(m.y);
  s.right_pose().theta(m.theta);
  return s;
}

// Pins listed out of pin order on purpose: the planner numbers them by increasing x.
sensing::RoutingView view(const std::vector<Vec2>& cable, sensing::RoutingViewQuality q = sensing::ROUTING_VIEW_OK) {
  sensing::RoutingView v;
  v.header().frame_id("bench");
  v.quality(q);
  if (q != sensing::ROUTING_VIEW_OK) v.reason("pin 2 occluded");
  for (const auto& [x, y] : std::vector<std::pair<double, double>>{{0.08, -0.10}, {-0.05, -0.05}}) {
    sensing::PinSighting p;
    p.center().x(x);
    p.center().y(y);
    p.radius(0.015);
    v.pins().push_back(p);
  }
  for (const auto& c : cable) {
    common::Vector2 p;
    p.x(c.x());
    p.y(c.y());
    v.cable().push_back(p);
  }
  return v;
}

const Pose2 kF{-0.25, 0.0, 0.0}, kM{0.15, 0.0, 0.0};
// A slack cable above both pins, 0.44 m long.
const std::vector<Vec2> kStartCable{{-0.25, 0.0}, {-0.05, 0.09}, {0.15, 0.0}};

rt::testing::HarnessOptions options(const std::string& contacts) {
  rt::testing::HarnessOptions o;
  o.name = "planner";
  o.type = "cable_routing";
  o.domain = kDomain;
  o.params = {{"contacts", contacts}, {"view_wait", "0.5"}, {"cable_length_estimate", "0.6"}};
  return o;
}

TEST(CableRoutingComponent, PlansFromAViewAndReplansOnRequest) {
  rt::testing::ComponentHarness h(options("1:cw:60 2:ccw:90"), make_cable_routing);
  h.activate();
  h.inject("gripper_state", grippers(kF, kM));
  h.inject("view", view(kStartCable, sensing::ROUTING_VIEW_PIN_OCCLUDED));  // dropped
  h.step(0.1);
  EXPECT_TRUE(h.outputs<RoutingPlan>("plan").empty());
  h.inject("view", view(kStartCable));
  h.step(0.1);
  auto plans = h.outputs<RoutingPlan>("plan");
  ASSERT_EQ(plans.size(), 1u);
  const RoutingPlan& p = plans[0];
  ASSERT_EQ(p.status(), ROUTING_PLAN_OK) << p.reason();
  EXPECT_EQ(p.revision(), 0u);
  EXPECT_EQ(p.first_contact(), 0u);
  EXPECT_EQ(p.header().frame_id(), "bench");
  ASSERT_EQ(p.primitives().size(), 8u);
  const RoutingPrimitiveKind kinds[4] = {ROUTING_MOVE, ROUTING_HOLD_ROTATE, ROUTING_HOLD_ROTATE, ROUTING_RELEASE_PULL};
  for (std::size_t i = 0; i < 8; ++i) {
    EXPECT_EQ(p.primitives()[i].kind(), kinds[i % 4]) << i;
    EXPECT_EQ(p.primitives()[i].contact(), i / 4) << i;
    if (i % 4 != 0) {  // a move may let cable out
      EXPECT_EQ(p.primitives()[i].f_closed(), i % 4 != 3) << i;
    }
    EXPECT_GE(p.primitives()[i].path().size(), 2u) << i;
  }
  EXPECT_NEAR(p.primitives()[0].path().front().x(), kM.x, 1e-12);  // from where M is
  ASSERT_EQ(p.acmi_nominal().size(), 2u);
  EXPECT_NEAR(p.acmi_nominal()[0], M_PI - M_PI / 3, 1e-9);
  EXPECT_NEAR(p.acmi_nominal()[1], M_PI / 2, 1e-9);
  EXPECT_GT(p.planning_ms(), 0.0);
  EXPECT_LT(p.planning_ms(), 2000.0);
  // Nothing more without a request.
  h.step(0.1);
  EXPECT_EQ(h.outputs<RoutingPlan>("plan").size(), 1u);

  // Replan of contact 2 with the cable seen around pin 1 cw (M where contact 1's pull ended):
  // the plan starts at contact 2.
  const auto& end1 = p.primitives()[3].path().back();
  const Pose2 m1{end1.x(), end1.y(), end1.theta()};
  PlannerOptions po;
  const auto pins = po.inflate({{Vec2(-0.05, -0.05), 0.015}, {Vec2(0.08, -0.10), 0.015}});
  const TautCable around = taut_cable(kF.p(), pins, {{0, -1}}, m1.p());
  ASSERT_TRUE(around.ok);
  ReplanRequest req;
  req.contact(1);
  req.attempt(1);
  req.reason("pin 2 not touched");
  h.inject("gripper_state", grippers(kF, m1));
  h.inject("replan", req);
  h.inject("view", view(around.polyline(pins)));
  h.step(0.1);
  plans = h.outputs<RoutingPlan>("plan");
  ASSERT_EQ(plans.size(), 2u);
  EXPECT_EQ(plans[1].status(), ROUTING_PLAN_OK) << plans[1].reason();
  EXPECT_EQ(plans[1].revision(), 1u);
  EXPECT_EQ(plans[1].first_contact(), 1u);
  ASSERT_EQ(plans[1].primitives().size(), 4u);
  EXPECT_EQ(plans[1].primitives()[0].contact(), 1u);

  // Replan of contact 2 while the view shows the cable NOT around pin 1: from contact 1.
  h.inject("gripper_state", grippers(kF, kM));
  h.inject("replan", req);
  h.inject("view", view(kStartCable));
  h.step(0.1);
  plans = h.outputs<RoutingPlan>("plan");
  ASSERT_EQ(plans.size(), 3u);
  EXPECT_EQ(plans[2].status(), ROUTING_PLAN_OK) << plans[2].reason();
  EXPECT_EQ(plans[2].revision(), 2u);
  EXPECT_EQ(plans[2].first_contact(), 0u);
  EXPECT_EQ(plans[2].primitives().size(), 8u);

  // A request and no usable view within view_wait (0.5 s): NO_VIEW.
  h.inject("replan", req);
  h.inject("view", view(kStartCable, sensing::ROUTING_VIEW_PIN_OCCLUDED));
  h.run_for(0.7, 0.1);
  plans = h.outputs<RoutingPlan>("plan");
  ASSERT_EQ(plans.size(), 4u);
  EXPECT_EQ(plans[3].status(), ROUTING_PLAN_NO_VIEW);
  EXPECT_EQ(plans[3].revision(), 3u);
  EXPECT_TRUE(plans[3].primitives().empty());
}

TEST(CableRoutingComponent, RefusesATaskTheViewCannotCarry) {
  rt::testing::ComponentHarness h(options("3:ccw:90"), make_cable_routing);
  h.activate();
  h.inject("gripper_state", grippers(kF, kM));
  h.inject("view", view(kStartCable));
  h.step(0.1);
  const auto plans = h.outputs<RoutingPlan>("plan");
  ASSERT_EQ(plans.size(), 1u);
  EXPECT_EQ(plans[0].status(), ROUTING_PLAN_INFEASIBLE);
  EXPECT_NE(plans[0].reason().find("pin 3 does not exist: 2 pin(s)"), std::string::npos) << plans[0].reason();
  EXPECT_TRUE(plans[0].primitives().empty());
}

TEST(CableRoutingComponent, MalformedTaskFailsConfigure) {
  rt::testing::ComponentHarness h(options("1:left:90"), make_cable_routing);
  EXPECT_THROW(h.configure(), rt::ConfigureError);
}

}  // namespace
}  // namespace pliant::planning::routing
