// Contact-based routing planner (routing_planner.hpp; README.md).
#include "planning/cable_routing/routing_planner.hpp"

#include <fmt/format.h>
#include <ompl/base/spaces/SE2StateSpace.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <mutex>

namespace pliant::planning::routing {
namespace {

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

std::vector<Pose2> densify(const std::vector<Pose2>& in, double step, double astep) {
  std::vector<Pose2> out;
  if (in.empty()) return out;
  out.push_back(in.front());
  for (std::size_t i = 1; i < in.size(); ++i) {
    const Pose2 a = in[i - 1], b = in[i];
    const double dth = wrap_pi(b.theta - a.theta);
    const double d = std::hypot(b.x - a.x, b.y - a.y);
    const int n = std::max(1, static_cast<int>(std::ceil(std::max(d / step, std::abs(dth) / astep) - 1e-9)));
    for (int j = 1; j <= n; ++j) {
      const double t = static_cast<double>(j) / n;
      out.push_back({a.x + t * (b.x - a.x), a.y + t * (b.y - a.y), wrap_pi(a.theta + t * dth)});
    }
  }
  return out;
}
}  // namespace

// ---- OMPL ---------------------------------------------------------------------------------------

MoveResult plan_move(const StateChecker& checker, const Pose2& start, const Pose2& goal, const PlannerOptions& o) {
  namespace ob = ompl::base;
  namespace og = ompl::geometric;
  static std::once_flag quiet;
  std::call_once(quiet, [] { ompl::msg::setLogLevel(ompl::msg::LOG_WARN); });
  MoveResult r;
  const auto t0 = std::chrono::steady_clock::now();
  std::string why;
  if (checker.check(goal, &why) != StateValidity::kValid) {
    r.status = MoveStatus::kInvalidGoal;
    r.reason = "goal pose invalid: " + why;
    return r;
  }
  bool exempt_start = false;
  if (checker.check(start, &why) != StateValidity::kValid) {
    // Accept it only if a valid pose is close by (sampled ring of 1 cm and +-0.3 rad).
    bool near = false;
    for (int i = 0; i < 48 && !near; ++i) {
      const double a = 2.0 * M_PI * i / 16.0, rad = kStartExemption * (1 + i / 16) / 3.0;
      const Pose2 q{start.x + rad * std::cos(a), start.y + rad * std::sin(a), start.theta + 0.1 * ((i % 7) - 3)};
      near = checker.valid(q);
    }
    if (!near) {
      r.status = MoveStatus::kInvalidStart;
      r.reason = "M's start pose is invalid: " + why;
      r.planning_ms = ms_since(t0);
      return r;
    }
    exempt_start = true;
  }
  auto space = std::make_shared<ob::SE2StateSpace>();
  ob::RealVectorBounds bounds(2);
  bounds.setLow(0, -o.workspace_x);
  bounds.setHigh(0, o.workspace_x);
  bounds.setLow(1, -o.workspace_y);
  bounds.setHigh(1, o.workspace_y);
  space->setBounds(bounds);
  og::SimpleSetup ss(space);
  const Pose2 s0 = start;
  ss.setStateValidityChecker([&checker, s0, exempt_start](const ob::State* st) {
    const auto* se = st->as<ob::SE2StateSpace::StateType>();
    const Pose2 p{se->getX(), se->getY(), se->getYaw()};
    if (exempt_start && std::hypot(p.x - s0.x, p.y - s0.y) <= kStartExemption) return true;
    return checker.valid(p);
  });
  ss.getSpaceInformation()->setStateValidityCheckingResolution(o.check_resolution / space->getMaximumExtent());
  ob::ScopedState<ob::SE2StateSpace> a(space), b(space);
  a->setXY(std::clamp(start.x, -o.workspace_x, o.workspace_x), std::clamp(start.y, -o.workspace_y, o.workspace_y));
  a->setYaw(wrap_pi(start.theta));
  b->setXY(goal.x, goal.y);
  b->setYaw(wrap_pi(goal.theta));
  ss.setStartAndGoalStates(a, b);
  ss.setPlanner(std::make_shared<og::RRTConnect>(ss.getSpaceInformation()));
  ss.setup();
  const ob::PlannerStatus st = ss.solve(o.time_budget);
  if (st != ob::PlannerStatus::EXACT_SOLUTION) {
    r.status = MoveStatus::kTimeout;
    r.planning_ms = ms_since(t0);
    r.reason = fmt::format("OMPL (RRT-Connect) found no path within {:.2f} s: {}", o.time_budget, st.asString());
    return r;
  }
  const double left = o.time_budget - ms_since(t0) / 1e3;
  if (left > 0.0) ss.simplifySolution(left);
  const og::PathGeometric& path = ss.getSolutionPath();
  std::vector<Pose2> poses;
  poses.push_back(start);
  for (std::size_t i = 1; i < path.getStateCount(); ++i) {
    const auto* se = path.getState(i)->as<ob::SE2StateSpace::StateType>();
    poses.push_back({se->getX(), se->getY(), se->getYaw()});
  }
  poses.back() = goal;
  r.path = densify(poses, o.path_step, o.path_angle_step);
  r.planning_ms = ms_since(t0);
  r.status = MoveStatus::kOk;
  return r;
}

RoutingPlanResult plan_routing(const Scene& scene, const RoutingTask& task, int first_contact, const PlannerOptions& o) {
  return search_routing(scene, task, first_contact, o, plan_move);
}

}  // namespace pliant::planning::routing
