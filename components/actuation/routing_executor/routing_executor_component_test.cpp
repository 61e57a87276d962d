// The routing_executor component in one process (pliant/runtime/testing.hpp): crafted plans and
// views on its ports, the sim clock stepped by the test, gripper M integrated from the commands
// the component writes (an ideal velocity-controlled arm), commands / jaw / replan requests /
// statuses read back. Pins: path following within the limits, the hold on a bad view, the
// re-plan limit and the refusal of a plan the planner declared infeasible.
#include "actuation/routing_executor/routing_executor_component.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "pliant/idl/dlo_traits.hpp"
#include "pliant/idl/routing_traits.hpp"
#include "pliant/runtime/testing.hpp"

namespace pliant::actuation {
namespace {

namespace rt = pliant::runtime;
using planning::ReplanRequest;
using planning::RoutingPlan;
using rt::testing::ComponentHarness;
using rt::testing::HarnessOptions;
using sensing::RoutingView;

constexpr int kDomain = 74;  // the routing bundle's executor domain (tests/README.md)
constexpr double kDt = 0.02;  // the control period at rate 50 Hz
constexpr double kDeg = M_PI / 180.0;

HarnessOptions options(std::vector<std::pair<std::string, std::string>> extra = {}) {
  HarnessOptions o;
  o.name = "executor";
  o.type = "routing_executor";
  o.domain = kDomain;
  o.start_ns = 1'000'000'000;
  o.params = {{"contacts", "1:ccw:90"}, {"rate", "50"}, {"settle", "0.2"}, {"max_replans", "2"}};
  for (auto& p : extra) o.params.push_back(std::move(p));
  return o;
}

planning::PlanarPose pose(double x, double y, double th) {
  planning::PlanarPose p;
  p.x(x);
  p.y(y);
  p.theta(th);
  return p;
}

planning::RoutingPrimitive primitive(planning::RoutingPrimitiveKind kind, std::uint32_t contact, bool f_closed,
                                     std::vector<planning::PlanarPose> path) {
  planning::RoutingPrimitive p;
  p.kind(kind);
  p.contact(contact);
  p.f_closed(f_closed);
  p.path(std::move(path));
  return p;
}

// One contact: a move to the pin, a rotation around it, a pull with F open.
RoutingPlan plan(std::uint32_t revision, std::int64_t stamp_ns) {
  RoutingPlan p;
  p.header().stamp_ns(stamp_ns);
  p.revision(revision);
  p.status(planning::ROUTING_PLAN_OK);
  p.first_contact(0);
  p.planning_ms(12.5);
  p.primitives({primitive(planning::ROUTING_MOVE, 0, true, {pose(0.17, 0.0, -0.6), pose(0.20, 0.03, -0.6)}),
                primitive(planning::ROUTING_HOLD_ROTATE, 0, true,
                          {pose(0.20, 0.03, -0.6), pose(0.19, 0.06, 0.0), pose(0.16, 0.08, 0.6)}),
                primitive(planning::ROUTING_RELEASE_PULL, 0, false, {pose(0.16, 0.08, 0.6), pose(0.18, 0.10, 0.6)})});
  p.acmi_nominal({M_PI / 2});
  return p;
}

RoutingView view(std::int64_t stamp_ns, bool touching, double wrap_deg, int side = 1,
                 sensing::RoutingViewQuality q = sensing::ROUTING_VIEW_OK) {
  RoutingView v;
  v.header().stamp_ns(stamp_ns);
  v.quality(q);
  if (q != sensing::ROUTING_VIEW_OK) v.reason("pin 1: fit failed");
  sensing::PinContact c;
  c.pin(0);  // the view numbers pins from 0; the task "1:ccw:90" names the first pin 1
  c.touching(touching);
  c.side(static_cast<std::int8_t>(touching ? side : 0));
  c.wrap_angle(touching ? wrap_deg * kDeg : 0.0);
  v.contacts({c});
  return v;
}

bool left_zero(const DualGripperCommand& c) { return c.left().x() == 0 && c.left().y() == 0 && c.left().theta() == 0; }
bool right_zero(const DualGripperCommand& c) {
  return c.right().x() == 0 && c.right().y() == 0 && c.right().theta() == 0;
}

/// The harness plus an ideal gripper M: each step injects M's pose, runs one control period
/// and integrates the command the component wrote.
struct Rig {
  explicit Rig(HarnessOptions o) : h(std::move(o), make_routing_executor) {}
  ComponentHarness h;
  double x = 0.17, y = 0.0, th = -0.6;
  std::vector<DualGripperCommand> commands;
  std::vector<RoutingStatus> statuses;
  std::vector<JawCommand> jaws;
  std::vector<ReplanRequest> replans;

