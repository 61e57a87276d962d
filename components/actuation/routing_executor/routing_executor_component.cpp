// routing_executor: executes a cable-routing plan (planning::RoutingPlan) with the cable
// bench's grippers — F (left) still, its jaw on routing/jaw; M (right) follows each
// primitive's path — verifies every contact in the fixture localizer's view, re-plans a contact
// not made (routing/replan) at most max_replans times, holds on a bad or stale view, and
// reports on routing/status. The orchestration is the DDS-free routing::RoutingExecutor
// (routing_executor.hpp); this file binds it to ports and parameters. Wiring: README.md.
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "actuation/routing_executor/routing_executor.hpp"
#include "actuation/routing_executor/routing_executor_component.hpp"
#include "actuation/routing_executor/routing_task.hpp"
#include "pliant/idl/dlo_traits.hpp"
#include "pliant/idl/routing_traits.hpp"
#include "pliant/idl/system_traits.hpp"

namespace pliant::actuation {

namespace {
namespace rx = routing;

RoutingPhase to_idl(rx::Phase p) {
  switch (p) {
    case rx::Phase::kWaiting: return ROUTING_WAITING;
    case rx::Phase::kExecuting: return ROUTING_EXECUTING;
    case rx::Phase::kVerifying: return ROUTING_VERIFYING;
    case rx::Phase::kHolding: return ROUTING_HOLDING;
    case rx::Phase::kDone: return ROUTING_DONE;
    case rx::Phase::kFailed: return ROUTING_FAILED;
  }
  return ROUTING_WAITING;
}

const char* plan_status_name(planning::RoutingPlanStatus s) {
  switch (s) {
    case planning::ROUTING_PLAN_OK: return "OK";
    case planning::ROUTING_PLAN_INFEASIBLE: return "INFEASIBLE";
    case planning::ROUTING_PLAN_TIMEOUT: return "TIMEOUT";
    case planning::ROUTING_PLAN_NO_VIEW: return "NO_VIEW";
  }
  return "?";
}

const char* view_quality_name(sensing::RoutingViewQuality q) {
  switch (q) {
    case sensing::ROUTING_VIEW_OK: return "ok";
    case sensing::ROUTING_VIEW_NO_CALIBRATION: return "no calibration";
    case sensing::ROUTING_VIEW_PIN_OCCLUDED: return "pin occluded";
    case sensing::ROUTING_VIEW_CABLE_NOT_FOUND: return "cable not found";
    case sensing::ROUTING_VIEW_REJECTED: return "rejected";
  }
  return "?";
}

rx::Plan plan_from_msg(const planning::RoutingPlan& m) {
  rx::Plan p;
  p.revision = m.revision();
  p.ok = m.status() == planning::ROUTING_PLAN_OK;
  if (!p.ok)
    p.refusal = fmt::format("planner: {} (plan revision {}): {}", plan_status_name(m.status()), m.revision(),
                            m.reason());
  p.first_contact = m.first_contact();
  p.planning_ms = std::isfinite(m.planning_ms()) ? m.planning_ms() : 0.0;
  for (const auto& q : m.primitives()) {
    rx::Primitive r;
    r.kind = q.kind() == planning::ROUTING_MOVE          ? rx::PrimitiveKind::kMove
             : q.kind() == planning::ROUTING_HOLD_ROTATE ? rx::PrimitiveKind::kHoldRotate
                                                         : rx::PrimitiveKind::kReleasePull;
    r.contact = q.contact();
    r.f_closed = q.f_closed();
    for (const auto& w : q.path()) r.path.push_back({w.x(), w.y(), w.theta()});
    p.primitives.push_back(std::move(r));
  }
  return p;
}

rx::ViewObservation view_from_msg(const sensing::RoutingView& m) {
  rx::ViewObservation v;
  v.ok = m.quality() == sensing::ROUTING_VIEW_OK;
  if (!v.ok) v.reason = m.reason().empty() ? view_quality_name(m.quality())
                                           : fmt::format("{}: {}", view_quality_name(m.quality()), m.reason());
  v.stamp_ns = m.header().stamp_ns();
  for (const auto& c : m.contacts()) {
    if (!std::isfinite(c.wrap_angle())) continue;
    v.contacts.push_back({c.pin(), c.touching(), static_cast<int>(c.side()), c.wrap_angle()});
  }
  return v;
}
}  // namespace

class RoutingExecutorComponent : public runtime::Component {
 public:
  RoutingExecutorComponent() {
    const rx::ExecutorOptions d;
    plan_ = &declare_input<planning::RoutingPlan>("plan", "routing/plan", "the planner's primitives", "latched");
    view_ = &declare_input<sensing::RoutingView>("view", "routing/view", "pins, cable and contacts from the camera");
    state_ = &declare_input<DualGripperState>("gripper_state", "dlo/gripper_state", "gripper readback (poses)");
    command_ = &declare_output<DualGripperCommand>("command", "dlo/command", "gripper velocities: F zero, M the path");
    jaw_ = &declare_output<JawCommand>("jaw", "routing/jaw", "gripper F's jaw");
    status_ = &declare_output<RoutingStatus>("status", "routing/status", "phase, contact, counts");
    replan_ = &declare_output<planning::ReplanRequest>("replan", "routing/replan", "a contact not made: plan again");

    contacts_ = declare_parameter("contacts", "",
                                  "task: 'pin:side:wrap_deg ...' in order (side ccw|cw), or 'random' with task_seed");
    task_seed_ = declare_parameter("task_seed", 1, "contacts:=random: the task's seed").range(0, 4294967295.0);
    max_replans_ = declare_parameter("max_replans", d.max_replans, "re-plans per contact before FAILED").range(0, 20);
    wrap_tol_ = declare_parameter("wrap_tolerance_deg", 15.0, "a contact is made with |wrap - nominal| <= this")
                    .range(0.1, 180.0)
                    .unit("deg");
    settle_ = declare_parameter("settle", d.settle, "after a contact's primitives: wait before verifying")
                  .range(0.0, 10.0)
                  .unit("s");
    max_age_ = declare_parameter("max_age", d.max_age, "gripper state older than this: hold").range(1e-3, 60.0).unit("s");
    view_max_age_ = declare_parameter("view_max_age", d.view_max_age, "view older than this (arrival): hold")
                        .range(1e-3, 60.0)
                        .unit("s");
    stall_time_ = declare_parameter("stall_time", d.stall_time, "no progress for this long ends a primitive")
                      .range(0.01, 100.0)
                      .unit("s");
    replan_timeout_ = declare_parameter("replan_timeout", d.replan_timeout, "wait this long for a re-plan, then FAILED")
                          .range(0.01, 1000.0)
                          .unit("s");
    max_lin_ = declare_parameter("max_linear_speed", d.follower.max_linear_speed, "M: per-axis speed limit")
                   .range(1e-6, 10.0)
                   .unit("m/s");
    max_ang_ = declare_parameter("max_angular_speed", d.follower.max_angular_speed, "M: rotation speed limit")
                   .range(1e-6, 100.0)
                   .unit("rad/s");
    time_constant_ = declare_parameter("time_constant", d.follower.time_constant, "approach of a path's last pose")
                         .range(1e-3, 10.0)
                         .unit("s");
    waypoint_tol_ = declare_parameter("waypoint_tolerance", d.follower.waypoint_tolerance,
                                      "an intermediate pose counts as passed within this")
                        .range(1e-5, 1.0)
                        .unit("m");
    goal_tol_ = declare_parameter("goal_tolerance", d.follower.goal_tolerance, "a path's last pose is reached within this")
                    .range(1e-5, 1.0)
                    .unit("m");
    rate_ = declare_parameter("rate", 50.0, "control (command) rate").range(1.0, 1000.0).unit("Hz");
    status_rate_ = declare_parameter("status_rate", 5.0, "status and jaw heartbeat rate").range(0.1, 1000.0).unit("Hz");
    add_periodic("control", rate_, [this] { tick(); });
    add_periodic("status", status_rate_, [this] {
      publish_status();
      send_jaw(last_f_closed_);
    });
  }

