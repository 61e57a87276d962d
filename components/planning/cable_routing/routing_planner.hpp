#pragma once
// pliant::planning::routing — the contact-based routing planner (seed 001 ch. 6, Fig. 6.8): the
// rules of routing_geometry.hpp (options, validity, the per-contact primitives, the refusals
// before motion) with M's moves planned by OMPL (RRT-Connect in SE(2)). README.md here.
#include "planning/cable_routing/routing_geometry.hpp"

namespace pliant::planning::routing {

/// OMPL position planning of M in SE(2) (x, y within the workspace, theta in (-pi, pi]) with
/// RRT-Connect under `checker`, within options.time_budget (solve + simplify), path
/// simplification (shortcutting), then densification. A start state that fails the checker
/// is accepted only if a valid state is within 1 cm of it (M may leave a slightly invalid
/// pose, e.g. its start with a slack cable); else kInvalidStart with the reason.
MoveResult plan_move(const StateChecker& checker, const Pose2& start, const Pose2& goal, const PlannerOptions& options);

/// Plans contacts first_contact .. end of `task` from `scene`; the task's contacts before
/// first_contact are taken as made (a replan: the caller saw them made). Never throws for bad input: an invalid
/// task, scene or options is kInfeasible with the reason.
RoutingPlanResult plan_routing(const Scene& scene, const RoutingTask& task, int first_contact,
                               const PlannerOptions& options);

// Random layouts (pins, a consistent nominal configuration, the start): layout.hpp.

}  // namespace pliant::planning::routing
