// The routing executor's core (routing_executor.hpp).
#include "actuation/routing_executor/routing_executor.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

namespace pliant::actuation::routing {

namespace {
double wrap_pi(double a) {
  a = std::remainder(a, 2.0 * M_PI);
  return a <= -M_PI ? a + 2.0 * M_PI : a;
}
bool finite(const Pose2& p) { return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.theta); }
double deg(double rad) { return rad * 180.0 / M_PI; }
const char* side_name(int side) { return side > 0 ? "ccw" : side < 0 ? "cw" : "none"; }
}  // namespace

const char* to_string(PrimitiveKind k) {
  switch (k) {
    case PrimitiveKind::kMove: return "move";
    case PrimitiveKind::kHoldRotate: return "hold+rotate";
    case PrimitiveKind::kReleasePull: return "release+pull";
  }
  return "?";
}

const char* to_string(Phase p) {
  switch (p) {
    case Phase::kWaiting: return "WAITING";
    case Phase::kExecuting: return "EXECUTING";
    case Phase::kVerifying: return "VERIFYING";
    case Phase::kHolding: return "HOLDING";
    case Phase::kDone: return "DONE";
    case Phase::kFailed: return "FAILED";
  }
  return "?";
}

bool FollowerOptions::IsValid(std::string* why) const {
  auto bad = [&](const char* m) {
    if (why) *why = fmt::format("follower options: {}", m);
    return false;
  };
  if (!(max_linear_speed > 0) || !(max_angular_speed > 0)) return bad("need speed limits > 0");
  if (!(time_constant > 0)) return bad("need time_constant > 0");
  if (!(waypoint_tolerance > 0) || !(waypoint_angle_tolerance > 0)) return bad("need waypoint tolerances > 0");
  if (!(goal_tolerance > 0) || !(goal_angle_tolerance > 0)) return bad("need goal tolerances > 0");
  if (goal_tolerance > waypoint_tolerance) return bad("need goal_tolerance <= waypoint_tolerance");
  return true;
}

bool ExecutorOptions::IsValid(std::string* why) const {
  if (!follower.IsValid(why)) return false;
  auto bad = [&](const char* m) {
    if (why) *why = fmt::format("executor options: {}", m);
    return false;
  };
  if (max_replans < 0) return bad("need max_replans >= 0");
  if (!(wrap_tolerance > 0) || wrap_tolerance > M_PI) return bad("need 0 < wrap_tolerance <= pi");
  if (!(settle >= 0)) return bad("need settle >= 0");
  if (!(max_age > 0) || !(view_max_age > 0)) return bad("need max_age, view_max_age > 0");
  if (!(stall_time > 0) || !(stall_distance > 0)) return bad("need stall_time, stall_distance > 0");
  if (!(replan_timeout > 0)) return bad("need replan_timeout > 0");
  return true;
}

Velocity2 pose_velocity(const Pose2& from, const Pose2& to, double t_min, const FollowerOptions& o) {
  const double ex = to.x - from.x, ey = to.y - from.y, et = wrap_pi(to.theta - from.theta);
  const double t = std::max({t_min, std::abs(ex) / o.max_linear_speed, std::abs(ey) / o.max_linear_speed,
                             std::abs(et) / o.max_angular_speed});
  if (!(t > 0) || !std::isfinite(t)) return {};
  return {ex / t, ey / t, et / t};
}

void PathFollower::reset(std::vector<Pose2> path) {
  path_ = std::move(path);
  next_ = 0;
}

Velocity2 PathFollower::step(const Pose2& m) {
  while (next_ < path_.size()) {
    const Pose2& w = path_[next_];
    const bool last = next_ + 1 == path_.size();
    const double d = std::hypot(w.x - m.x, w.y - m.y), a = std::abs(wrap_pi(w.theta - m.theta));
    const double tol = last ? o_.goal_tolerance : o_.waypoint_tolerance;
    const double atol = last ? o_.goal_angle_tolerance : o_.waypoint_angle_tolerance;
    if (d <= tol && a <= atol) {
      ++next_;
      continue;
    }
    return pose_velocity(m, w, last ? o_.time_constant : 0.0, o_);
  }
  return {};
}

RoutingExecutor::RoutingExecutor(ExecutorOptions o, std::vector<ExpectedContact> task)
    : o_(o), follower_(o.follower) {
  std::string why;
  if (!o_.IsValid(&why)) throw std::invalid_argument(why);
  set_task(std::move(task));
  status_.reason = "waiting for a plan";
}

void RoutingExecutor::set_task(std::vector<ExpectedContact> task) {
  task_ = std::move(task);
  replans_per_contact_.assign(task_.size(), 0);
  status_.contacts = static_cast<std::uint32_t>(task_.size());
  changed_ = true;
}

void RoutingExecutor::set_phase(Phase p, std::string reason) {
  if (status_.phase == p && status_.reason == reason) return;
  status_.phase = p;
  status_.reason = std::move(reason);
  changed_ = true;
}

