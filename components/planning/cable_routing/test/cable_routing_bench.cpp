// cable_routing_bench: OMPL planning time per contact (wall, RRT-Connect solve + simplify)
// over the random layouts of draw_random_layout (pins, task and start per seed; layout.hpp),
// p50 / p95 / max, and the whole plan's wall time (geometry search included).
//   build/bench/cable_routing_bench [layouts=60] [budget_s=1.0]
// Scene: F at (-0.25, 0), M and the active length at the layout's start, 1-3 pins; the user's
// cable estimate 0.8 m (the routing deployments').
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "planning/cable_routing/layout.hpp"
#include "planning/cable_routing/routing_planner.hpp"

using namespace pliant::planning::routing;

namespace {
double pct(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * (v.size() - 1) + 0.5))];
}
}  // namespace

int main(int argc, char** argv) {
  const int layouts = argc > 1 ? std::atoi(argv[1]) : 60;
  PlannerOptions o;
  o.cable_length_estimate = 0.8;
  if (argc > 2) o.time_budget = std::atof(argv[2]);
  std::vector<double> per_contact, per_contact_ok, wall_plan;
  std::map<std::string, int> outcomes;
  int ok = 0, planned = 0;
  for (int seed = 1; seed <= layouts; ++seed) {
    const RandomLayout l = draw_random_layout(static_cast<std::uint64_t>(seed));
    if (!l.ok) {
      ++outcomes["no layout"];
      continue;
    }
    const RoutingTask& task = l.task;
    Scene s;
    s.f = {-0.25, 0.0, 0.0};
    s.m = l.m_start;
    s.active_length = l.start_length;
    s.pins = l.pins;
    ++planned;
    const auto t0 = std::chrono::steady_clock::now();
    const RoutingPlanResult r = plan_routing(s, task, 0, o);
    wall_plan.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    for (double ms : r.planning_ms_contact) per_contact.push_back(ms);
    if (r.status == PlanStatus::kOk) {
      for (double ms : r.planning_ms_contact) per_contact_ok.push_back(ms);
      ++ok;
      ++outcomes["ok"];
    } else {
      ++outcomes[std::string(to_string(r.status)) + ": " + r.reason.substr(0, 110)];
      if (argc > 3) std::printf("seed %d task %s: %s\n", seed, format_task(task).c_str(), r.reason.c_str());
    }
  }
  std::printf("cable_routing_bench: %d layouts (%d planned), budget %.2f s per contact\n", layouts, planned, o.time_budget);
  std::printf("plans ok: %d of %d\n", ok, planned);
  std::printf("OMPL per contact (%zu): p50 %.1f ms  p95 %.1f ms  max %.1f ms\n", per_contact.size(), pct(per_contact, 0.5),
              pct(per_contact, 0.95), pct(per_contact, 1.0));
  std::printf("OMPL per contact of the plans that succeeded (%zu): p50 %.1f ms  p95 %.1f ms  max %.1f ms\n",
              per_contact_ok.size(), pct(per_contact_ok, 0.5), pct(per_contact_ok, 0.95), pct(per_contact_ok, 1.0));
  std::printf("whole plan wall (%zu): p50 %.1f ms  p95 %.1f ms  max %.1f ms\n", wall_plan.size(), pct(wall_plan, 0.5),
              pct(wall_plan, 0.95), pct(wall_plan, 1.0));
  for (const auto& [k, v] : outcomes) std::printf("  %3d  %s\n", v, k.c_str());
  return 0;
}
