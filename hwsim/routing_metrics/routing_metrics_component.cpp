// routing_metrics: scorer of the cable-routing task (reads truth; never a controller). The task
// comes from its own `contacts` / `task_seed` parameters (the same spec as the planner's; for
// "random" the planner library's shared draw over the true pin count). When the executor reports
// DONE or FAILED (or max_duration elapses) it waits settle_time and publishes the TaskResult
// from the latest truth (routing_score.hpp):
//   success              the executor reported DONE and every contact is made in order along
//                        the true cable, on the right side, |true wrap - nominal| <= tolerance
//                        (each contact's wrap judged on the truth when the executor completed
//                        it: a later contact changes it; routing_score.hpp);
//   contacts_made, contacts; per contact k (1-based): wrap_angle_deg_k (true, at the contact's
//   completion), wrap_error_deg_k, final_wrap_deg_k (true, at the end),
//   side_ok_k, acmi_nominal_k (the plan's), acmi_after_k (from the true wrap);
//   max_wrap_error_deg, manipulation_time_s (sim: first EXECUTING to the end), planning_ms (sum
//   over the plan revisions), planning_ms_max (the slowest plan), plans, replans, held_frames,
//   executor_done.
// Optional scene_file (CSV rows for routing_eval's figure): pins, the true cable at the first
// EXECUTING status and at the end, every plan's paths of M.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "hwsim/routing_metrics/routing_score.hpp"
#include "planning/cable_routing/cable_geometry.hpp"
#include "planning/cable_routing/task.hpp"
#include "pliant/idl/routing_traits.hpp"
#include "pliant/idl/system_traits.hpp"
#include "hwsim/routing_metrics/routing_metrics_component.hpp"

namespace pliant::hwsim {

namespace rs = routing;
namespace pr = planning::routing;
using actuation::RoutingStatus;

class RoutingMetrics : public runtime::Component {
 public:
  RoutingMetrics() {
    declare_role(pliant::runtime::Role::kScorer);
    truth_ = &declare_input<sensing::RoutingTruth>("truth", "truth/routing/state",
                                                   "TRUTH: pins, cable, contacts and wraps of the bench");
    status_ = &declare_input<RoutingStatus>("status", "routing/status", "routing executor status");
    plan_ = &declare_input<planning::RoutingPlan>("plan", "routing/plan", "the planner's plans (ACMI, time)", "latched");
    contacts_ = declare_parameter("contacts", "", "task: 'pin:side:wrap_deg ...' or 'random' (task_seed)");
    task_seed_ = declare_parameter("task_seed", 1, "contacts:=random: the task's seed").range(0, 4294967295.0);
    wrap_tol_ = declare_parameter("wrap_tolerance_deg", 15.0, "success: |true wrap - nominal| <= this")
                    .range(0.0, 360.0)
                    .unit("deg");
    max_duration_ = declare_parameter("max_duration", 300.0, "score as failed after this long (deployment clock)")
                        .range(0.1, 1e7)
                        .unit("s");
    settle_time_ = declare_parameter("settle_time", 0.3, "delay between the executor's end and scoring")
                       .range(0.0, 60.0)
                       .unit("s");
    scene_file_ = declare_path_parameter("scene_file", "",
                                         "CSV: pins, true cable before/after, planned paths (routing_eval plot)");
    add_on_sample("status", *status_, [this](const RoutingStatus& s) { on_status(s); });
    add_on_sample("plan", *plan_, [this](const planning::RoutingPlan& p) { on_plan(p); });
    add_on_sample("truth", *truth_, [this](const sensing::RoutingTruth& t) { on_truth(t); });
    add_periodic("evaluate", 20.0, [this] { evaluate(); });
  }

 private:
  void on_configure() override {
    PLIANT_THROW_UNLESS(!contacts_->empty(), runtime::ConfigureError,
                        "contacts: empty; give 'pin:side:wrap_deg ...' or 'random'");
    random_ = *contacts_ == "random";
    std::string why;
    if (!random_) {
      const pr::TaskParseResult r = pr::parse_task(*contacts_);
      PLIANT_THROW_UNLESS(r.ok(), runtime::ConfigureError, "contacts: {}", r.error);
      set_task(r.task);
    }
    if (!scene_file_->empty()) {
      scene_ = std::fopen(scene_file_->c_str(), "w");
      PLIANT_THROW_UNLESS(scene_ != nullptr, runtime::ConfigureError, "cannot write scene_file '{}'", *scene_file_);
    }
  }
  void on_activate() override { activated_at_ = now_s(); }
  void on_finalize() override {
    if (scene_) std::fclose(scene_);
    scene_ = nullptr;
  }

