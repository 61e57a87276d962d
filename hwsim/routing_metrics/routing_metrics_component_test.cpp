// The routing_metrics scorer in one process (pliant/runtime/testing.hpp): a plan, the executor's
// statuses and the bench's truth injected; the TaskResult read back. Pins: the task's pins found
// in the bench's order, each contact's wrap judged on the truth at its completion, the ACMI
// figures, success only with the executor's DONE, a FAILED run scored as a failure.
#include "hwsim/routing_metrics/routing_metrics_component.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "pliant/idl/routing_traits.hpp"
#include "pliant/runtime/testing.hpp"

namespace pliant::hwsim {
namespace {

namespace rt = pliant::runtime;
using rt::testing::ComponentHarness;
using rt::testing::HarnessOptions;
constexpr double kDeg = M_PI / 180.0;

HarnessOptions options() {
  HarnessOptions o;
  o.name = "metrics";
  o.type = "routing_metrics";
  o.domain = 74;
  o.start_ns = 1'000'000'000;
  o.params = {{"contacts", "1:ccw:90 2:cw:60"}, {"settle_time", "0.2"}, {"max_duration", "30"}};
  return o;
}

// Two pins, the bench's order opposite to the chain's (x decreasing): bench pin 0 is the task's pin 2.
sensing::RoutingTruth truth(std::int64_t t_ns, double wrap1_deg, double wrap2_deg, bool touch2) {
  sensing::RoutingTruth t;
  t.header().stamp_ns(t_ns);
  common::Vector2 a, b;
  a.x(0.10);
  a.y(-0.05);
  b.x(-0.05);
  b.y(0.05);
  t.pin_centers({a, b});
  t.pin_radii({0.015, 0.015});
  sensing::PinContact p2, p1;
  p2.pin(0);
  p2.touching(touch2);
  p2.side(touch2 ? -1 : 0);
  p2.wrap_angle(touch2 ? wrap2_deg * kDeg : 0.0);
  p2.arc_start(0.35);
  p1.pin(1);
  p1.touching(true);
  p1.side(1);
  p1.wrap_angle(wrap1_deg * kDeg);
  p1.arc_start(0.18);
  t.contacts({p2, p1});
  common::Vector2 f, m;
  f.x(-0.25);
  m.x(0.2);
  t.cable({f, m});
  return t;
}

actuation::RoutingStatus status(std::int64_t t_ns, actuation::RoutingPhase phase, std::uint32_t made) {
  actuation::RoutingStatus s;
  s.header().stamp_ns(t_ns);
  s.phase(phase);
  s.contacts_made(made);
  s.contacts(2);
  s.replans(1);
  s.held_frames(4);
  return s;
}

std::map<std::string, double> figures(const rt::testing::HarnessResult& r) {
  std::map<std::string, double> m;
  for (const auto& f : r.figures) m[f.name] = f.value;
  return m;
}

TEST(RoutingMetricsComponent, ScoresEachContactAtItsCompletionAgainstTheTruth) {
  ComponentHarness h(options(), make_routing_metrics);
  h.activate();
  planning::RoutingPlan p;
  p.header().stamp_ns(h.now_ns());
  p.status(planning::ROUTING_PLAN_OK);
  p.planning_ms(120.0);
  p.acmi_nominal({M_PI - 90 * kDeg, M_PI - 60 * kDeg});
  h.inject("plan", p);
  h.inject("truth", truth(h.now_ns(), 0.0, 0.0, false));
  h.inject("status", status(h.now_ns(), actuation::ROUTING_EXECUTING, 0));
  h.run_for(10.0, 0.05);
  h.inject("truth", truth(h.now_ns(), 95.0, 0.0, false));
  h.inject("status", status(h.now_ns(), actuation::ROUTING_EXECUTING, 1));  // contact 1 verified: 95 deg
  h.run_for(8.0, 0.05);
  h.inject("truth", truth(h.now_ns(), 140.0, 52.0, true));  // the second contact pulled the first to 140
  h.inject("status", status(h.now_ns(), actuation::ROUTING_DONE, 2));
  EXPECT_TRUE(h.results().empty()) << "scored settle_time after the end";
  h.run_for(0.3, 0.05);
  ASSERT_EQ(h.results().size(), 1u);
  const auto& r = h.results()[0];
  EXPECT_TRUE(r.success) << r.message;
  auto f = figures(r);
  EXPECT_EQ(f["contacts_made"], 2.0);
  EXPECT_EQ(f["contacts"], 2.0);
  EXPECT_NEAR(f["wrap_angle_deg_1"], 95.0, 1e-9);
  EXPECT_NEAR(f["wrap_error_deg_1"], 5.0, 1e-9);
  EXPECT_NEAR(f["final_wrap_deg_1"], 140.0, 1e-9);
  EXPECT_NEAR(f["wrap_error_deg_2"], -8.0, 1e-9);
  EXPECT_EQ(f["side_ok_2"], 1.0);
  EXPECT_NEAR(f["acmi_nominal_1"], M_PI / 2, 1e-12);
  EXPECT_NEAR(f["acmi_after_1"], M_PI - 95 * kDeg, 1e-9) << "ACMI of the true wrap, case (c)";
  EXPECT_NEAR(f["max_wrap_error_deg"], 8.0, 1e-9);
  EXPECT_NEAR(f["manipulation_time_s"], 18.0, 0.051);
  EXPECT_EQ(f["planning_ms"], 120.0);
  EXPECT_EQ(f["replans"], 1.0);
  EXPECT_EQ(f["held_frames"], 4.0);
  EXPECT_EQ(f["executor_done"], 1.0);
}

TEST(RoutingMetricsComponent, AFailedRunIsAFailureEvenWhenTheTruthLooksRight) {
  ComponentHarness h(options(), make_routing_metrics);
  h.activate();
  h.inject("truth", truth(h.now_ns(), 90.0, 60.0, true));
  h.inject("status", status(h.now_ns(), actuation::ROUTING_EXECUTING, 0));
  h.run_for(1.0, 0.05);
  auto s = status(h.now_ns(), actuation::ROUTING_FAILED, 0);
  s.reason("contact 0 (pin 1) not made after 2 re-plans: the cable does not touch pin 1");
  h.inject("status", s);
  h.run_for(0.3, 0.05);
  ASSERT_EQ(h.results().size(), 1u);
  EXPECT_FALSE(h.results()[0].success);
  EXPECT_EQ(figures(h.results()[0])["executor_done"], 0.0);
  EXPECT_NE(h.results()[0].message.find("executor FAILED: contact 0 (pin 1) not made"), std::string::npos)
      << h.results()[0].message;
}

TEST(RoutingMetricsComponent, NoEndWithinMaxDurationIsAFailure) {
  ComponentHarness h(options(), make_routing_metrics);
  h.activate();
  h.inject("truth", truth(h.now_ns(), 0.0, 0.0, false));
  h.run_for(30.5, 0.1);
  ASSERT_EQ(h.results().size(), 1u);
  EXPECT_FALSE(h.results()[0].success);
  EXPECT_NE(h.results()[0].message.find("max_duration (30 s) elapsed"), std::string::npos) << h.results()[0].message;
}

}  // namespace
}  // namespace pliant::hwsim
