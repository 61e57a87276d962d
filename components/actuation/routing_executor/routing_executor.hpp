#pragma once
// pliant::actuation::routing — execution of a cable-routing plan (seed 001 ch. 6) by the moving
// gripper M, with F fixed: the DDS-free core of the `routing_executor` component
// (routing_executor_component.cpp; wiring: README.md; design: docs/cable_routing.md).
//
// A plan (planning::RoutingPlan) is a sequence of primitives; each names the task contact it
// serves, F's jaw and M's path (SE(2) poses in the bench frame). The executor
//   - follows each path with a pose-error velocity law (pose_velocity): every axis of the
//     error is covered in the same time T = max(time_constant, |e_x|/v_max, |e_y|/v_max,
//     |e_theta|/w_max), so M moves on the straight SE(2) segment to the next waypoint at the
//     largest speed the per-axis limits allow (the bench's limits are per axis) and
//     approaches the last waypoint exponentially with time_constant;
//   - after the last primitive of a contact, commands zero, waits `settle` s and verifies the
//     contact in the first good view stamped after that: touching, on the expected side, wrap
//     within wrap_tolerance of the nominal. A contact not made is re-planned (a ReplanRequest)
//     at most max_replans times per contact, then the run FAILS naming the contact and why;
//   - holds (zero velocity, phase HOLDING, every bad frame counted) while the view is bad
//     (pin occluded, cable not found, no calibration, rejected) or stale, while the gripper
//     state is stale and while pliant/stop is engaged, and resumes where it was;
//   - refuses a plan whose status is not OK: FAILED with the planner's reason before any
//     motion (or, for a replan, before any further motion);
//   - a primitive whose gripper stops progressing (a taut cable stops the arm: the bench
//     refuses the step) for stall_time ends early and its contact is verified at once.
// No time source of its own: every call carries the deployment clock in ns.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace pliant::actuation::routing {

struct Pose2 {
  double x = 0.0, y = 0.0, theta = 0.0;  ///< m, m, rad (bench frame)
};
struct Velocity2 {
  double vx = 0.0, vy = 0.0, w = 0.0;  ///< m/s, m/s, rad/s
  bool zero() const { return vx == 0.0 && vy == 0.0 && w == 0.0; }
};

enum class PrimitiveKind { kMove, kHoldRotate, kReleasePull };
const char* to_string(PrimitiveKind k);

struct Primitive {
  PrimitiveKind kind = PrimitiveKind::kMove;
  std::uint32_t contact = 0;  ///< index in the task's contact list
  bool f_closed = true;       ///< F's jaw during the primitive
  std::vector<Pose2> path;    ///< M's poses; the first is the start
};

struct Plan {
  std::uint32_t revision = 0;
  bool ok = false;             ///< status OK
  std::string refusal;         ///< when !ok: the planner's status and reason
  std::uint32_t first_contact = 0;
  std::vector<Primitive> primitives;
  double planning_ms = 0.0;
};

/// What the executor checks after a contact's last primitive.
struct ExpectedContact {
  std::uint32_t pin = 0;  ///< pin id as the view numbers them (RoutingView PinContact.pin, 0-based;
                          ///< messages name it by the task's 1-based number, pin + 1)
  int side = 1;           ///< +1 anticlockwise (ccw) walking from F to M, -1 clockwise
  double wrap = 0.0;      ///< rad, nominal wrap angle
};

struct ContactSighting {
  std::uint32_t pin = 0;
  bool touching = false;
  int side = 0;
  double wrap = 0.0;  ///< rad
};

struct ViewObservation {
  bool ok = false;     ///< quality OK
  std::string reason;  ///< why not (quality name + the localizer's reason)
  std::int64_t stamp_ns = 0;
  std::vector<ContactSighting> contacts;
};

struct FollowerOptions {
  double max_linear_speed = 0.05;        ///< m/s, per axis (the cable bench's limit)
  double max_angular_speed = 0.5;        ///< rad/s
  double time_constant = 0.15;           ///< s, approach of the last waypoint
  double waypoint_tolerance = 0.004;     ///< m, an intermediate waypoint counts as passed
  double waypoint_angle_tolerance = 0.05;  ///< rad
  double goal_tolerance = 0.0015;        ///< m, the last waypoint counts as reached
  double goal_angle_tolerance = 0.01;    ///< rad
  bool IsValid(std::string* why = nullptr) const;
};

/// The law: velocity from `from` towards `to` covering every axis in the same time
/// T = max(t_min, |e_x|/v_max, |e_y|/v_max, |e_theta|/w_max); the angle error is wrapped to
/// (-pi, pi]. t_min = 0 gives full speed (intermediate waypoints), time_constant the approach.
Velocity2 pose_velocity(const Pose2& from, const Pose2& to, double t_min, const FollowerOptions& o);

