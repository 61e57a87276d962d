#pragma once
// pliant::planning::routing — the routing planner's rules, without OMPL (seed 001 ch. 6, Fig. 6.8):
// options, scene, the validity of M's states, the per-contact search of primitives and
// check_nominal. The one source of truth for 'is this routable': the planner (routing_planner.hpp,
// which plans the moves with OMPL) and the random layouts (layout.hpp) both decide by it.
// README.md here: the model, the primitives, how an executor follows them; docs/cable_routing.md.
//
// Per contact k a plan holds, in this order (RoutingPlan primitives, `contact` = k; the move is
// planned by a MovePlanner: OMPL in plan_routing, the straight line in check_nominal):
//   1. ROUTING_MOVE         M's OMPL path from where it is to the pre-contact pose (the free
//                           cable, anchored at F or at the previous contact, points up to
//                           `approach_angle` beside pin k on the side away from the contact).
//                           F closed, or open (f_closed false) when the contact needs more cable
//                           than is between the grippers: it slides out through F.
//   2. ROUTING_HOLD_ROTATE  F closed: "reach": the free cable sweeps about its anchor (M on a
//                           constant-length arc about F, or winding/unwinding the previous pin)
//                           until it lies on pin k on the right side (point contact, psi = 0).
//                           An executor verifies here that pin k is touched on that side.
//   3. ROUTING_HOLD_ROTATE  F closed: "wrap": M winds the cable around pin k (the taut length
//                           kept constant, `slack` below the active length, or shorter where the
//                           workspace needs it) to the nominal wrap. Verify side and wrap.
//   4. ROUTING_RELEASE_PULL F open: M moves straight along the cable's exit tangent (theta
//                           fixed) by the slack the rotations left (active length - working
//                           length) + pull_distance (shorter if blocked, >= 5 mm), tensioning
//                           it; the cable slides through F and over the pins.
// Every path is densified (consecutive poses <= path_step apart and <= path_angle_step in
// theta) so that a velocity follower can track it pose to pose; the first pose is the start.
//
// Validity of M's state (StateChecker): inside the workspace box, M's footprint and F's at
// `clearance` from every pin and from each other, the taut cable around the contacts made no
// longer than the cable there is (the active length, F closed; the whole estimate, F open),
// the cable in the right homotopy class (each made contact's wrap in [min_wrap, max_wrap], the
// free segment off every other pin), and M's theta within max_misalignment of the cable's
// tangent at M.
//
// Refusals before any motion (PlanStatus::kInfeasible, reason in words): an invalid task or
// options, a pin named that the scene does not have, overlapping pins, a nominal
// configuration longer than the cable (e.g. pins farther apart than the cable allows), a wrap
// above max_wrap, a first contact on the other side of the start cable than the cable is, a contact whose reach or wrap cannot be done inside the workspace / off the
// other pins, a pre-contact pose that M cannot reach from its start with F holding (another pin
// between them as seen from the cable's anchor; a grid fill of M's free space, before OMPL), an
// invalid start state. kTimeout: OMPL found no path within the time budget.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "planning/cable_routing/cable_geometry.hpp"
#include "planning/cable_routing/task.hpp"

namespace pliant::planning::routing {

/// m: a move may leave an invalid start within this of it (e.g. its start with a slack cable).
constexpr double kStartExemption = 0.01;

struct PlannerOptions {
  double time_budget = 1.0;          ///< s wall per contact for OMPL (solve + simplify), > 0
  Footprint gripper;                 ///< M's and F's footprint (the cable bench's gripper_box)
  double clearance = 0.01;           ///< m, footprint to pins and footprint to footprint, >= 0
  double cable_radius = 0.004;       ///< m, half the cable's diameter (the pins inflate by it)
  double cable_clearance = 0.004;    ///< m, free cable segment to a pin it must not touch, >= 0
  double workspace_x = 0.35;         ///< m, M stays in |x| <= workspace_x (the bench's box)
  double workspace_y = 0.25;         ///< m, and |y| <= workspace_y
  double cable_length_estimate = 0.5;  ///< m, the whole cable (the user's estimate), > 0
  double f_reserve = 0.03;           ///< m of cable that stays behind F when it slides, >= 0
  double slack = 0.005;              ///< m, rotations keep the taut length this far below the active one
  double min_wrap = 5.0 * M_PI / 180.0;    ///< rad, a made contact's wrap may not drop below (contact lost)
  double max_wrap = 350.0 * M_PI / 180.0;  ///< rad, nor exceed (ambiguous with a lost contact)
  double max_misalignment = 60.0 * M_PI / 180.0;  ///< rad, |theta_M - cable tangent at M|
  /// rad, |theta_M| <= this: the wrist's range (the cable bench's |theta| <= pi, less 3 deg), so
  /// that no motion turns M through theta = +-pi (the bench clips there and the primitive stalls).
  double max_abs_theta = M_PI - 0.05;
  double approach_angle = 20.0 * M_PI / 180.0;    ///< rad, the reach rotation's sweep (tried smaller if blocked)
  double pull_distance = 0.02;       ///< m, the shortest tensioning pull, > 0
  double path_step = 0.005;          ///< m between consecutive poses of a path, > 0
  double path_angle_step = 0.05;     ///< rad between consecutive poses, > 0
  double check_resolution = 0.002;   ///< m, motion checks (OMPL's and the rotations') at least this fine
  bool IsValid(std::string* why = nullptr) const;
  /// Pins inflated by cable_radius (what the cable's axis cannot enter).
  std::vector<Pin> inflate(const std::vector<Pin>& pins) const;
  /// The longest active length F can let out to: cable_length_estimate - f_reserve.
  double max_active_length() const { return cable_length_estimate - f_reserve; }
};

/// Where things are when planning starts (from RoutingView + DualGripperState).
struct Scene {
  std::vector<Pin> pins;        ///< pin order (index 0 = pin 1), pin radii as seen (not inflated)
  Pose2 f;                      ///< F (the bench's left gripper)
  Pose2 m;                      ///< M now (right gripper)
  double active_length = 0.0;   ///< m of cable between F and M now (e.g. the view's arc length)
  /// Finite poses, active_length > 0, pins with finite centres and radii > 0.
  bool IsValid(std::string* why = nullptr) const;
};

enum class StateValidity {
  kValid,
  kOutsideWorkspace,
  kFootprintOnPin,
  kFootprintOnF,
  kCableTooShort,     ///< the taut cable would be longer than the cable there is
  kContactLost,       ///< a made contact's wrap left [min_wrap, max_wrap]
  kCableOnOtherPin,   ///< the free cable touches a pin it must not (another homotopy class)
  kMisaligned,        ///< theta too far from the cable's tangent at M
  kNoCable,           ///< no taut cable (M inside a pin, ...)
};
const char* to_string(StateValidity v);

/// Validity of M's states in one situation of the plan (contacts made, active length, F's jaw).
class StateChecker {
 public:
  /// ignore_pin: a pin the free cable may touch (the one being reached), -1 none.
  StateChecker(const Scene& scene, const PlannerOptions& options, std::vector<Wrap> made, double active_length,
               bool f_closed, int ignore_pin = -1);
  StateValidity check(const Pose2& m, std::string* why = nullptr) const;
  bool valid(const Pose2& m) const { return check(m) == StateValidity::kValid; }
  /// The taut cable at m (around the made contacts).
  TautCable cable(const Pose2& m) const;
  const std::vector<Pin>& inflated_pins() const { return inflated_; }

