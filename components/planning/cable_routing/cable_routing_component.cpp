// cable_routing: plans the routing of the cable around the task's pins (seed 001 ch. 6,
// Fig. 6.8) once a usable RoutingView (quality OK) and a gripper state have arrived, and
// publishes the RoutingPlan latched (revision 0). On a ReplanRequest it plans again from the
// next usable view (revision + 1) starting at the requested contact, or at an earlier one if
// the view's cable is no longer in the homotopy class of the contacts before it; no usable
// view within view_wait: a ROUTING_PLAN_NO_VIEW plan. An infeasible task is published as
// ROUTING_PLAN_INFEASIBLE with the reason (before any motion: the executor does not move).
// Planning runs on the component's executor thread (at most contacts x planning_time_budget).
// Library: routing_planner.hpp; wiring and the primitives' contract: README.md.
#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>

#include <fmt/format.h>

#include "planning/cable_routing/routing_planner.hpp"

#include "planning/cable_routing/cable_routing_component.hpp"
#include "pliant/idl/dlo_traits.hpp"
#include "pliant/idl/routing_traits.hpp"
#include "pliant/runtime/errors.hpp"

namespace pliant::planning::routing {
namespace {

constexpr double kDeg = M_PI / 180.0;

class CableRoutingComponent : public runtime::Component {
 public:
  CableRoutingComponent() {
    const PlannerOptions d;
    view_ = &declare_input<sensing::RoutingView>("view", "routing/view", "pins, cable and contacts seen by the fixture localizer");
    state_ = &declare_input<actuation::DualGripperState>("gripper_state", "dlo/gripper_state", "gripper poses (F left, M right)");
    replan_ = &declare_input<ReplanRequest>("replan", "routing/replan", "a contact was not made: plan again from the current view");
    plan_ = &declare_output<RoutingPlan>("plan", "routing/plan", "the primitives per contact", "latched");
    contacts_ = declare_parameter("contacts", "1:ccw:90",
                                  "task: 'pin:side:wrap_deg ...' in contact order (pins 1-based by increasing x), or 'random'");
    task_seed_ = declare_parameter("task_seed", 1, "seed of draw_random_task when contacts = random").min(0);
    length_ = declare_parameter("cable_length_estimate", d.cable_length_estimate, "the whole cable's length (user's estimate)")
                  .range(0.05, 5.0)
                  .unit("m");
    budget_ = declare_parameter("planning_time_budget", d.time_budget, "OMPL time per contact (solve + simplify)")
                  .range(0.01, 60.0)
                  .unit("s");
    footprint_ = declare_parameter("gripper_footprint", std::vector<double>{d.gripper.length, d.gripper.width, d.gripper.back},
                                   "gripper box: length along theta, width, cable held inside (the bench's gripper_box)")
                     .range(0.0, 1.0)
                     .unit("m");
    clearance_ = declare_parameter("clearance", d.clearance, "gripper footprint to pins and to the other gripper").range(0.0, 0.2).unit("m");
    workspace_ = declare_parameter("workspace", std::vector<double>{d.workspace_x, d.workspace_y},
                                   "M's workspace half extents |x|, |y| (the bench's)")
                     .range(0.01, 5.0)
                     .unit("m");
    cable_radius_ = declare_parameter("cable_radius", d.cable_radius, "half the cable's diameter (its specification)").range(0.0, 0.05).unit("m");
    f_reserve_ = declare_parameter("f_reserve", d.f_reserve, "cable that stays behind F when it slides").range(0.0, 1.0).unit("m");
    pull_ = declare_parameter("pull_distance", d.pull_distance, "shortest tensioning pull").range(0.001, 0.5).unit("m");
    approach_ = declare_parameter("approach_angle", d.approach_angle / kDeg, "sweep of the reach rotation").range(1.0, 80.0).unit("deg");
    slack_ = declare_parameter("slack", d.slack, "rotations keep the taut cable this much shorter than the active length")
                 .range(0.0, 0.1)
                 .unit("m");
    path_step_ = declare_parameter("path_step", d.path_step, "spacing of the planned poses").range(1e-4, 0.1).unit("m");
    view_wait_ = declare_parameter("view_wait", 2.0, "a replan waits this long for a usable view, then ROUTING_PLAN_NO_VIEW")
                     .range(0.0, 600.0)
                     .unit("s");
    rate_ = declare_parameter("rate", 10.0, "how often pending work is checked").range(0.1, 1000.0).unit("Hz");
    add_on_sample("view", *view_, [this](const sensing::RoutingView& v) { on_view(v); });
    add_on_sample("replan", *replan_, [this](const ReplanRequest& r) { on_replan(r); });
    add_periodic("plan", rate_, [this] { tick(); });
  }