/// Follows one path waypoint by waypoint (pose_velocity towards the current one).
class PathFollower {
 public:
  explicit PathFollower(FollowerOptions o = {}) : o_(o) {}
  void reset(std::vector<Pose2> path);
  /// The command for M at pose `m`; advances past reached waypoints; zero once done.
  Velocity2 step(const Pose2& m);
  bool done() const { return next_ >= path_.size(); }
  std::size_t next_waypoint() const { return next_; }
  std::size_t size() const { return path_.size(); }

 private:
  FollowerOptions o_;
  std::vector<Pose2> path_;
  std::size_t next_ = 0;
};

struct ExecutorOptions {
  FollowerOptions follower;
  int max_replans = 2;             ///< re-plans per contact before FAILED
  double wrap_tolerance = 0.2617993877991494;  ///< rad (15 deg), |wrap - nominal| accepted
  double settle = 0.3;             ///< s after a contact's primitives before a view verifies it
  double max_age = 0.5;            ///< s, gripper state older than this: hold
  double view_max_age = 1.0;       ///< s, a view older than this (by arrival): hold
  double stall_time = 1.5;         ///< s without progress ends a primitive
  double stall_distance = 0.001;   ///< m (and 10x this in rad): progress
  double replan_timeout = 10.0;    ///< s to wait for a requested plan, then FAILED
  bool IsValid(std::string* why = nullptr) const;
};

enum class Phase { kWaiting, kExecuting, kVerifying, kHolding, kDone, kFailed };
const char* to_string(Phase p);

struct ExecutorStatus {
  Phase phase = Phase::kWaiting;
  std::string reason;
  std::uint32_t contact = 0;
  std::uint32_t contacts_made = 0;
  std::uint32_t contacts = 0;
  std::uint32_t replans = 0;
  std::uint32_t held_frames = 0;
  double planning_ms = 0.0;  ///< sum over the plans used
  std::uint32_t revision = 0;
};

struct ReplanOrder {
  std::uint32_t contact = 0;
  std::uint32_t attempt = 0;  ///< 1 for the first retry of this contact
  std::string reason;
};

struct TickOutput {
  Velocity2 m;                        ///< M's velocity (F always gets zero)
  bool f_closed = true;               ///< F's jaw
  std::optional<ReplanOrder> replan;  ///< send this ReplanRequest now
  bool status_changed = false;        ///< phase, reason or counts changed: publish a status
};

class RoutingExecutor {
 public:
  /// task: the contacts in the order they are made (may be set later, set_task, e.g. when a
  /// random task needs the pin count of the first view). Throws std::invalid_argument for
  /// invalid options.
  RoutingExecutor(ExecutorOptions o, std::vector<ExpectedContact> task);
  void set_task(std::vector<ExpectedContact> task);
  bool has_task() const { return !task_.empty(); }

  /// A plan sample: taken when its revision is newer than the one executing (the first plan
  /// is taken whatever its revision). A plan that is not OK fails the run with its reason.
  void observe_plan(const Plan& plan, std::int64_t now_ns);
  void observe_view(const ViewObservation& view, std::int64_t arrival_ns);
  void observe_pose(const Pose2& m, std::int64_t arrival_ns);

  /// One control step at now_ns.
  TickOutput tick(std::int64_t now_ns, bool stop_engaged);

  const ExecutorStatus& status() const { return status_; }
  Phase phase() const { return status_.phase; }
  /// Index of the executing primitive in the current plan.
  std::size_t primitive() const { return prim_; }
  std::uint32_t stalls() const { return stalls_; }

 private:
  void set_phase(Phase p, std::string reason);
  void fail(std::string reason);
  void start_plan(std::int64_t now_ns);
  void start_primitive(std::int64_t now_ns);
  void end_of_contact(std::int64_t now_ns, const std::string& why);
  /// Empty when the contact is made as expected, else why not.
  std::string check_contact(std::uint32_t contact, const ViewObservation& v) const;
  bool last_of_contact(std::size_t i) const;

  ExecutorOptions o_;
  std::vector<ExpectedContact> task_;
  ExecutorStatus status_;
  bool changed_ = true;

  std::optional<Plan> plan_;
  bool plan_pending_ = false;  ///< a new plan to start at the next tick
  bool awaiting_replan_ = false;
  std::int64_t replan_sent_ns_ = 0;
  std::optional<ReplanOrder> replan_out_;
  std::vector<int> replans_per_contact_;

  std::optional<ViewObservation> view_;
  std::int64_t view_arrival_ns_ = 0;
  std::optional<Pose2> pose_;
  std::int64_t pose_arrival_ns_ = 0;

  PathFollower follower_;
  std::size_t prim_ = 0;
  bool f_closed_ = true;
  Phase active_ = Phase::kWaiting;  ///< EXECUTING or VERIFYING underneath a HOLDING
  std::int64_t verify_after_ns_ = 0;
  std::string stall_note_;
  Pose2 progress_pose_;
  std::int64_t progress_ns_ = 0;
  std::uint32_t stalls_ = 0;
};

}  // namespace pliant::actuation::routing