 private:
  const Scene* scene_;
  const PlannerOptions* o_;
  std::vector<Pin> inflated_;
  std::vector<Vec2> f_box_;
  std::vector<Wrap> made_;
  double length_limit_;
  int ignore_pin_;
};

enum class MoveStatus { kOk, kInvalidStart, kInvalidGoal, kTimeout };
const char* to_string(MoveStatus s);

struct MoveResult {
  MoveStatus status = MoveStatus::kTimeout;
  std::string reason;
  std::vector<Pose2> path;   ///< simplified and densified, start first, goal last
  double planning_ms = 0.0;  ///< wall, OMPL setup + solve + simplify
};

/// Plans M's move from start to goal under `checker` (plan_move in routing_planner.hpp: OMPL).
using MovePlanner = std::function<MoveResult(const StateChecker& checker, const Pose2& start, const Pose2& goal,
                                             const PlannerOptions& options)>;

enum class PrimitiveKind { kMove, kHoldRotate, kReleasePull };
const char* to_string(PrimitiveKind k);

struct Primitive {
  PrimitiveKind kind = PrimitiveKind::kMove;
  int contact = 0;            ///< index in the task's contacts
  bool f_closed = true;
  std::vector<Pose2> path;
};

enum class PlanStatus { kOk, kInfeasible, kTimeout };
const char* to_string(PlanStatus s);

struct RoutingPlanResult {
  PlanStatus status = PlanStatus::kInfeasible;
  std::string reason;                       ///< why not ok, in words (names the contact and pin)
  int first_contact = 0;
  std::vector<Primitive> primitives;        ///< empty unless ok
  std::vector<double> acmi_nominal;         ///< rad, per task contact: acmi(touching, nominal wrap)
  std::vector<double> planning_ms_contact;  ///< wall ms of OMPL per planned contact (first_contact on)
  double planning_ms = 0.0;                 ///< their sum
  /// The model's cable at the end of each planned contact (after its pull): the nominal
  /// configuration as planned (for figures and for the executor's expectations).
  std::vector<TautCable> cable_after;
  std::vector<double> active_length_after;  ///< m, the model's active length after each pull
};

/// The planner's search: the refusals before any motion, then per contact k the working
/// lengths, the reach and wrap rotations, the pull and the reachability of the pre-contact pose,
/// with the move (current pose -> pre-contact pose) planned by `move` within what is left of the
/// contact's time budget (a failed move: the next working length). An empty `move` takes the
/// straight line, unchecked (check_nominal). Never throws for bad input: an invalid task,
/// scene or options is kInfeasible with the reason.
RoutingPlanResult search_routing(const Scene& scene, const RoutingTask& task, int first_contact,
                                 const PlannerOptions& options, const MovePlanner& move);

/// The refusals before any motion, without OMPL: "" if the nominal configuration is feasible
/// in the scene as far as the geometry shows (the static checks above, then every contact's
/// reach, wrap and pull as plan_routing would choose them; the moves are not planned, only
/// their reachability), else the reason. Deterministic; milliseconds.
std::string check_nominal(const Scene& scene, const RoutingTask& task, int first_contact, const PlannerOptions& options);

}  // namespace pliant::planning::routing
