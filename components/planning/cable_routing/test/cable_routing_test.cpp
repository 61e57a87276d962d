// pliant_cable_routing: task text and random draw, the taut-cable model against hand-computed
// geometry, ACMI's four cases, the homotopy check on hand-drawn polylines, the validity
// checker on crafted states, OMPL in a solvable and a blocked layout, refusals, whole plans.
#include <cstdio>
#include <gtest/gtest.h>

#include <cmath>

#include "planning/cable_routing/cable_geometry.hpp"
#include "planning/cable_routing/layout.hpp"
#include "planning/cable_routing/routing_planner.hpp"
#include "planning/cable_routing/task.hpp"

namespace pliant::planning::routing {
namespace {

constexpr double kDeg = M_PI / 180.0;

// ---- task ----------------------------------------------------------------------------------

TEST(Task, ParsesTheTextForm) {
  const auto r = parse_task("1:ccw:90  2:cw:180.5 3:-1:360", 3);
  ASSERT_TRUE(r.ok()) << r.error;
  ASSERT_EQ(r.task.contacts.size(), 3u);
  EXPECT_EQ(r.task.contacts[0].pin, 1);
  EXPECT_EQ(r.task.contacts[0].side, 1);
  EXPECT_NEAR(r.task.contacts[0].wrap, M_PI / 2, 1e-12);
  EXPECT_EQ(r.task.contacts[1].side, -1);
  EXPECT_NEAR(r.task.contacts[1].wrap, 180.5 * kDeg, 1e-12);
  EXPECT_EQ(r.task.contacts[2].side, -1);
  EXPECT_EQ(format_task(parse_task("1:ccw:90 2:cw:180").task), "1:ccw:90 2:cw:180");
}

TEST(Task, RefusesBadEntriesNamingThem) {
  struct Case {
    const char* text;
    int pins;
    TaskParseStatus status;
    const char* needle;
  };
  for (const Case& c : {Case{"", -1, TaskParseStatus::kEmpty, "no contact"},
                        Case{"1:ccw", -1, TaskParseStatus::kSyntax, "entry 1 '1:ccw'"},
                        Case{"1:ccw:90 x:cw:10", -1, TaskParseStatus::kSyntax, "entry 2"},
                        Case{"0:ccw:90", -1, TaskParseStatus::kBadPin, "numbered from 1"},
                        Case{"3:ccw:90", 2, TaskParseStatus::kBadPin, "pin 3 does not exist: 2 pin(s)"},
                        Case{"1:left:90", -1, TaskParseStatus::kBadSide, "'left'"},
                        Case{"1:ccw:0", -1, TaskParseStatus::kBadWrap, "(0, 360]"},
                        Case{"1:ccw:400", -1, TaskParseStatus::kBadWrap, "400"},
                        Case{"1:ccw:nan", -1, TaskParseStatus::kSyntax, "not a number"},
                        Case{"1:ccw:90 1:cw:30", -1, TaskParseStatus::kRepeatedPin, "twice"}}) {
    const auto r = parse_task(c.text, c.pins);
    EXPECT_EQ(r.status, c.status) << c.text << ": " << r.error;
    EXPECT_NE(r.error.find(c.needle), std::string::npos) << c.text << ": " << r.error;
    EXPECT_TRUE(r.task.contacts.empty());
  }
}

// The random layouts (layout.hpp): one draw of pins, task and start per seed, deterministic,
// geometrically consistent (the layout's own checks: seeds 1-20, cheap), and routable by the
// planner's own rules (check_nominal, also with the pins 1 mm off): checked on the seeds whose
// first draws it refuses among 1-20 and that draw fast (5, 8, 12, 14, 18: 10-300 ms each; seed
// 10's accepted draw costs 2.3 s at load 7: 7 checks of 3 contacts), two planned with OMPL.
Scene layout_scene(const RandomLayout& l) {
  Scene s;
  s.f = {-0.25, 0.0, 0.0};
  s.m = l.m_start;
  s.active_length = l.start_length;
  s.pins = l.pins;
  return s;
}

TEST(Task, RandomLayoutsAreDeterministicConsistentAndRoutable) {
  RandomLayoutOptions own;  // the layout's own geometry only
  own.check_routable = false;
  int ok = 0, refused_first = 0;
  int counts[4] = {0, 0, 0, 0};
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const RandomLayout l = draw_random_layout(seed, own);
    if (!l.ok) {
      EXPECT_FALSE(l.why.empty());
      continue;
    }
    ++ok;
    const int n = static_cast<int>(l.pins.size());
    ASSERT_GE(n, 1);
    ASSERT_LE(n, 3);
    ++counts[n];
    const RandomLayout again = draw_random_layout(seed, own);
    ASSERT_EQ(again.pins.size(), l.pins.size());
    for (int i = 0; i < n; ++i) EXPECT_EQ((l.pins[i].center - again.pins[i].center).norm(), 0.0);
    EXPECT_EQ(format_task(again.task), format_task(l.task));
    EXPECT_EQ(l.unroutable, 0);
    for (int i = 1; i < n; ++i) EXPECT_LT(l.pins[i - 1].center.x(), l.pins[i].center.x());  // pin order
    std::string why;
    EXPECT_TRUE(l.task.IsValid(n, &why)) << why;
    if (!check_nominal(layout_scene(l), l.task, 0, own.planner).empty()) ++refused_first;
  }
  const PlannerOptions o = RandomLayoutOptions::chain_planner_options();
  EXPECT_EQ(o.cable_length_estimate, 0.8);  // routing_chain.xml's cable_length_estimate
  int redrawn = 0, planned_ok = 0;
  for (std::uint64_t seed : {5, 8, 12, 14, 18}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const RandomLayout first = draw_random_layout(seed, own), l = draw_random_layout(seed);
    ASSERT_TRUE(l.ok) << l.why;
    const int n = static_cast<int>(l.pins.size());
    EXPECT_EQ(n, static_cast<int>(first.pins.size()));  // the seed's pin count, kept over the redraws
    EXPECT_GT(l.unroutable, 0);
    EXPECT_GT(l.draws, first.draws);
    if (l.draws > first.draws) ++redrawn;
    // The chain's contacts:=random is this task; another pin count is not this layout.
    EXPECT_EQ(format_task(draw_random_task(seed, n)), format_task(l.task));
    if (seed == 5) EXPECT_THROW(draw_random_task(seed, n % 3 + 1), std::invalid_argument);
    // The one check: the layout passes the planner's refusals as drawn and with the pins off by
    // the sensing margin.
    const Scene s = layout_scene(l);
    EXPECT_EQ(check_nominal(s, l.task, 0, o), "");
    Scene bigger = s;
    for (auto& p : bigger.pins) p.radius += RandomLayoutOptions{}.sensing_margin;
    EXPECT_EQ(check_nominal(bigger, l.task, 0, o), "");
    if (seed == 8 || seed == 18) {  // and planned (OMPL, 0.25 s per contact)
      PlannerOptions quick = o;
      quick.time_budget = 0.25;
      const auto r = plan_routing(s, l.task, 0, quick);
      if (r.status == PlanStatus::kOk) ++planned_ok;
      else EXPECT_FALSE(r.reason.empty());  // a failure is reported, with its reason
    }
  }
  std::printf("[ figures ] random layouts: %d of 20 drawn by their own checks (%d/%d/%d with 1/2/3 pins), %d of them refused "
              "by check_nominal; %d of 5 redrawn routable, %d of 2 planned\n",
              ok, counts[1], counts[2], counts[3], refused_first, redrawn, planned_ok);
  EXPECT_GE(ok, 19);
  EXPECT_GE(refused_first, 6);  // measured 8 of 20 (the layout's own checks do not model the gripper's room)
  EXPECT_EQ(redrawn, 5);
  EXPECT_GE(planned_ok, 1);  // measured 2 of 2
  EXPECT_THROW(draw_random_task(1, 0), std::invalid_argument);
  RandomLayoutOptions bad;
  bad.max_draws = 0;
  EXPECT_FALSE(draw_random_layout(1, bad).ok);
  bad = RandomLayoutOptions{};
  bad.sensing_margin = -0.001;
  EXPECT_FALSE(draw_random_layout(1, bad).ok);
}

// The early reachability check: layouts whose pre-contact pose lies across another pin from M's
// start (as seen from F, which holds the cable) are refused by check_nominal, before OMPL, and
// OMPL cannot plan them either (the check only refuses what has no path).
TEST(Task, UnreachablePreContactPosesAreRefusedBeforeOmpl) {
  PlannerOptions o;
  Scene s;
  s.f = {-0.25, 0.0, 0.0};
  s.m = {0.175, 0.0, 0.0};
  s.active_length = 0.43;
  o.cable_length_estimate = 0.8;
  std::uint64_t state = 12345;
  auto uniform = [&state](double lo, double hi) {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return lo + (hi - lo) * static_cast<double>(state >> 11) * 0x1.0p-53;
  };
  int refused = 0, checked_with_ompl = 0;
  int draws = 0;
  for (int draw = 0; draw < 400 && refused < 3; ++draw, ++draws) {
    Scene t = s;
    t.pins = {{Vec2(uniform(-0.15, -0.05), uniform(-0.12, 0.12)), 0.015}, {Vec2(uniform(0.0, 0.12), uniform(-0.15, 0.15)), 0.015}};
    RoutingTask task;  // a random task of this test's own (sides, wraps): not a layout's
    for (int c = 1; c <= 2; ++c) task.contacts.push_back({c, uniform(0, 1) < 0.5 ? +1 : -1, std::round(uniform(30, 120)) * M_PI / 180});
    const std::string why = check_nominal(t, task, 0, o);
    if (why.find("is not reachable from M") == std::string::npos) continue;
    ++refused;
    EXPECT_NE(why.find("contact "), std::string::npos) << why;
    if (checked_with_ompl < 2) {
      ++checked_with_ompl;
      const auto r = plan_routing(t, task, 0, o);
      EXPECT_NE(r.status, PlanStatus::kOk) << "draw " << draw << ": refused (" << why << ") but OMPL planned it";
      EXPECT_TRUE(r.primitives.empty());
    }
  }
  // Measured: 3 of the first 45 draws refused as unreachable (2 of them checked with OMPL).
  std::printf("[ figures ] %d of %d random 2-pin layouts refused as unreachable\n", refused, draws);
  EXPECT_GE(refused, 1);
}

// ---- taut cable ------------------------------------------------------------------------------

TEST(TautCable, OnePinAgainstHandGeometry) {
  const double r = 0.02;
  const std::vector<Pin> pins{{Vec2(0.0, 0.0), r}};
  // F left on the tangent line y = -r, M straight above the pin's right side: 90 deg ccw.
  const Vec2 f(-0.15, -r), m(r, 0.12);
  const TautCable t = taut_cable(f, pins, {{0, +1}}, m);
  ASSERT_TRUE(t.ok) << t.why;
  EXPECT_NEAR(t.wrap[0], M_PI / 2, 1e-9);
  EXPECT_NEAR(t.length, 0.15 + r * M_PI / 2 + 0.12, 1e-9);
  EXPECT_NEAR(t.free_phi, M_PI / 2, 1e-9);
  EXPECT_NEAR(t.free_length, 0.12, 1e-9);
  EXPECT_NEAR((t.touch_in[0] - Vec2(0, -r)).norm(), 0.0, 1e-9);
  EXPECT_NEAR((t.touch_out[0] - Vec2(r, 0)).norm(), 0.0, 1e-9);
  // F and M on the pin's tangent line, the pin on the cable's left: a point contact.
  const TautCable u = taut_cable(f, pins, {{0, +1}}, Vec2(0.15, -r));
  ASSERT_TRUE(u.ok);
  EXPECT_NEAR(std::min(u.wrap[0], 2 * M_PI - u.wrap[0]), 0.0, 1e-6);
  EXPECT_NEAR(u.length, 0.30, 1e-6);
  // M inside the pin: no cable.
  EXPECT_FALSE(taut_cable(f, pins, {{0, 1}}, Vec2(0.005, 0.0)).ok);
  // Two pins, cross tangent (ccw then cw): length = tangents + arcs, polyline ends match.
  const std::vector<Pin> two{{Vec2(0, 0), r}, {Vec2(0.1, 0.0), r}};
  const TautCable w = taut_cable(Vec2(-0.1, -r), two, {{0, +1}, {1, -1}}, Vec2(0.2, -r));
  ASSERT_TRUE(w.ok) << w.why;
  const double half = std::asin(2 * r / 0.1);  // the cross tangent's inclination
  EXPECT_NEAR(w.wrap[0], half, 1e-9);
  // Over pin 2 and down its right side to M: the tangent to M leaves at -2 atan(r / 0.1).
  const double wrap2 = half + 2 * std::atan(r / 0.1);
  EXPECT_NEAR(w.wrap[1], wrap2, 1e-9);
  const double cross = std::sqrt(0.1 * 0.1 - 4 * r * r);
  EXPECT_NEAR(w.length, 0.1 + r * half + cross + r * wrap2 + 0.1, 1e-9);
  const auto poly = w.polyline(two);
  EXPECT_NEAR((poly.front() - Vec2(-0.1, -r)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((poly.back() - Vec2(0.2, -r)).norm(), 0.0, 1e-12);
  double len = 0.0;
  for (std::size_t i = 1; i < poly.size(); ++i) len += (poly[i] - poly[i - 1]).norm();
  EXPECT_NEAR(len, w.length, 1e-5);
}

// ---- ACMI -------------------------------------------------------------------------------------

TEST(Acmi, FourCasesOfFig64) {
  // (a) no contact: every direction is free.
  EXPECT_EQ(acmi_case(false, 1.0), AcmiCase::kNoContact);
  EXPECT_DOUBLE_EQ(acmi(false, 1.0), 2 * M_PI);
  // (b) point contact: the half plane away from the pin.
  EXPECT_EQ(acmi_case(true, 0.0), AcmiCase::kPoint);
  EXPECT_DOUBLE_EQ(acmi(true, 0.0), M_PI);
  EXPECT_DOUBLE_EQ(acmi(true, 1.0 * kDeg), M_PI);
  // (c) 0 < psi <= pi: the cone of free directions narrows by the wrap.
  EXPECT_EQ(acmi_case(true, M_PI / 2), AcmiCase::kCurved);
  EXPECT_NEAR(acmi(true, M_PI / 2), M_PI / 2, 1e-12);
  EXPECT_EQ(acmi_case(true, M_PI), AcmiCase::kCurved);
  EXPECT_NEAR(acmi(true, M_PI), 0.0, 1e-12);
  // (d) pi < psi <= 2 pi: no free translation; how far it must unwrap first.
  EXPECT_EQ(acmi_case(true, 1.5 * M_PI), AcmiCase::kCurvedBeyondPi);
  EXPECT_NEAR(acmi(true, 1.5 * M_PI), -M_PI / 2, 1e-12);
  EXPECT_NEAR(acmi(true, 2 * M_PI), -M_PI, 1e-12);
  // Decreasing in the wrap across the cases; NaN for a non-finite wrap.
  double prev = acmi(false, 0.0);
  for (double psi = 0.0; psi <= 2 * M_PI; psi += 0.1) {
    const double a = acmi(true, psi);
    EXPECT_LE(a, prev + 1e-12);
    prev = a;
  }
  EXPECT_TRUE(std::isnan(acmi(true, NAN)));
}

// ---- homotopy ---------------------------------------------------------------------------------

TEST(Homotopy, HandDrawnPolylines) {
  const double r = 0.02;
  const std::vector<Pin> pins{{Vec2(0, 0), r}, {Vec2(0.12, 0.02), r}};
  const double lo = 1.0 * kDeg, hi = 350.0 * kDeg;
  // Under pin 1 and up its right side: around pin 1 ccw (~90 deg); pin 2 passed below.
  const std::vector<Vec2> ccw{{-0.2, -0.03}, {-0.05, -0.03}, {0.02, -0.025}, {0.03, 0.0}, {0.035, 0.1}, {0.04, 0.2}};
  EXPECT_TRUE(check_homotopy(ccw, pins, {{0, +1}}, lo, hi).same_class) << check_homotopy(ccw, pins, {{0, +1}}, lo, hi).why;
  const auto wrong_side = check_homotopy(ccw, pins, {{0, -1}}, lo, hi);
  EXPECT_FALSE(wrong_side.same_class);
  // Over pin 1 then down: cw.
  const std::vector<Vec2> cw{{-0.2, 0.03}, {-0.02, 0.03}, {0.025, 0.02}, {0.03, 0.0}, {0.03, -0.2}};
  EXPECT_TRUE(check_homotopy(cw, pins, {{0, -1}}, lo, hi).same_class);
  EXPECT_FALSE(check_homotopy(cw, pins, {{0, +1}}, lo, hi).same_class);
  // A loop: around pin 1 ccw one extra turn before leaving.
  const std::vector<Vec2> loop{{-0.2, -0.03}, {0.03, -0.03}, {0.04, 0.04}, {-0.04, 0.04}, {-0.04, -0.035},
                               {0.035, -0.035}, {0.035, 0.2}};
  const auto l = check_homotopy(loop, pins, {{0, +1}}, lo, hi);
  EXPECT_FALSE(l.same_class);
  EXPECT_NE(l.why.find("ray crossings"), std::string::npos) << l.why;
  // Around pin 1 ccw and then over pin 2 down to M below it: not "pin 1 ccw" alone (whose
  // taut cable to this M would loop round pin 1), ...
  const std::vector<Vec2> over2{{-0.2, -0.03}, {0.03, -0.03}, {0.03, 0.06}, {0.2, 0.06}, {0.2, -0.05}};
  const auto o2 = check_homotopy(over2, pins, {{0, +1}}, lo, hi);
  EXPECT_FALSE(o2.same_class) << o2.why;
  // ... which is the class "pin 1 ccw, then pin 2 cw".
  EXPECT_TRUE(check_homotopy(over2, pins, {{0, +1}, {1, -1}}, lo, hi).same_class)
      << check_homotopy(over2, pins, {{0, +1}, {1, -1}}, lo, hi).why;
  // A cable that passes pin 1 on its ccw side without bending round it: the taut cable of
  // "pin 1 ccw" to this M loops back round the pin (wrap ~ 346 deg): another class.
  const std::vector<Vec2> straight{{-0.2, -0.05}, {0.2, -0.04}};
  const auto s = check_homotopy(straight, pins, {{0, +1}}, lo, hi);
  EXPECT_FALSE(s.same_class);
  ASSERT_EQ(s.wraps.size(), 1u);
  EXPECT_GT(s.wraps[0], 340 * kDeg);
  // Same class but barely bent round the pin: below min_wrap, the contact is not made.
  const std::vector<Vec2> grazing{{-0.2, -0.019}, {0.0, -0.0205}, {0.2, -0.019}};
  const auto g = check_homotopy(grazing, pins, {{0, +1}}, 5 * kDeg, hi);
  EXPECT_FALSE(g.same_class);
  EXPECT_NE(g.why.find("barely touching"), std::string::npos) << g.why;
  EXPECT_TRUE(check_homotopy(straight, pins, {}, lo, hi).same_class);
  // The taut model's own polyline is in its class; too short a polyline is not.
  const TautCable t = taut_cable(Vec2(-0.2, 0.05), pins, {{0, -1}, {1, +1}}, Vec2(0.25, 0.1));
  ASSERT_TRUE(t.ok);
  EXPECT_TRUE(check_homotopy(t.polyline(pins), pins, {{0, -1}, {1, +1}}, 0.0, hi).same_class);
  EXPECT_FALSE(check_homotopy({Vec2(0, 0.1)}, pins, {}, lo, hi).same_class);
}

// ---- validity ---------------------------------------------------------------------------------

struct Bench {
  Scene scene;
  PlannerOptions o;
  Bench() {
    scene.pins = {{Vec2(-0.05, 0.05), 0.015}, {Vec2(0.10, -0.05), 0.015}};
    scene.f = {-0.25, 0.0, 0.0};
    scene.m = {0.15, 0.0, 0.0};
    scene.active_length = 0.45;
    o.cable_length_estimate = 0.6;  // a two-contact route across this layout needs ~0.5 m
  }
};

TEST(StateChecker, CraftedStates) {
  Bench b;
  const StateChecker none(b.scene, b.o, {}, 0.45, true);
  std::string why;
  EXPECT_EQ(none.check({0.15, -0.15, std::atan2(-0.15, 0.4)}, &why), StateValidity::kValid) << why;
  EXPECT_EQ(none.check({0.36, 0.0, 0.0}), StateValidity::kOutsideWorkspace);
  EXPECT_EQ(none.check({0.0, 0.26, 0.0}), StateValidity::kOutsideWorkspace);
  // The wrist: |theta| <= pi - 0.05 (a heading at +-pi would make a motion turn through the
  // bench's limit). A pose otherwise fine (M left of F's x, the cable pointing back at it) is
  // refused by its heading alone.
  {
    PlannerOptions wide = b.o;
    wide.max_abs_theta = M_PI;
    const StateChecker any_heading(b.scene, wide, {}, 0.45, true);
    const Pose2 back{-0.15, -0.20, M_PI - 0.02};
    const std::string base_why = [&] { std::string w; any_heading.check(back, &w); return w; }();
    EXPECT_NE(none.check(back, &why), StateValidity::kValid);
    EXPECT_NE(why.find("wrist"), std::string::npos) << why << " (without the limit: " << base_why << ")";
  }
  // Footprint: M's box 6 mm from pin 2's rim (clearance 10 mm); 15 mm is fine.
  EXPECT_EQ(none.check({0.10 + 0.015 + 0.015 + 0.006, -0.05, 0.0}, &why), StateValidity::kFootprintOnPin) << why;
  EXPECT_EQ(none.check({0.145, -0.10, std::atan2(-0.10, 0.395)}, &why), StateValidity::kValid) << why;
  // On F's box (F's jaw body lies behind F, x < -0.25 + 0.015).
  EXPECT_EQ(none.check({-0.19, 0.0, M_PI - 0.1}, &why), StateValidity::kFootprintOnF) << why;
  // Farther than the cable: 0.5 m from F.
  EXPECT_EQ(none.check({0.25, 0.0, 0.0}, &why), StateValidity::kCableTooShort) << why;
  // The straight cable F -> M would run over pin 1.
  EXPECT_EQ(none.check({0.15, 0.1, std::atan2(0.1, 0.4)}, &why), StateValidity::kCableOnOtherPin) << why;
  // Misaligned: theta 90 deg off the cable's direction.
  EXPECT_EQ(none.check({0.15, -0.15, std::atan2(-0.15, 0.4) + M_PI / 2}, &why), StateValidity::kMisaligned) << why;
  // With pin 1 made ccw: above and to the left of it the wrap is ~ 107 deg, fine; M just below
  // the line F -> pin 1's tangent point (to the cable's right) would need the cable to loop
  // (wrap ~ 355 deg): contact lost.
  const StateChecker one(b.scene, b.o, {{0, +1}}, 0.60, true);
  const Pose2 up{-0.10, 0.20, 0.0};
  const TautCable c = one.cable(up);
  ASSERT_TRUE(c.ok);
  const Pose2 up_aligned{up.x, up.y, c.free_phi};
  EXPECT_EQ(one.check(up_aligned, &why), StateValidity::kValid) << why;
  EXPECT_GT(c.wrap[0], 100 * kDeg);
  const Pose2 low{0.1, 0.04, 0.0};
  EXPECT_EQ(one.check({low.x, low.y, one.cable(low).free_phi}, &why), StateValidity::kContactLost) << why;
  // M inside pin 1 (footprint comes first) and the reached pin ignored for the free cable.
  EXPECT_EQ(one.check({-0.05, 0.05, 0.0}), StateValidity::kFootprintOnPin);
  const StateChecker reaching(b.scene, b.o, {}, 0.45, true, /*ignore_pin=*/0);
  EXPECT_EQ(reaching.check({0.15, 0.1, std::atan2(0.1, 0.4)}, &why), StateValidity::kValid) << why;
  // F open: the whole cable (0.6 - 0.03) may be let out.
  const StateChecker open(b.scene, b.o, {}, 0.45, false);
  EXPECT_EQ(open.check({0.2, 0.0, 0.0}, &why), StateValidity::kValid) << why;
}

// ---- OMPL ----------------------------------------------------------------------------------------

// A ring of 8 pins around (0.2, 0.1): the gripper fits inside but not through the gaps; the
// straight cable from F reaches the centre through the gap facing F.
Scene ring_scene(bool open_bottom) {
  Scene s;
  s.f = {-0.25, 0.1, 0.0};
  s.m = {0.0, -0.15, -M_PI / 4};
  s.active_length = 0.48;
  for (int i = 0; i < 8; ++i) {
    const double a = M_PI / 8 + i * M_PI / 4;
    if (open_bottom && (a > M_PI * 1.1 && a < M_PI * 1.9)) continue;  // the lower half removed: a passage
    s.pins.push_back({Vec2(0.2 + 0.08 * std::cos(a), 0.1 + 0.08 * std::sin(a)), 0.015});
  }
  return s;
}

TEST(PlanMove, FindsAPathInASolvableLayoutAndTimesOutInABlockedOne) {
  PlannerOptions o;
  o.time_budget = 1.0;
  const Pose2 goal{0.2, 0.1, 0.0};
  {
    const Scene s = ring_scene(true);
    const StateChecker c(s, o, {}, s.active_length, true);
    const MoveResult r = plan_move(c, s.m, goal, o);
    ASSERT_EQ(r.status, MoveStatus::kOk) << r.reason;
    EXPECT_LT(r.planning_ms, 1000.0);
    ASSERT_GE(r.path.size(), 2u);
    EXPECT_NEAR(r.path.front().x, s.m.x, 1e-12);
    EXPECT_NEAR(r.path.back().x, goal.x, 1e-12);
    EXPECT_NEAR(r.path.back().y, goal.y, 1e-12);
    for (std::size_t i = 1; i < r.path.size(); ++i) {
      const auto &a = r.path[i - 1], &b = r.path[i];
      EXPECT_LE(std::hypot(b.x - a.x, b.y - a.y), o.path_step + 1e-9);
      EXPECT_LE(std::abs(wrap_pi(b.theta - a.theta)), o.path_angle_step + 1e-9);
    }
    for (std::size_t i = 1; i < r.path.size(); ++i) EXPECT_TRUE(c.valid(r.path[i])) << i;  // the start is exempt
  }
  {
    o.time_budget = 0.3;
    const Scene s = ring_scene(false);
    const StateChecker c(s, o, {}, s.active_length, true);
    std::string why;
    ASSERT_EQ(c.check(goal, &why), StateValidity::kValid) << why;
    const MoveResult r = plan_move(c, s.m, goal, o);
    EXPECT_EQ(r.status, MoveStatus::kTimeout) << r.reason;
    EXPECT_GE(r.planning_ms, 290.0);
    EXPECT_LT(r.planning_ms, 600.0);
    EXPECT_TRUE(r.path.empty());
  }
}

// ---- refusals and plans -----------------------------------------------------------------------

TEST(PlanRouting, RefusesInfeasibleNominalConfigurationsBeforeAnyMotion) {
  Bench b;
  // Pins farther apart than the cable allows.
  b.o.cable_length_estimate = 0.30;
  b.scene.active_length = 0.27;
  auto r = plan_routing(b.scene, parse_task("1:ccw:45 2:cw:90").task, 0, b.o);
  EXPECT_EQ(r.status, PlanStatus::kInfeasible);
  EXPECT_NE(r.reason.find("too far apart"), std::string::npos) << r.reason;
  EXPECT_TRUE(r.primitives.empty());
  EXPECT_DOUBLE_EQ(r.planning_ms, 0.0);  // refused before OMPL ran
  // A wrap that leaves M outside the workspace: a pin by the top edge, wrapped 90 deg ccw
  // (the cable leaves it upwards, M would be above y = 0.25).
  Bench e;
  e.scene.pins = {{Vec2(0.0, 0.22), 0.015}};
  r = plan_routing(e.scene, parse_task("1:ccw:90").task, 0, e.o);
  EXPECT_EQ(r.status, PlanStatus::kInfeasible);
  EXPECT_NE(r.reason.find("outside the workspace"), std::string::npos) << r.reason;
  // A pin the scene does not have, overlapping pins, too full a wrap.
  r = plan_routing(e.scene, parse_task("2:ccw:90").task, 0, e.o);
  EXPECT_NE(r.reason.find("pin 2 is not one of the 1 pins"), std::string::npos) << r.reason;
  Bench ov;
  ov.scene.pins = {{Vec2(0.0, 0.0), 0.015}, {Vec2(0.035, 0.0), 0.015}};
  r = plan_routing(ov.scene, parse_task("1:ccw:90").task, 0, ov.o);
  EXPECT_NE(r.reason.find("too close for the cable"), std::string::npos) << r.reason;
  r = plan_routing(b.scene, parse_task("1:ccw:355").task, 0, Bench().o);
  EXPECT_NE(r.reason.find("max_wrap"), std::string::npos) << r.reason;
}

void expect_plan_well_formed(const RoutingPlanResult& r, const RoutingTask& task, const PlannerOptions& o) {
  ASSERT_EQ(r.status, PlanStatus::kOk) << r.reason;
  const std::size_t n = task.contacts.size() - r.first_contact;
  ASSERT_EQ(r.primitives.size(), 4 * n);
  ASSERT_EQ(r.cable_after.size(), n);
  for (std::size_t k = 0; k < n; ++k) {
    const PrimitiveKind kinds[4] = {PrimitiveKind::kMove, PrimitiveKind::kHoldRotate, PrimitiveKind::kHoldRotate,
                                    PrimitiveKind::kReleasePull};
    for (int j = 0; j < 4; ++j) {
      const Primitive& p = r.primitives[4 * k + j];
      EXPECT_EQ(p.kind, kinds[j]);
      EXPECT_EQ(p.contact, static_cast<int>(k) + r.first_contact);
      if (j > 0) {  // a move may open F to let cable out
        EXPECT_EQ(p.f_closed, j != 3);
      }
      ASSERT_GE(p.path.size(), 2u);
      for (std::size_t i = 1; i < p.path.size(); ++i) {
        EXPECT_LE(std::hypot(p.path[i].x - p.path[i - 1].x, p.path[i].y - p.path[i - 1].y), o.path_step + 1e-9);
        EXPECT_LE(std::abs(p.path[i].x), o.workspace_x + 1e-9);
        EXPECT_LE(std::abs(p.path[i].y), o.workspace_y + 1e-9);
      }
      if (4 * k + j > 0) {  // continuous: each primitive starts where the previous ended
        const Pose2& e = r.primitives[4 * k + j - 1].path.back();
        EXPECT_NEAR(std::hypot(p.path.front().x - e.x, p.path.front().y - e.y), 0.0, 1e-9);
      }
    }
    // After its own pull, the model's wrap of this contact is the nominal one.
    const TautCable& c = r.cable_after[k];
    ASSERT_TRUE(c.ok);
    EXPECT_NEAR(c.wrap.back(), task.contacts[k + r.first_contact].wrap, 1.0 * kDeg);
  }
}

// An S layout: pin 1 below the start cable (so cw), pin 2 further down right.
Scene s_layout(int pins) {
  Scene s;
  s.f = {-0.25, 0.0, 0.0};
  s.m = {0.15, 0.0, 0.0};
  s.active_length = 0.5;
  s.pins = {{Vec2(-0.05, -0.05), 0.015}, {Vec2(0.08, -0.10), 0.015}};
  s.pins.resize(pins);
  return s;
}

TEST(PlanRouting, OneAndTwoContacts) {
  Bench b;
  for (const char* text : {"1:cw:90", "1:cw:150", "1:cw:60 2:ccw:90", "1:cw:45 2:ccw:150"}) {
    const RoutingTask task = parse_task(text).task;
    const auto r = plan_routing(s_layout(static_cast<int>(task.contacts.size())), task, 0, b.o);
    SCOPED_TRACE(text);
    expect_plan_well_formed(r, task, b.o);
    EXPECT_EQ(r.planning_ms_contact.size(), task.contacts.size());
    EXPECT_LT(r.planning_ms, 1000.0 * task.contacts.size());
    EXPECT_NEAR(r.acmi_nominal[0], M_PI - task.contacts[0].wrap, 1e-12);
  }
}

TEST(PlanRouting, ReplanFromTheSecondContact) {
  Bench b;
  const RoutingTask task = parse_task("1:cw:60 2:ccw:90").task;
  const auto first = plan_routing(s_layout(2), task, 0, b.o);
  ASSERT_EQ(first.status, PlanStatus::kOk) << first.reason;
  // The scene after contact 1: M where the first plan's pull ended.
  Scene s = s_layout(2);
  s.m = first.primitives[3].path.back();
  s.active_length = first.active_length_after[0];
  const auto r = plan_routing(s, task, 1, b.o);
  expect_plan_well_formed(r, task, b.o);
  EXPECT_EQ(r.first_contact, 1);
}

}  // namespace
}  // namespace pliant::planning::routing
