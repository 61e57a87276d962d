#pragma once
// pliant::planning::routing — random routing layouts (`scenario:=random seed:=N`): the ONE draw
// of pins, nominal configuration and start that the cable bench (the world: where the pins
// are, where M grasps the cable) and routing_eval use, and whose task (pins by number, sides,
// wraps: what a user would type) the chain takes for `contacts:=random` (draw_random_task).
// Pure geometry (Eigen, fmt): no OMPL, no DDS; the planner still checks and plans the task
// from what the localizer sees. README.md here, "Random layouts".
//
// Construction (deterministic in the seed, splitmix64, no std:: distributions):
//  - n = 1..3 pins; F at `f` (the bench's left gripper), the start cable along F's +x.
//  - Pin 1 at first_min..first_max from F, first_angle_min..max above or below the start line
//    (below: side cw, the cable passes over it; above: ccw): the start cable passes it on
//    the side the contact needs (F holds it: it cannot be swung across the pin).
//  - Pin k+1 from pin k: the cable leaves pin k after a final wrap psi_k drawn in
//    [final_wrap_min, final_wrap_max] (the turn of the finished configuration), runs a straight
//    tangent of tangent_min..tangent_max, and touches pin k+1 on a random side; pin k+1's
//    centre follows from that tangent point. So every contact of the nominal configuration
//    is geometrically consistent (no contact needs a loop round the previous pin).
//  - The task's wrap of contact k < n (judged at its completion, before contact k+1's motion:
//    task.hpp) is psi_k - s_k s_{k+1} approach: the cable then points `approach` short of pin
//    k+1's tangent, where the next reach starts. The last contact's wrap is drawn in
//    [last_wrap_min, last_wrap_max].
//  - Checks (else the next draw): pins inside the region and apart (gap >= min_gap), every
//    straight cable segment >= segment_clearance off the other pins, M at every completion
//    (free_length along the cable) inside the workspace with |theta| <= max_theta, the whole
//    nominal cable <= max_length; then the planner's own rules (routing_geometry.hpp:
//    check_nominal with `planner`, the chain's planner options, from the start below, also
//    with the pins perturbed by sensing_margin): a layout the planner would refuse before any
//    motion, or would refuse for a pin seen 1 mm off, is drawn again. Geometry only: the
//    moves' reachability is the flood fill, no OMPL search (the success rate is not circular).
//  - Start: M grasps the cable at the length contact 1 needs (seed Fig. 6.10: the initial pose
//    follows from the contacts): start_length = F -> pin 1 -> its wrap + free_length, M on the
//    start line at start_length - start_bow from F, beyond pin 1.
#include <cstdint>
#include <string>
#include <vector>

#include "planning/cable_routing/cable_geometry.hpp"
#include "planning/cable_routing/routing_geometry.hpp"
#include "planning/cable_routing/task.hpp"

namespace pliant::planning::routing {

struct RandomLayoutOptions {
  Pose2 f{-0.25, 0.0, 0.0};                      ///< F (the bench's left gripper)
  double first_min = 0.12, first_max = 0.16;     ///< m, F to pin 1's centre
  double first_angle_min = 10.0, first_angle_max = 20.0;  ///< deg, pin 1 off the start line
  double radius_min = 0.012, radius_max = 0.02;  ///< m, pin radii
  double cable_radius = 0.004;                   ///< m, half the cable's diameter
  double tangent_min = 0.11, tangent_max = 0.15; ///< m, straight cable between two pins
  double final_wrap_min = 40.0, final_wrap_max = 100.0;  ///< deg, turn at a pin that is not the last
  double last_wrap_min = 45.0, last_wrap_max = 140.0;    ///< deg, the last contact's wrap
  double approach = 20.0;                        ///< deg, a completed contact points this short of the next
  double free_length = 0.06;                     ///< m, cable from the last contact to M at a completion
  double m_clearance = 0.065;                    ///< m, M at a completion to another pin's surface (its 4.5 cm jaw ahead + 1 cm + margin)
  double region_x = 0.28, region_y = 0.19;       ///< m, pin centres in |x|, |y| <= these
  double workspace_x = 0.30, workspace_y = 0.22; ///< m, M at a completion within these (margin to the bench's)
  double max_theta = 150.0;                      ///< deg, |M's heading| at a completion
  double min_gap = 0.04;                         ///< m, between two pins' surfaces
  double segment_clearance = 0.012;              ///< m, a straight cable segment to another pin's surface
  double max_length = 0.62;                      ///< m, the whole nominal cable (F can let out the rest)
  double start_bow = 0.005;                      ///< m, start chord = start_length - this (a shallow bow)
  double start_line_clearance = 0.03;            ///< m, pin 1's surface to the start line (the start cable bows ~2.6 cm downwards)
  int max_draws = 4000;                          ///< layouts tried before giving up (seed 3: 580, its first 3-pin one the planner passes)
  /// The planner's options the layout must pass check_nominal with: the chain's (routing_chain.xml
  /// sets cable_length_estimate 0.8 m; the rest are the component's defaults).
  PlannerOptions planner = chain_planner_options();
  bool check_routable = true;                    ///< false: the layout's own checks only (tests, diagnosis)
  /// m: check_nominal must pass with the pins' radii this much larger and smaller, and with
  /// the pins shifted by it in +-x and +-y (the localizer's pins: radius and centre within ~1 mm;
  /// seed 14 passed as drawn and was refused live for pin 1 seen 0.3 mm larger). 0: as drawn only.
  double sensing_margin = 0.001;
  static PlannerOptions chain_planner_options() {
    PlannerOptions p;
    p.cable_length_estimate = 0.8;
    return p;
  }
  bool IsValid(std::string* why = nullptr) const;
};

struct RandomLayout {
  bool ok = false;
  std::string why;               ///< when !ok
  std::vector<Pin> pins;         ///< pin order (increasing x; pin n = pins[n-1]), true radii
  RoutingTask task;              ///< contacts in order, pins by that numbering
  double start_length = 0.0;     ///< m, active cable between F and M at the start
  Pose2 m_start;                 ///< M's start pose
  std::vector<Vec2> m_completion;  ///< M at each contact's completion (nominal)
  int draws = 0;                 ///< layouts drawn until this one
  int unroutable = 0;            ///< of them, refused by check_nominal (the rest by the layout's own checks)
};

/// The layout of `seed` (see above). ok false with the reason if no draw passed the checks.
RandomLayout draw_random_layout(std::uint64_t seed, const RandomLayoutOptions& options = {});

/// "x y r  x y r ..." (m, 4 decimals) for the bench's `pins` parameter and for reports.
std::string format_pins(const std::vector<Pin>& pins);

}  // namespace pliant::planning::routing