void RoutingExecutor::fail(std::string reason) {
  active_ = Phase::kFailed;
  awaiting_replan_ = false;
  set_phase(Phase::kFailed, std::move(reason));
}

void RoutingExecutor::observe_plan(const Plan& plan, std::int64_t now_ns) {
  (void)now_ns;
  if (status_.phase == Phase::kDone || status_.phase == Phase::kFailed) return;
  if (plan_ && plan.revision <= plan_->revision) return;  // the latched sample again, or an old one
  plan_ = plan;
  plan_pending_ = true;
  awaiting_replan_ = false;
  status_.planning_ms += plan.planning_ms;
  status_.revision = plan.revision;
  changed_ = true;
}

void RoutingExecutor::observe_view(const ViewObservation& view, std::int64_t arrival_ns) {
  view_ = view;
  view_arrival_ns_ = arrival_ns;
  // A bad frame counts when it holds a run: a plan was taken and the run has not ended.
  const bool running = plan_ && status_.phase != Phase::kDone && status_.phase != Phase::kFailed;
  if (!view.ok && running) {
    ++status_.held_frames;
    changed_ = true;
  }
}

void RoutingExecutor::observe_pose(const Pose2& m, std::int64_t arrival_ns) {
  if (!finite(m)) return;
  pose_ = m;
  pose_arrival_ns_ = arrival_ns;
}

bool RoutingExecutor::last_of_contact(std::size_t i) const {
  const auto& p = plan_->primitives;
  return i + 1 >= p.size() || p[i + 1].contact != p[i].contact;
}

void RoutingExecutor::start_primitive(std::int64_t now_ns) {
  const Primitive& p = plan_->primitives[prim_];
  follower_.reset(p.path);
  f_closed_ = p.f_closed;
  status_.contact = p.contact;
  if (pose_) progress_pose_ = *pose_;
  progress_ns_ = now_ns;
  changed_ = true;
}

void RoutingExecutor::start_plan(std::int64_t now_ns) {
  const Plan& p = *plan_;
  if (!p.ok) {
    fail(p.refusal.empty() ? fmt::format("plan revision {} refused by the planner", p.revision) : p.refusal);
    return;
  }
  if (p.primitives.empty()) {
    fail(fmt::format("plan revision {} has no primitives", p.revision));
    return;
  }
  for (std::size_t i = 0; i < p.primitives.size(); ++i) {
    const auto& q = p.primitives[i];
    if (q.contact >= task_.size()) {
      fail(fmt::format("plan revision {}: primitive {} names contact {}, the task has {}", p.revision, i, q.contact,
                       task_.size()));
      return;
    }
    if (q.path.empty() || !std::all_of(q.path.begin(), q.path.end(), finite)) {
      fail(fmt::format("plan revision {}: primitive {} has an empty or non-finite path", p.revision, i));
      return;
    }
    if (i > 0 && q.contact < p.primitives[i - 1].contact) {
      fail(fmt::format("plan revision {}: primitive {} goes back to contact {}", p.revision, i, q.contact));
      return;
    }
  }
  prim_ = 0;
  active_ = Phase::kExecuting;
  start_primitive(now_ns);
  set_phase(Phase::kExecuting, fmt::format("plan revision {}: {} primitives from contact {}", p.revision,
                                           p.primitives.size(), p.primitives.front().contact));
}

void RoutingExecutor::end_of_contact(std::int64_t now_ns, const std::string& why) {
  active_ = Phase::kVerifying;
  verify_after_ns_ = now_ns + static_cast<std::int64_t>(o_.settle * 1e9);
  stall_note_ = why;
  set_phase(Phase::kVerifying,
            why.empty() ? fmt::format("contact {}: primitives done, verifying", status_.contact) : why);
}

std::string RoutingExecutor::check_contact(std::uint32_t contact, const ViewObservation& v) const {
  const ExpectedContact& e = task_[contact];
  const std::uint32_t n = e.pin + 1;  // messages name the pin by the task's (1-based) number
  const auto it = std::find_if(v.contacts.begin(), v.contacts.end(),
                               [&](const ContactSighting& s) { return s.pin == e.pin; });
  if (it == v.contacts.end()) return fmt::format("pin {} not in the view", n);
  if (!it->touching) return fmt::format("the cable does not touch pin {}", n);
  if (it->side != e.side)
    return fmt::format("the cable passes pin {} on the wrong side ({}, expected {})", n, side_name(it->side),
                       side_name(e.side));
  if (std::abs(it->wrap - e.wrap) > o_.wrap_tolerance)
    return fmt::format("wrap around pin {} is {:.1f} deg, expected {:.1f} +- {:.1f} deg", n, deg(it->wrap),
                       deg(e.wrap), deg(o_.wrap_tolerance));
  return "";
}