  void state() {
    DualGripperState s;
    s.header().stamp_ns(h.now_ns());
    Planar l, r;
    l.x(-0.17);
    l.theta(0.6);
    r.x(x);
    r.y(y);
    r.theta(th);
    s.left_pose(l);
    s.right_pose(r);
    h.inject("gripper_state", s);
  }
  void collect() {
    for (auto& c : h.outputs<DualGripperCommand>("command")) commands.push_back(c);
    for (auto& s : h.outputs<RoutingStatus>("status")) statuses.push_back(s);
    for (auto& j : h.outputs<JawCommand>("jaw")) jaws.push_back(j);
    for (auto& r : h.outputs<ReplanRequest>("replan")) replans.push_back(r);
    h.clear_outputs();
  }
  /// One control period; returns the command written in it.
  DualGripperCommand step() {
    state();
    h.step(kDt);
    const std::size_t before = commands.size();
    collect();
    EXPECT_EQ(commands.size(), before + 1) << "one command per control period";
    const DualGripperCommand c = commands.back();
    x += c.right().x() * kDt;
    y += c.right().y() * kDt;
    th += c.right().theta() * kDt;
    return c;
  }
  RoutingPhase phase() const { return statuses.empty() ? ROUTING_WAITING : statuses.back().phase(); }
  /// Steps (with a good view every 0.1 s, `wrap_deg` around pin 1) until `phase` or `max_s`.
  bool run_until(RoutingPhase p, double max_s, bool touching = true, double wrap_deg = 90.0) {
    for (double t = 0; t < max_s; t += kDt) {
      if (std::lround(t / kDt) % 5 == 0) h.inject("view", view(h.now_ns(), touching, wrap_deg));
      step();
      if (phase() == p) return true;
    }
    return false;
  }
};

TEST(RoutingExecutorComponent, RefusesBadParametersAtConfigureNamingThem) {
  for (const auto& [spec, needle] : std::vector<std::pair<std::string, std::string>>{
           {"", "contacts"}, {"1:left:90", "contacts"}, {"1:ccw", "contacts"}}) {
    ComponentHarness h(options({{"contacts", spec}}), make_routing_executor);
    try {
      h.configure();
      ADD_FAILURE() << "configured with contacts '" << spec << "'";
    } catch (const rt::ConfigureError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  }
}

// The plan's three primitives are followed in order: F still (zero), M within the per-axis
// limits, F's jaw open only for the pull; the contact is verified after the settle and the run
// ends DONE with the plan's planning time.
TEST(RoutingExecutorComponent, FollowsThePathsWithinTheLimitsThenVerifiesTheContact) {
  Rig r(options());
  r.h.configure();
  r.h.inject("plan", plan(0, r.h.now_ns()));  // latched: delivered on activation
  r.h.activate();
  double max_vx = 0, max_w = 0;
  bool saw_open = false;
  for (int k = 0; k < 1000 && r.phase() != ROUTING_VERIFYING; ++k) {
    if (k % 5 == 0) r.h.inject("view", view(r.h.now_ns(), false, 0.0));
    const auto c = r.step();
    EXPECT_TRUE(left_zero(c)) << "F never moves";
    max_vx = std::max({max_vx, std::abs(c.right().x()), std::abs(c.right().y())});
    max_w = std::max(max_w, std::abs(c.right().theta()));
    for (const auto& j : r.jaws) saw_open |= !j.f_closed();
  }
  ASSERT_EQ(r.phase(), ROUTING_VERIFYING) << r.statuses.back().reason();
  EXPECT_LE(max_vx, 0.05 + 1e-12);
  EXPECT_LE(max_w, 0.5 + 1e-12);
  EXPECT_GT(max_vx, 0.049) << "intermediate waypoints at full speed";
  EXPECT_TRUE(saw_open) << "F opens for the release+pull";
  EXPECT_NEAR(r.x, 0.18, 0.0016);
  EXPECT_NEAR(r.y, 0.10, 0.0016);
  EXPECT_NEAR(r.th, 0.6, 0.011);
  // Time: at least the longest axis of each segment at full speed (30 mm, 0.6 + 0.6 rad, 20 mm:
  // 3.4 s), plus each primitive's exponential approach of its last pose (time_constant 0.15 s).
  const double t = static_cast<double>(r.statuses.back().header().stamp_ns() - 1'000'000'000) * 1e-9;
  EXPECT_GT(t, 3.4);
  EXPECT_LT(t, 4.3) << "measured 3.84 s";

  // A view taken before the end of the settle does not verify; one after it does.
  r.h.inject("view", view(r.h.now_ns(), true, 95.0));
  r.step();
  EXPECT_EQ(r.phase(), ROUTING_VERIFYING);
  ASSERT_TRUE(r.run_until(ROUTING_DONE, 1.0, true, 95.0));
  const auto& s = r.statuses.back();
  EXPECT_EQ(s.contacts_made(), 1u);
  EXPECT_EQ(s.contacts(), 1u);
  EXPECT_EQ(s.replans(), 0u);
  EXPECT_EQ(s.held_frames(), 0u);
  EXPECT_DOUBLE_EQ(s.planning_ms(), 12.5);
  EXPECT_TRUE(right_zero(r.step())) << "zero after DONE";
  EXPECT_TRUE(r.replans.empty());
}

// A bad view (a pin occluded) while M moves: zero at the next period, HOLDING, every bad frame
// counted, and the motion resumes with the first good view.
TEST(RoutingExecutorComponent, HoldsOnABadViewAndResumes) {
  Rig r(options());
  r.h.activate();
  r.h.inject("plan", plan(0, r.h.now_ns()));
  r.h.inject("view", view(r.h.now_ns(), false, 0.0));
  for (int k = 0; k < 10; ++k) r.step();
  ASSERT_EQ(r.phase(), ROUTING_EXECUTING);
  EXPECT_FALSE(right_zero(r.commands.back()));
  for (int k = 0; k < 3; ++k) {
    r.h.inject("view", view(r.h.now_ns(), false, 0.0, 0, sensing::ROUTING_VIEW_PIN_OCCLUDED));
    EXPECT_TRUE(right_zero(r.step()));
    EXPECT_EQ(r.phase(), ROUTING_HOLDING);
  }
  EXPECT_EQ(r.statuses.back().reason(), "view: pin occluded: pin 1: fit failed");
  const double x_hold = r.x;
  for (int k = 0; k < 10; ++k) EXPECT_TRUE(right_zero(r.step())) << "holds until a good view";
  EXPECT_EQ(r.x, x_hold);
  r.h.inject("view", view(r.h.now_ns(), false, 0.0));
  EXPECT_FALSE(right_zero(r.step()));
  EXPECT_EQ(r.phase(), ROUTING_EXECUTING);
  EXPECT_EQ(r.statuses.back().held_frames(), 3u);

  // A view that stops coming (> view_max_age) holds too.
  for (int k = 0; k < 60; ++k) r.step();
  EXPECT_EQ(r.phase(), ROUTING_HOLDING);
  EXPECT_EQ(r.statuses.back().reason(), "view missing or stale (> 1 s)");
}

// A contact that is not made: a ReplanRequest (attempt 1, 2), each answered by a newer plan
// revision; after max_replans the run FAILS naming the contact and what the view showed.
TEST(RoutingExecutorComponent, ReplansAContactNotMadeAtMostMaxReplansTimesThenFails) {
  Rig r(options());
  r.h.activate();
  r.h.inject("plan", plan(0, r.h.now_ns()));
  for (std::uint32_t attempt = 1; attempt <= 2; ++attempt) {
    ASSERT_TRUE(r.run_until(ROUTING_WAITING, 10.0, true, 40.0)) << "attempt " << attempt;
    ASSERT_EQ(r.replans.size(), attempt);
    EXPECT_EQ(r.replans.back().contact(), 0u);
    EXPECT_EQ(r.replans.back().attempt(), attempt);
    EXPECT_EQ(r.replans.back().reason(), "wrap around pin 1 is 40.0 deg, expected 90.0 +- 15.0 deg");
    EXPECT_EQ(r.statuses.back().replans(), attempt);
    for (int k = 0; k < 5; ++k) EXPECT_TRUE(right_zero(r.step())) << "still while waiting for the re-plan";
    r.h.inject("plan", plan(attempt - 1, r.h.now_ns()));  // an old revision is ignored
    r.step();
    EXPECT_EQ(r.phase(), ROUTING_WAITING);
    r.x = 0.17, r.y = 0.0, r.th = -0.6;
    r.h.inject("plan", plan(attempt, r.h.now_ns()));
    r.step();
    EXPECT_EQ(r.phase(), ROUTING_EXECUTING);
  }
  ASSERT_TRUE(r.run_until(ROUTING_FAILED, 10.0, false));
  EXPECT_EQ(r.replans.size(), 2u) << "no third re-plan";
  const auto& s = r.statuses.back();
  EXPECT_EQ(s.reason(), "contact 0 (pin 1) not made after 2 re-plans: the cable does not touch pin 1");
  EXPECT_EQ(s.contacts_made(), 0u);
  EXPECT_EQ(s.replans(), 2u);
  EXPECT_DOUBLE_EQ(s.planning_ms(), 3 * 12.5);
  EXPECT_TRUE(right_zero(r.step()));
}

// A plan the planner refused: FAILED with its reason before any motion, no re-plan.
TEST(RoutingExecutorComponent, RefusedPlanFailsBeforeAnyMotion) {
  Rig r(options());
  r.h.activate();
  RoutingPlan p;
  p.header().stamp_ns(r.h.now_ns());
  p.status(planning::ROUTING_PLAN_INFEASIBLE);
  p.reason("pins 1 and 2 are 0.62 m apart, the cable estimate is 0.50 m");
  r.h.inject("plan", p);
  r.h.inject("view", view(r.h.now_ns(), false, 0.0));
  for (int k = 0; k < 20; ++k) EXPECT_TRUE(right_zero(r.step()));
  ASSERT_EQ(r.phase(), ROUTING_FAILED);
  EXPECT_EQ(r.statuses.back().reason(),
            "planner: INFEASIBLE (plan revision 0): pins 1 and 2 are 0.62 m apart, the cable estimate is 0.50 m");
  EXPECT_TRUE(r.replans.empty());
  EXPECT_EQ(r.x, 0.17);
}

}  // namespace
}  // namespace pliant::actuation