  void set_task(const pr::RoutingTask& t) {
    task_.clear();
    for (const auto& c : t.contacts) task_.push_back({c.pin, c.side, c.wrap});
  }

  void dump_cable(const char* label, const sensing::RoutingTruth& t) {
    if (!scene_) return;
    std::fprintf(scene_, "%s,%.4f", label, static_cast<double>(t.header().stamp_ns()) * 1e-9);
    for (const auto& p : t.cable()) std::fprintf(scene_, ",%.5f,%.5f", p.x(), p.y());
    std::fprintf(scene_, "\n");
    std::fflush(scene_);
  }

  void on_truth(const sensing::RoutingTruth& t) {
    if (random_ && task_.empty()) {
      try {
        const pr::RoutingTask drawn =
            pr::draw_random_task(static_cast<std::uint64_t>(*task_seed_), static_cast<int>(t.pin_centers().size()));
        set_task(drawn);
        log().info("random task (seed {}): {}", *task_seed_, pr::format_task(drawn));
      } catch (const std::invalid_argument& e) {
        if (!draw_failed_) log().warn("random task (seed {}, {} pins): {}", *task_seed_, t.pin_centers().size(), e.what());
        draw_failed_ = true;
      }
    }
    if (scene_ && !pins_dumped_) {
      for (std::size_t i = 0; i < t.pin_centers().size() && i < t.pin_radii().size(); ++i)
        std::fprintf(scene_, "pin,%zu,%.5f,%.5f,%.5f\n", i, t.pin_centers()[i].x(), t.pin_centers()[i].y(),
                     t.pin_radii()[i]);
      dump_cable("cable_start", t);  // replaced by the one at the first EXECUTING status, if any
      pins_dumped_ = true;
    }
    if (start_time_ >= 0 && !start_dumped_) {
      dump_cable("cable_before", t);
      start_dumped_ = true;
    }
    truth_latest_ = t;
    have_truth_ = true;
  }

  void on_plan(const planning::RoutingPlan& p) {
    if (plans_.count(p.revision())) return;  // the latched sample again
    plans_[p.revision()] = p.planning_ms();
    if (acmi_nominal_.empty()) acmi_nominal_ = p.acmi_nominal();
    if (scene_)
      for (std::size_t i = 0; i < p.primitives().size(); ++i) {
        const auto& q = p.primitives()[i];
        std::fprintf(scene_, "path,%u,%zu,%d,%u", p.revision(), i, static_cast<int>(q.kind()), q.contact());
        for (const auto& w : q.path()) std::fprintf(scene_, ",%.5f,%.5f,%.4f", w.x(), w.y(), w.theta());
        std::fprintf(scene_, "\n");
      }
  }

  static std::vector<rs::TruthContact> contacts_of(const sensing::RoutingTruth& t) {
    std::vector<rs::TruthContact> out;
    for (const auto& c : t.contacts())
      out.push_back({c.touching(), static_cast<int>(c.side()), c.wrap_angle(), c.arc_start()});
    return out;
  }

  void on_status(const RoutingStatus& s) {
    if (start_time_ < 0 && s.phase() == actuation::ROUTING_EXECUTING) start_time_ = now_s();
    // A contact completed (verified by the executor): its wrap is judged on this truth.
    if (have_truth_)
      for (std::uint32_t k = 0; k < s.contacts_made() && k < 64; ++k) {
        if (at_completion_.size() <= k) at_completion_.resize(k + 1);
        if (at_completion_[k].empty()) at_completion_[k] = contacts_of(truth_latest_);
      }
    last_status_ = s;
    have_status_ = true;
    if (!done_pending_ && (s.phase() == actuation::ROUTING_DONE || s.phase() == actuation::ROUTING_FAILED)) {
      done_pending_ = true;
      executor_done_ = s.phase() == actuation::ROUTING_DONE;
      end_time_ = now_s();
      end_reason_ = fmt::format("executor {}: {}", executor_done_ ? "DONE" : "FAILED", s.reason());
      log().info("{}", end_reason_);
    }
  }

