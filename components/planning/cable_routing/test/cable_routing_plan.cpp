// cable_routing_plan: one plan offline, primitive by primitive (a diagnosis tool, not the suite).
//   build/bench/cable_routing_plan "<pins x y r ...>" "<task>" [m_x m_y m_theta] [active_length]
//                                  [budget_s] [f_x f_y]
// Prints the plan's status, its reason, and per primitive its kind, contact, F's jaw, first and
// last pose, and the model's taut length at both; then the model's cable after each contact.
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "planning/cable_routing/routing_planner.hpp"

using namespace pliant::planning::routing;

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: cable_routing_plan \"x y r ...\" \"task\" [mx my mth] [active] [budget] [fx fy]\n");
    return 2;
  }
  Scene s;
  std::istringstream pins(argv[1]);
  double x = 0, y = 0, r = 0;
  while (pins >> x >> y >> r) s.pins.push_back({Vec2(x, y), r});
  s.f = {-0.25, 0.0, 0.0};
  s.m = {0.175, 0.0, 0.0};
  s.active_length = 0.43;
  if (argc > 5) s.m = {std::atof(argv[3]), std::atof(argv[4]), std::atof(argv[5])};
  if (argc > 6) s.active_length = std::atof(argv[6]);
  PlannerOptions o;
  o.cable_length_estimate = 0.8;
  if (argc > 7) o.time_budget = std::atof(argv[7]);
  if (argc > 9) s.f = {std::atof(argv[8]), std::atof(argv[9]), 0.0};
  const auto parsed = parse_task(argv[2], static_cast<int>(s.pins.size()));
  if (!parsed.ok()) {
    std::fprintf(stderr, "task: %s\n", parsed.error.c_str());
    return 2;
  }
  std::printf("nominal check: %s\n", check_nominal(s, parsed.task, 0, o).c_str());
  const RoutingPlanResult res = plan_routing(s, parsed.task, 0, o);
  std::printf("status %s, OMPL %.1f ms: %s\n", to_string(res.status), res.planning_ms, res.reason.c_str());
  const auto inflated = o.inflate(s.pins);
  std::vector<Wrap> made;
  for (const auto& p : res.primitives) {
    const Pose2 a = p.path.front(), b = p.path.back();
    std::vector<Wrap> w = made;
    const auto& c = parsed.task.contacts[static_cast<std::size_t>(p.contact)];
    if (p.kind == PrimitiveKind::kHoldRotate && &p != &res.primitives.front() &&
        (&p - 1)->kind == PrimitiveKind::kHoldRotate)
      w.push_back({c.pin - 1, c.side});
    if (p.kind == PrimitiveKind::kReleasePull) w.push_back({c.pin - 1, c.side});
    const TautCable ta = taut_cable(s.f.p(), inflated, w, a.p()), tb = taut_cable(s.f.p(), inflated, w, b.p());
    std::printf("  c%d %-12s F %-6s %4zu poses (%.3f %.3f %6.1f) -> (%.3f %.3f %6.1f)  taut %.3f -> %.3f", p.contact + 1,
                to_string(p.kind), p.f_closed ? "closed" : "open", p.path.size(), a.x, a.y, a.theta * 180 / M_PI, b.x, b.y,
                b.theta * 180 / M_PI, ta.length, tb.length);
    if (!tb.wrap.empty()) std::printf("  wrap %.1f", tb.wrap.back() * 180 / M_PI);
    std::printf("\n");
    if (p.kind == PrimitiveKind::kReleasePull) made.push_back({c.pin - 1, c.side});
  }
  for (std::size_t k = 0; k < res.active_length_after.size(); ++k)
    std::printf("after contact %zu: active %.3f m, taut %.3f m\n", k + 1, res.active_length_after[k],
                res.cable_after[k].length);
  return res.status == PlanStatus::kOk ? 0 : 1;
}