TickOutput RoutingExecutor::tick(std::int64_t now_ns, bool stop_engaged) {
  TickOutput out;
  auto finish = [&]() -> TickOutput& {
    out.f_closed = f_closed_;
    if (replan_out_) {
      out.replan = replan_out_;
      replan_out_.reset();
    }
    out.status_changed = changed_;
    changed_ = false;
    return out;
  };
  if (status_.phase == Phase::kDone || status_.phase == Phase::kFailed) return finish();

  if (plan_pending_) {
    if (!plan_->ok) {
      plan_pending_ = false;
      start_plan(now_ns);  // fails with the planner's reason
      return finish();
    }
    if (has_task()) {
      plan_pending_ = false;
      start_plan(now_ns);
      if (status_.phase == Phase::kFailed) return finish();
    }
  }
  if (awaiting_replan_ && now_ns - replan_sent_ns_ > static_cast<std::int64_t>(o_.replan_timeout * 1e9)) {
    fail(fmt::format("no re-plan of contact {} within {} s", status_.contact, o_.replan_timeout));
    return finish();
  }
  if (!plan_ || active_ == Phase::kWaiting) {
    if (plan_pending_) set_phase(Phase::kWaiting, "waiting for the task (the first good view)");
    else if (!awaiting_replan_) set_phase(Phase::kWaiting, "waiting for a plan");
    return finish();
  }

  std::string hold;
  if (stop_engaged) hold = "stop engaged";
  else if (!pose_ || now_ns - pose_arrival_ns_ > static_cast<std::int64_t>(o_.max_age * 1e9))
    hold = fmt::format("gripper state missing or stale (> {} s)", o_.max_age);
  else if (!view_ || now_ns - view_arrival_ns_ > static_cast<std::int64_t>(o_.view_max_age * 1e9))
    hold = fmt::format("view missing or stale (> {} s)", o_.view_max_age);
  else if (!view_->ok)
    hold = "view: " + view_->reason;
  if (!hold.empty()) {
    set_phase(Phase::kHolding, hold);
    progress_ns_ = now_ns;  // holding is not stalling
    if (pose_) progress_pose_ = *pose_;
    return finish();
  }
  if (status_.phase == Phase::kHolding)
    set_phase(active_, fmt::format("resumed: contact {}, primitive {}", status_.contact, prim_));

  if (active_ == Phase::kExecuting) {
    const Velocity2 v = follower_.step(*pose_);
    if (follower_.done()) {
      if (last_of_contact(prim_)) {
        end_of_contact(now_ns, "");
      } else {
        ++prim_;
        start_primitive(now_ns);
        out.m = follower_.step(*pose_);
      }
      return finish();
    }
    const double moved = std::hypot(pose_->x - progress_pose_.x, pose_->y - progress_pose_.y);
    const double turned = std::abs(wrap_pi(pose_->theta - progress_pose_.theta));
    if (moved > o_.stall_distance || turned > 10.0 * o_.stall_distance) {
      progress_pose_ = *pose_;
      progress_ns_ = now_ns;
    } else if (now_ns - progress_ns_ > static_cast<std::int64_t>(o_.stall_time * 1e9)) {
      ++stalls_;
      const std::size_t stalled = prim_;
      while (!last_of_contact(prim_)) ++prim_;
      end_of_contact(now_ns, fmt::format("contact {}: primitive {} ({}) stalled at waypoint {} of {}", status_.contact,
                                         stalled, to_string(plan_->primitives[stalled].kind),
                                         follower_.next_waypoint(), follower_.size()));
      return finish();
    }
    out.m = v;
    return finish();
  }

  // VERIFYING: zero velocity until a good view taken after the settle.
  if (view_->stamp_ns < verify_after_ns_) return finish();
  const std::uint32_t c = status_.contact;
  std::string why = check_contact(c, *view_);
  if (why.empty()) {
    status_.contacts_made = c + 1;
    changed_ = true;
    if (c + 1 >= task_.size()) {
      active_ = Phase::kDone;
      set_phase(Phase::kDone, fmt::format("every contact made ({})", task_.size()));
    } else if (prim_ + 1 < plan_->primitives.size()) {
      ++prim_;
      active_ = Phase::kExecuting;
      start_primitive(now_ns);
      set_phase(Phase::kExecuting, fmt::format("contact {} made; contact {}", c, status_.contact));
    } else {
      fail(fmt::format("plan revision {} ends after contact {}; the task has {}", plan_->revision, c, task_.size()));
    }
    return finish();
  }
  if (!stall_note_.empty()) why = stall_note_ + ": " + why;
  int& n = replans_per_contact_[c];
  if (n < o_.max_replans) {
    ++n;
    ++status_.replans;
    replan_out_ = ReplanOrder{c, static_cast<std::uint32_t>(n), why};
    awaiting_replan_ = true;
    replan_sent_ns_ = now_ns;
    active_ = Phase::kWaiting;
    set_phase(Phase::kWaiting, fmt::format("contact {} not made ({}): re-plan {} of {}", c, why, n, o_.max_replans));
  } else {
    fail(fmt::format("contact {} (pin {}) not made after {} re-plans: {}", c, task_[c].pin + 1, n, why));
  }
  return finish();
}

}  // namespace pliant::actuation::routing