  void evaluate() {
    if (finished_) return;
    const double now = now_s();
    if (!done_pending_ && now - activated_at_ >= *max_duration_) {
      done_pending_ = true;
      executor_done_ = false;
      end_time_ = now;
      end_reason_ = fmt::format("max_duration ({} s) elapsed, executor phase {}, {}", *max_duration_,
                                have_status_ ? static_cast<int>(last_status_.phase()) : -1,
                                have_status_ ? last_status_.reason() : "no status");
    }
    if (!done_pending_ || now < end_time_ + *settle_time_) return;
    finished_ = true;
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const double start = start_time_ >= 0 ? start_time_ : end_time_;
    std::vector<rs::Point> centers;
    std::vector<rs::TruthContact> truth;
    if (have_truth_) {
      for (const auto& c : truth_latest_.pin_centers()) centers.push_back({c.x(), c.y()});
      truth = contacts_of(truth_latest_);
      dump_cable("cable_after", truth_latest_);
    }
    const double tol = *wrap_tol_ * M_PI / 180.0;
    const rs::Score sc = rs::score(task_, centers, at_completion_, truth, tol, /*pin_base=*/1);
    std::vector<runtime::Figure> f;
    f.push_back({"contacts_made", static_cast<double>(sc.contacts_made), "1"});
    f.push_back({"contacts", static_cast<double>(task_.size()), "1"});
    for (std::size_t k = 0; k < sc.contacts.size(); ++k) {
      const auto& c = sc.contacts[k];
      const std::string n = std::to_string(k + 1);
      f.push_back({"wrap_angle_deg_" + n, c.wrap * 180.0 / M_PI, "deg"});
      f.push_back({"wrap_error_deg_" + n, c.wrap_error * 180.0 / M_PI, "deg"});
      f.push_back({"final_wrap_deg_" + n, c.final_wrap * 180.0 / M_PI, "deg"});
      f.push_back({"side_ok_" + n, c.side_ok ? 1.0 : 0.0, "1"});
      f.push_back({"acmi_nominal_" + n, k < acmi_nominal_.size() ? acmi_nominal_[k] : nan, "rad"});
      f.push_back({"acmi_after_" + n, planning::routing::acmi(c.touching, c.wrap), "rad"});
    }
    double planning_ms = 0.0, planning_max = 0.0;
    for (const auto& [rev, ms] : plans_) {
      planning_ms += ms;
      planning_max = std::max(planning_max, ms);
    }
    f.push_back({"max_wrap_error_deg", task_.empty() ? nan : sc.max_abs_wrap_error * 180.0 / M_PI, "deg"});
    f.push_back({"manipulation_time_s", end_time_ - start, "s"});
    f.push_back({"planning_ms", planning_ms, "ms"});
    f.push_back({"planning_ms_max", planning_max, "ms"});
    f.push_back({"plans", static_cast<double>(plans_.size()), "1"});
    f.push_back({"replans", have_status_ ? static_cast<double>(last_status_.replans()) : 0.0, "1"});
    f.push_back({"held_frames", have_status_ ? static_cast<double>(last_status_.held_frames()) : 0.0, "1"});
    f.push_back({"executor_done", executor_done_ ? 1.0 : 0.0, "1"});
    const bool success = executor_done_ && have_truth_ && sc.all_made;
    std::string msg = fmt::format("{}; truth: {}/{} contacts made ({}); {:.1f} s", end_reason_, sc.contacts_made,
                                  task_.size(), sc.summary, end_time_ - start);
    if (!have_truth_) msg += "; no truth received";
    if (task_.empty()) msg += "; no task (random draw failed?)";
    log().info("{}", msg);
    on_finalize();
    publish_result(success, f, msg);
  }

  runtime::InputPort<sensing::RoutingTruth>* truth_;
  runtime::InputPort<RoutingStatus>* status_;
  runtime::InputPort<planning::RoutingPlan>* plan_;
  runtime::Param<std::string> contacts_, scene_file_;
  runtime::Param<std::int64_t> task_seed_;
  runtime::Param<double> wrap_tol_, max_duration_, settle_time_;

  std::vector<rs::TaskContact> task_;
  bool random_ = false, draw_failed_ = false;
  std::FILE* scene_ = nullptr;
  bool pins_dumped_ = false, start_dumped_ = false;
  sensing::RoutingTruth truth_latest_;
  bool have_truth_ = false;
  RoutingStatus last_status_;
  bool have_status_ = false;
  std::vector<std::vector<rs::TruthContact>> at_completion_;  ///< per task contact, when completed
  std::map<std::uint32_t, double> plans_;
  std::vector<double> acmi_nominal_;
  double activated_at_ = 0.0, start_time_ = -1.0, end_time_ = 0.0;
  bool done_pending_ = false, executor_done_ = false, finished_ = false;
  std::string end_reason_;
};

std::unique_ptr<runtime::Component> make_routing_metrics() { return std::make_unique<RoutingMetrics>(); }

}  // namespace pliant::hwsim