 private:
  void on_configure() override {
    o_ = PlannerOptions{};
    o_.cable_length_estimate = *length_;
    o_.time_budget = *budget_;
    o_.gripper = {(*footprint_)[0], (*footprint_)[1], (*footprint_)[2]};
    o_.clearance = *clearance_;
    o_.workspace_x = (*workspace_)[0];
    o_.workspace_y = (*workspace_)[1];
    o_.cable_radius = *cable_radius_;
    o_.f_reserve = *f_reserve_;
    o_.pull_distance = *pull_;
    o_.approach_angle = *approach_ * kDeg;
    o_.slack = *slack_;
    o_.path_step = *path_step_;
    std::string why;
    PLIANT_THROW_UNLESS(o_.IsValid(&why), runtime::ConfigureError, "planner options: {}", why);
    random_ = *contacts_ == "random";
    if (!random_) {
      const auto p = parse_task(*contacts_);
      PLIANT_THROW_UNLESS(p.ok(), runtime::ConfigureError, "contacts '{}': {}", *contacts_, p.error);
    }
    log().info("task '{}' (seed {}), cable {:.3f} m, OMPL budget {:.2f} s per contact", *contacts_, *task_seed_,
               o_.cable_length_estimate, o_.time_budget);
  }

  void on_view(const sensing::RoutingView& v) {
    if (v.quality() != sensing::ROUTING_VIEW_OK) {
      if (runtime::worth_logging(++bad_views_))
        log().warn("view {} not usable ({} so far): {}", v.source_seq(), bad_views_, v.reason());
      return;
    }
    good_ = v;
    good_at_ = now_s();
  }

  void on_replan(const ReplanRequest& r) {
    log().info("replan requested for contact {} (attempt {}): {}", r.contact() + 1, r.attempt(), r.reason());
    pending_ = r;
    pending_at_ = now_s();
  }

  void tick() {
    if (!state_->has_sample()) return;
    if (!planned_) {
      if (good_) {
        plan(0, 0);
        planned_ = true;
      }
      return;
    }
    if (!pending_) return;
    if (good_ && *good_at_ >= pending_at_) {
      const int first = static_cast<int>(pending_->contact());
      pending_.reset();
      plan(revision_ + 1, first);
    } else if (now_s() - pending_at_ > *view_wait_) {
      pending_.reset();
      RoutingPlan p;
      p.header(make_header("bench"));
      p.revision(++revision_);
      p.status(ROUTING_PLAN_NO_VIEW);
      p.reason(fmt::format("no usable routing view within {:.1f} s of the replan request", *view_wait_));
      log().warn("plan revision {}: {}", revision_, p.reason());
      plan_->write(p);
    }
  }

  static Pose2 pose(const actuation::Planar& p) { return {p.x(), p.y(), p.theta()}; }

