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
TimerPass run_due_timers(std::deque<Activity>& activities, const Clock& clock, const Logger& log,
                         const std::function<bool()>& keep_running);

/// Lockstep grants: runs every periodic activity due up to `until_ns`, in due order, with the
/// sim clock set to each one's own due instant before it runs (stamps and staleness are those
/// of a clock that passed through every instant), then sets the clock to `until_ns`. Same
/// overrun and failure handling as run_due_timers (which runs at each instant).
TimerPass run_timers_through(std::deque<Activity>& activities, Clock& clock, std::int64_t until_ns,
                             const Logger& log, const std::function<bool()>& keep_running);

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