 private:
  void on_configure() override {
    rx::ExecutorOptions o;
    o.max_replans = static_cast<int>(*max_replans_);
    o.wrap_tolerance = *wrap_tol_ * M_PI / 180.0;
    o.settle = *settle_;
    o.max_age = *max_age_;
    o.view_max_age = *view_max_age_;
    o.stall_time = *stall_time_;
    o.replan_timeout = *replan_timeout_;
    o.follower.max_linear_speed = *max_lin_;
    o.follower.max_angular_speed = *max_ang_;
    o.follower.time_constant = *time_constant_;
    o.follower.waypoint_tolerance = *waypoint_tol_;
    o.follower.goal_tolerance = *goal_tol_;
    std::string why;
    PLIANT_THROW_UNLESS(o.IsValid(&why), runtime::ConfigureError, "{}", why);
    PLIANT_THROW_UNLESS(!contacts_->empty(), runtime::ConfigureError,
                        "contacts: empty; give 'pin:side:wrap_deg ...' or 'random'");
    random_ = *contacts_ == "random";
    std::vector<rx::ExpectedContact> task;
    if (!random_) {
      PLIANT_THROW_UNLESS(rx::parse_task(*contacts_, &task, &why), runtime::ConfigureError, "contacts: {}", why);
    }
    executor_ = std::make_unique<rx::RoutingExecutor>(o, std::move(task));
    seen_plan_ = seen_view_ = seen_state_ = 0;
    log().info("task {}, max {} re-plans per contact, wrap tolerance {} deg, limits {} m/s {} rad/s",
               random_ ? fmt::format("random (seed {})", *task_seed_) : *contacts_, o.max_replans, *wrap_tol_,
               o.follower.max_linear_speed, o.follower.max_angular_speed);
  }