  void plan(std::uint32_t revision, int first) {
    const sensing::RoutingView& v = *good_;
    const auto& gs = state_->latest();
    Scene scene;
    std::vector<std::pair<Vec2, double>> pins;
    for (const auto& p : v.pins()) pins.push_back({Vec2(p.center().x(), p.center().y()), p.radius()});
    std::stable_sort(pins.begin(), pins.end(), [](const auto& a, const auto& b) {
      return a.first.x() != b.first.x() ? a.first.x() < b.first.x() : a.first.y() < b.first.y();
    });
    for (const auto& p : pins) scene.pins.push_back({p.first, p.second});
    scene.f = pose(gs.left_pose());
    scene.m = pose(gs.right_pose());
    std::vector<Vec2> cable;
    for (const auto& q : v.cable()) cable.emplace_back(q.x(), q.y());
    // The active length: the seen centreline plus the gaps to the clamp points (under the jaws).
    double length = o_.cable_length_estimate - o_.f_reserve;
    if (cable.size() >= 2) {
      length = (cable.front() - scene.f.p()).norm() + (cable.back() - scene.m.p()).norm();
      for (std::size_t i = 1; i < cable.size(); ++i) length += (cable[i] - cable[i - 1]).norm();
      length = std::min(length, o_.max_active_length());
    }
    scene.active_length = length;
    RoutingPlan out;
    out.header(make_header("bench"));
    out.revision(revision);
    out.first_contact(first);
    revision_ = revision;
    RoutingTask task;
    if (random_) {
      if (scene.pins.empty()) return publish_refusal(out, ROUTING_PLAN_INFEASIBLE, "contacts = random, but the view shows no pin");
      try {
        task = draw_random_task(static_cast<std::uint64_t>(*task_seed_), static_cast<int>(scene.pins.size()));
      } catch (const std::invalid_argument& e) {
        return publish_refusal(out, ROUTING_PLAN_INFEASIBLE, fmt::format("contacts = random: {}", e.what()));
      }
    } else {
      const auto p = parse_task(*contacts_, static_cast<int>(scene.pins.size()));
      if (!p.ok()) return publish_refusal(out, ROUTING_PLAN_INFEASIBLE, p.error);
      task = p.task;
    }
    if (first < 0 || first >= static_cast<int>(task.contacts.size()))
      return publish_refusal(out, ROUTING_PLAN_INFEASIBLE,
                             fmt::format("replan of contact {}: the task has {} contacts", first + 1, task.contacts.size()));
    // A replan starts at the requested contact, or earlier if the view shows an earlier one lost.
    if (first > 0 && cable.size() >= 2) {
      const auto inflated = o_.inflate(scene.pins);
      while (first > 0) {
        std::vector<Wrap> made;
        for (int i = 0; i < first; ++i) made.push_back({task.contacts[i].pin - 1, task.contacts[i].side});
        const auto h = check_homotopy(cable, inflated, made, 0.0, o_.max_wrap);
        if (h.same_class) break;
        log().warn("replan: the cable is not around contacts 1..{} as planned ({}): starting at contact {}", first, h.why, first);
        --first;
      }
      out.first_contact(first);
    }
    const RoutingPlanResult r = plan_routing(scene, task, first, o_);
    out.status(r.status == PlanStatus::kOk ? ROUTING_PLAN_OK
               : r.status == PlanStatus::kTimeout ? ROUTING_PLAN_TIMEOUT
                                                  : ROUTING_PLAN_INFEASIBLE);
    out.reason(r.reason);
    out.acmi_nominal(r.acmi_nominal);
    out.planning_ms(r.planning_ms);
    for (const auto& p : r.primitives) {
      RoutingPrimitive q;
      q.kind(p.kind == PrimitiveKind::kMove ? ROUTING_MOVE : p.kind == PrimitiveKind::kHoldRotate ? ROUTING_HOLD_ROTATE : ROUTING_RELEASE_PULL);
      q.contact(p.contact);
      q.f_closed(p.f_closed);
      for (const auto& s : p.path) {
        PlanarPose pp;
        pp.x(s.x);
        pp.y(s.y);
        pp.theta(s.theta);
        q.path().push_back(pp);
      }
      out.primitives().push_back(std::move(q));
    }
    if (r.status == PlanStatus::kOk) {
      std::string per;
      for (double ms : r.planning_ms_contact) per += fmt::format("{}{:.0f}", per.empty() ? "" : " ", ms);
      log().info("plan revision {}: task '{}' from contact {}: {} primitives, OMPL {:.0f} ms (per contact: {}), active length {:.3f} m",
                 revision, format_task(task), first + 1, r.primitives.size(), r.planning_ms, per, scene.active_length);
    } else {
      log().warn("plan revision {} refused ({}): {}", revision, to_string(r.status), r.reason);
    }
    plan_->write(out);
  }

  void publish_refusal(RoutingPlan& out, RoutingPlanStatus status, const std::string& reason) {
    out.status(status);
    out.reason(reason);
    log().warn("plan revision {} refused: {}", out.revision(), reason);
    plan_->write(out);
  }

  runtime::InputPort<sensing::RoutingView>* view_;
  runtime::InputPort<actuation::DualGripperState>* state_;
  runtime::InputPort<ReplanRequest>* replan_;
  runtime::OutputPort<RoutingPlan>* plan_;
  runtime::Param<std::string> contacts_;
  runtime::Param<std::int64_t> task_seed_;
  runtime::Param<double> length_, budget_, clearance_, cable_radius_, f_reserve_, pull_, approach_, slack_, path_step_, view_wait_,
      rate_;
  runtime::Param<std::vector<double>> footprint_, workspace_;
  PlannerOptions o_;
  bool random_ = false;
  bool planned_ = false;
  std::uint32_t revision_ = 0;
  std::optional<sensing::RoutingView> good_;
  std::optional<double> good_at_;
  std::optional<ReplanRequest> pending_;
  double pending_at_ = 0.0;
  std::uint64_t bad_views_ = 0;
};

}  // namespace

std::unique_ptr<runtime::Component> make_cable_routing() { return std::make_unique<CableRoutingComponent>(); }

}  // namespace pliant::planning::routing
