#pragma once
// The mechanics a component's executor needs, shared by the runner (runner.cpp) and the test
// harness (testing.cpp) so that a unit test meets exactly the behaviour of production:
// parameter text applied and checked at configure, periodic activities scheduled and run on
// the clock, a dynamic parameter set at run time. Internal to the runtime (not installed).
//
// Each function works on the component's parameter slots and activities (the callers are the
// Component's friends) and reports a user error the way the caller's requester sees it:
// apply_parameters throws ConfigureError; set_dynamic_parameter returns the refusal text;
// run_due_timers returns the message of a throwing activity. None takes a lock: the caller
// holds the component's lock (runner) or is its only thread (harness).

#include <atomic>
#include <cstdint>
#include <deque>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "pliant/runtime/component.hpp"
#include "system.h"

namespace pliant::runtime::detail {

/// Where Component::publish_result and Component::request_shutdown go: the runner publishes
/// on pliant/task_result and ends the process; the test harness records them.
class ComponentHost {
 public:
  virtual ~ComponentHost() = default;
  virtual void publish_result(bool success, const std::vector<Figure>& figures, const std::string& message) = 0;
  virtual void request_shutdown(const std::string& why) = 0;
};

/// Configure's parameter step: applies `texts` (name, deployment text) in order, each parsed
/// by its ParameterSpec; then validates every value (defaults included) and resolves the rate
/// of every activity paced by a parameter. Throws ConfigureError naming the parameter (an
/// unknown name names `component_type`) or the activity whose rate is not > 0 Hz.
void apply_parameters(std::deque<ParameterSlot>& slots, std::deque<Activity>& activities,
                      const std::vector<std::pair<std::string, std::string>>& texts,
                      const std::string& component_type);

/// Activation: every periodic activity is due one period after `now_ns` (a re-activation after
/// a pause does not run the periods it missed).
void schedule_timers(std::deque<Activity>& activities, std::int64_t now_ns);

/// The activity the executor runs now and since when (steady ns), for another thread to report
/// on (the runner's heartbeat thread: a lockstep follower's busy notes, clock.hpp). Written by
/// the executor only.
struct ActivityWatch {
  std::atomic<const Activity*> running{nullptr};
  std::atomic<std::int64_t> since_steady_ns{0};
};

/// Marks `activity` running on `watch` (may be null) for the scope's lifetime.
class ActivityScope {
 public:
  ActivityScope(ActivityWatch* watch, const Activity* activity) : watch_(watch) {
    if (!watch_ || !activity) {
      watch_ = nullptr;
      return;
    }
    // since first: a reader that sees this activity sees at least its start.
    watch_->since_steady_ns.store(Clock::steady_ns(), std::memory_order_relaxed);
    watch_->running.store(activity, std::memory_order_release);
  }
  ~ActivityScope() {
    if (watch_) watch_->running.store(nullptr, std::memory_order_release);
  }
  ActivityScope(const ActivityScope&) = delete;
  ActivityScope& operator=(const ActivityScope&) = delete;