  void on_deactivate() override { send_command({}); }

  void on_finalize() override {
    if (!executor_) return;
    const auto& s = executor_->status();
    log().info("finalized: {} ({}), {}/{} contacts, {} re-plans, {} held frames, {} stalls", rx::to_string(s.phase),
               s.reason, s.contacts_made, s.contacts, s.replans, s.held_frames, executor_->stalls());
  }

  void tick() {
    forward_new_samples();
    const auto before = executor_->phase();
    const rx::TickOutput out = executor_->tick(now_ns(), stop_engaged());
    send_command(out.m);
    if (out.f_closed != last_f_closed_ || !jaw_sent_) send_jaw(out.f_closed);
    if (out.replan) {
      planning::ReplanRequest r;
      r.header(make_header("bench"));
      r.contact(out.replan->contact);
      r.attempt(out.replan->attempt);
      r.reason(out.replan->reason);
      replan_->write(r);
      log().warn("re-plan requested: contact {}, attempt {}: {}", r.contact(), r.attempt(), r.reason());
    }
    if (out.status_changed) {
      const auto& s = executor_->status();
      if (s.phase != before) {
        if (s.phase == rx::Phase::kFailed) log().warn("FAILED: {}", s.reason);
        else log().info("{}: {}", rx::to_string(s.phase), s.reason);
      }
      publish_status();
    }
  }

  void forward_new_samples() {
    if (view_->received() != seen_view_) {
      seen_view_ = view_->received();
      const auto& m = view_->latest();
      if (random_ && !executor_->has_task() && m.quality() == sensing::ROUTING_VIEW_OK) {
        std::vector<rx::ExpectedContact> task;
        std::string why;
        if (rx::random_task(static_cast<std::uint32_t>(*task_seed_), static_cast<int>(m.pins().size()), &task, &why)) {
          executor_->set_task(task);
          log().info("random task (seed {}, {} pins): {}", *task_seed_, m.pins().size(), rx::format_task(task));
        } else {
          log().warn("random task (seed {}, {} pins): {}", *task_seed_, m.pins().size(), why);
        }
      }
      executor_->observe_view(view_from_msg(m), view_->latest_arrival_ns());
    }
    if (plan_->received() != seen_plan_) {
      seen_plan_ = plan_->received();
      executor_->observe_plan(plan_from_msg(plan_->latest()), now_ns());
    }
    if (state_->received() != seen_state_) {
      seen_state_ = state_->received();
      const auto& r = state_->latest().right_pose();
      executor_->observe_pose({r.x(), r.y(), r.theta()}, state_->latest_arrival_ns());
    }
  }

  void send_command(const rx::Velocity2& m) {
    DualGripperCommand cmd;
    cmd.header(make_header("bench"));
    Planar left, right;  // F: zero
    right.x(m.vx);
    right.y(m.vy);
    right.theta(m.w);
    cmd.left(left);
    cmd.right(right);
    command_->write(cmd);
  }

  void send_jaw(bool f_closed) {
    if (!jaw_->is_open()) return;
    JawCommand j;
    j.header(make_header("bench"));
    j.f_closed(f_closed);
    jaw_->write(j);
    last_f_closed_ = f_closed;
    jaw_sent_ = true;
  }

  void publish_status() {
    if (!status_->is_open() || !executor_) return;
    const auto& s = executor_->status();
    RoutingStatus st;
    st.header(make_header("bench"));
    st.phase(to_idl(s.phase));
    st.reason(s.reason);
    st.contact(s.contact);
    st.contacts_made(s.contacts_made);
    st.contacts(s.contacts);
    st.replans(s.replans);
    st.held_frames(s.held_frames);
    st.planning_ms(s.planning_ms);
    status_->write(st);
  }

  runtime::InputPort<planning::RoutingPlan>* plan_;
  runtime::InputPort<sensing::RoutingView>* view_;
  runtime::InputPort<DualGripperState>* state_;
  runtime::OutputPort<DualGripperCommand>* command_;
  runtime::OutputPort<JawCommand>* jaw_;
  runtime::OutputPort<RoutingStatus>* status_;
  runtime::OutputPort<planning::ReplanRequest>* replan_;
  runtime::Param<std::string> contacts_;
  runtime::Param<std::int64_t> task_seed_, max_replans_;
  runtime::Param<double> wrap_tol_, settle_, max_age_, view_max_age_, stall_time_, replan_timeout_, max_lin_, max_ang_,
      time_constant_, waypoint_tol_, goal_tol_, rate_, status_rate_;

  std::unique_ptr<rx::RoutingExecutor> executor_;
  bool random_ = false;
  bool last_f_closed_ = true, jaw_sent_ = false;
  std::uint64_t seen_plan_ = 0, seen_view_ = 0, seen_state_ = 0;
};

std::unique_ptr<runtime::Component> make_routing_executor() { return std::make_unique<RoutingExecutorComponent>(); }

}  // namespace pliant::actuation