 private:
  ActivityWatch* watch_;
};

/// Most periods of one activity run in one pass on a sim clock: sim time jumps by whole steps,
/// so every period inside a step runs (rates stay exact), but a process that cannot keep up
/// does not spiral.
constexpr int kMaxPeriodsPerSimStep = 16;

struct TimerPass {
  std::uint64_t overruns = 0;  ///< periods skipped in this pass (summed into the status)
  std::string failure;         ///< "activity 'x' failed: ..." when one threw; the pass stopped there
};

/// Runs every periodic activity that is due on `clock`, in declaration order, while
/// `keep_running()` holds: up to kMaxPeriodsPerSimStep periods per activity on a sim clock, one
/// on a wall clock. An activity still due after that counts one overrun and is rescheduled one
/// period after now; overruns are logged on `log` at most once per 10 s per activity.
/// `watch` (may be null) is told which activity runs.
TimerPass run_due_timers(std::deque<Activity>& activities, const Clock& clock, const Logger& log,
                         const std::function<bool()>& keep_running, ActivityWatch* watch = nullptr);

/// Lockstep grants: runs every periodic activity due up to `until_ns`, in due order, with the
/// sim clock set to each one's own due instant before it runs (stamps and staleness are those
/// of a clock that passed through every instant), then sets the clock to `until_ns`. Same
/// overrun and failure handling as run_due_timers (which runs at each instant).
TimerPass run_timers_through(std::deque<Activity>& activities, Clock& clock, std::int64_t until_ns,
                             const Logger& log, const std::function<bool()>& keep_running,
                             ActivityWatch* watch = nullptr);

/// Free mode on the clock master (clock.hpp): the deployment's time is the published reference
/// (sim_ns at wall_ns, advancing at rate sim s per wall s), but it never runs ahead of the
/// master's own activities. A master that cannot keep up with the rate (a bench whose physics
/// step takes longer than its period) slows the deployment's time instead of skipping its own
/// periods: Gazebo's meaning of a real-time factor, a target that the slowest part of the
/// simulation lowers. Followers are not waited for (they run late, see run_due_timers).
struct FreeMasterPace {
  std::int64_t ref_sim_ns = 0;   ///< the reference: sim ns ...
  std::int64_t ref_wall_ns = 0;  ///< ... at this system-clock instant
  double rate = 1.0;             ///< the target real_time_factor
  /// How far (wall) the master's work may trail the reference before the reference moves.
  std::int64_t max_lag_wall_ns = 50'000'000;
  std::uint64_t rebases = 0;  ///< times the reference moved because the master was late
  // Reporting: one line per kOverrunLogIntervalNs while the master is slow.
  std::int64_t next_log_steady_ns = 0;
  std::int64_t window_sim_ns = -1, window_steady_ns = 0;
};

struct FreeMasterPass {
  TimerPass timers;
  bool rebased = false;  ///< the reference moved: publish it now, the followers are ahead
};

/// One executor pass of a free-mode master at `wall_now_ns` (system clock): if the reference's
/// time is more than max_lag ahead of `clock`, moves the reference to (clock + max_lag at
/// now); then runs every periodic activity due up to the reference's time with the clock set
/// to each one's due instant (run_timers_through: no period is skipped) and sets the clock to
/// that time. Logs the achieved rate while the master is slow, at most once per 10 s.
FreeMasterPass run_free_master_timers(std::deque<Activity>& activities, Clock& clock, FreeMasterPace& pace,
                                      std::int64_t wall_now_ns, const Logger& log,
                                      const std::function<bool()>& keep_running);

/// Wall ns from `wall_now_ns` until the reference of `pace` reaches the earliest due activity
/// (0 if it has; int64 max when there is no periodic activity).
std::int64_t free_master_wait_ns(const std::deque<Activity>& activities, const FreeMasterPace& pace,
                                 std::int64_t wall_now_ns);

/// The earliest due instant of any periodic activity; int64 max when there is none.
std::int64_t next_due_ns(const std::deque<Activity>& activities);

/// A run-time change of parameter `slot` of component `component_name` in `state` to `text`:
/// refused (returned message, nothing changed) if the parameter is not dynamic, the component
/// is unconfigured, finalized or failed, the text does not parse or validate as at configure,
/// it makes an activity's rate <= 0 Hz, or the on_change callback throws (the old value is
/// restored). Otherwise the value is stored, the callback has run, each activity it paces is
/// rescheduled at the new rate from `now_ns`, the change is logged, and "" is returned.
std::string set_dynamic_parameter(ParameterSlot& slot, std::deque<Activity>& activities, const std::string& text,
                                  const std::string& component_name, pliant::system::LifecycleState state,
                                  std::int64_t now_ns, const Logger& log);

}  // namespace pliant::runtime::detail
