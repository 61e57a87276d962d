#include "execution.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "pliant/runtime/lifecycle.hpp"

namespace pliant::runtime::detail {

using pliant::system::LifecycleState;

namespace {
constexpr std::int64_t kOverrunLogIntervalNs = 10'000'000'000;  // one overrun line per activity

// Rounded, not truncated: 1e9 / (1000 / 30.0) is 29999999.99..., and a truncated 29999999 ns
// period drifts off the 10 ms grid of the other activities (on lockstep every such frame is an
// instant of its own, 1 ns before the state of the same nominal instant).
std::int64_t period_of(double rate_hz) { return std::llround(1e9 / rate_hz); }
}  // namespace

void apply_parameters(std::deque<ParameterSlot>& slots, std::deque<Activity>& activities,
                      const std::vector<std::pair<std::string, std::string>>& texts,
                      const std::string& component_type) {
  for (const auto& [name, text] : texts) {
    auto it = std::find_if(slots.begin(), slots.end(), [&](const ParameterSlot& s) { return s.spec.name == name; });
    if (it == slots.end()) {
      throw ConfigureError(fmt::format("unknown parameter '{}' for component type {}", name, component_type));
    }
    std::string error;
    auto value = it->spec.parse(text, &error);
    if (!value) throw ConfigureError(error);
    it->value = std::move(*value);
  }
  for (const auto& slot : slots) {
    std::string error;
    if (!slot.spec.validate(slot.value, &error)) throw ConfigureError(error);
  }
  for (auto& activity : activities) {
    if (!activity.rate_value) continue;
    activity.rate_hz = std::get<double>(*activity.rate_value);
    if (!(activity.rate_hz > 0)) {
      throw ConfigureError(fmt::format("activity '{}': rate parameter '{}' = {} must be > 0 Hz", activity.name,
                                       activity.rate_parameter, activity.rate_hz));
    }
  }
}

void schedule_timers(std::deque<Activity>& activities, std::int64_t now_ns) {
  for (auto& a : activities) {
    if (a.kind != Activity::Kind::kPeriodic) continue;
    a.period_ns = period_of(a.rate_hz);
    a.next_due_ns = now_ns + a.period_ns;
  }
}

TimerPass run_due_timers(std::deque<Activity>& activities, const Clock& clock, const Logger& log,
                         const std::function<bool()>& keep_running, ActivityWatch* watch) {
  TimerPass pass;
  const int max_periods = clock.kind() == ClockKind::kSim ? kMaxPeriodsPerSimStep : 1;
  for (auto& a : activities) {
    if (a.kind != Activity::Kind::kPeriodic) continue;
    int fired = 0;
    while (clock.now_ns() >= a.next_due_ns && keep_running()) {
      try {
        ActivityScope running(watch, &a);
        a.fn();
      } catch (const std::exception& e) {
        pass.failure = fmt::format("activity '{}' failed: {}", a.name, e.what());
        return pass;
      }
      a.next_due_ns += a.period_ns;
      if (++fired < max_periods) continue;
      if (clock.now_ns() >= a.next_due_ns) {
        ++a.overruns;
        ++pass.overruns;
        a.next_due_ns = clock.now_ns() + a.period_ns;
        const std::int64_t steady = Clock::steady_ns();
        if (steady >= a.next_overrun_log_steady_ns) {
          log.warn("activity '{}' at {:g} Hz overran {} time(s) since the last report ({} in total; "
                   "at most one report per {} s): a run took longer than its period or the "
                   "process was starved",
                   a.name, a.rate_hz, a.overruns - a.overruns_logged, a.overruns,
                   kOverrunLogIntervalNs / 1'000'000'000);
          a.overruns_logged = a.overruns;
          a.next_overrun_log_steady_ns = steady + kOverrunLogIntervalNs;
        }
      }
      break;
    }
  }
  return pass;
}

std::int64_t next_due_ns(const std::deque<Activity>& activities) {
  std::int64_t due = std::numeric_limits<std::int64_t>::max();
  for (const auto& a : activities) {
    if (a.kind == Activity::Kind::kPeriodic) due = std::min(due, a.next_due_ns);
  }
  return due;
}

TimerPass run_timers_through(std::deque<Activity>& activities, Clock& clock, std::int64_t until_ns,
                             const Logger& log, const std::function<bool()>& keep_running,
                             ActivityWatch* watch) {
  TimerPass total;
  for (;;) {
    const std::int64_t due = next_due_ns(activities);
    if (due > until_ns || !keep_running()) break;
    clock.advance_to(due);
    TimerPass pass = run_due_timers(activities, clock, log, keep_running, watch);
    total.overruns += pass.overruns;
    if (!pass.failure.empty()) {
      total.failure = std::move(pass.failure);
      return total;
    }
  }
  clock.advance_to(until_ns);
  return total;
}

namespace {
std::int64_t reference_time(const FreeMasterPace& pace, std::int64_t wall_now_ns) {
  return pace.ref_sim_ns + static_cast<std::int64_t>(static_cast<double>(wall_now_ns - pace.ref_wall_ns) * pace.rate);
}
}  // namespace

FreeMasterPass run_free_master_timers(std::deque<Activity>& activities, Clock& clock, FreeMasterPace& pace,
                                      std::int64_t wall_now_ns, const Logger& log,
                                      const std::function<bool()>& keep_running) {
  FreeMasterPass out;
  const std::int64_t max_lag_sim = static_cast<std::int64_t>(static_cast<double>(pace.max_lag_wall_ns) * pace.rate);
  const std::int64_t now = clock.now_ns();
  std::int64_t target = reference_time(pace, wall_now_ns);
  const std::int64_t steady = Clock::steady_ns();
  if (target - now > max_lag_sim) {
    pace.ref_sim_ns = now + max_lag_sim;
    pace.ref_wall_ns = wall_now_ns;
    target = pace.ref_sim_ns;
    ++pace.rebases;
    out.rebased = true;
    if (pace.window_sim_ns < 0) {
      pace.window_sim_ns = now;
      pace.window_steady_ns = steady;
      pace.next_log_steady_ns = std::max(pace.next_log_steady_ns, steady + 1'000'000'000);
    } else if (steady >= pace.next_log_steady_ns) {
      const double achieved = static_cast<double>(now - pace.window_sim_ns) /
                              static_cast<double>(std::max<std::int64_t>(1, steady - pace.window_steady_ns));
      log.warn("sim time runs at {:.2f}x real time, below the real_time_factor {:g}: this clock master's "
               "activities take longer than their periods, so the deployment's time slows down (every "
               "period still runs; at most one report per {} s)",
               achieved, pace.rate, kOverrunLogIntervalNs / 1'000'000'000);
      pace.window_sim_ns = now;
      pace.window_steady_ns = steady;
      pace.next_log_steady_ns = steady + kOverrunLogIntervalNs;
    }
  }
  out.timers = run_timers_through(activities, clock, target, log, keep_running);
  return out;
}

std::int64_t free_master_wait_ns(const std::deque<Activity>& activities, const FreeMasterPace& pace,
                                 std::int64_t wall_now_ns) {
  const std::int64_t due = next_due_ns(activities);
  if (due == std::numeric_limits<std::int64_t>::max()) return due;
  const std::int64_t ahead = due - reference_time(pace, wall_now_ns);
  if (ahead <= 0) return 0;
  return static_cast<std::int64_t>(std::ceil(static_cast<double>(ahead) / pace.rate));
}

std::string set_dynamic_parameter(ParameterSlot& slot, std::deque<Activity>& activities, const std::string& text,
                                  const std::string& component_name, LifecycleState state, std::int64_t now_ns,
                                  const Logger& log) {
  const std::string& name = slot.spec.name;
  if (!slot.spec.dynamic) {
    return fmt::format("parameter '{}' is not dynamic: it is read at configure; restart the component to change it",
                       name);
  }
  if (state == LifecycleState::UNCONFIGURED) {
    return fmt::format("component '{}' is not configured yet: parameter '{}' takes its deployment value at configure",
                       component_name, name);
  }
  if (state == LifecycleState::FINALIZED || state == LifecycleState::FAILED) {
    return fmt::format("component '{}' is {}: parameter '{}' can no longer be set", component_name, to_string(state),
                       name);
  }
  std::string error;
  auto value = slot.spec.parse(text, &error);  // the checks of configure, exactly
  if (!value) return error;
  std::vector<Activity*> paced;
  for (auto& a : activities) {
    if (a.rate_value == &slot.value) paced.push_back(&a);
  }
  if (!paced.empty() && !(std::get<double>(*value) > 0)) {
    return fmt::format("parameter '{}' = '{}': the rate of activity '{}' must be > 0 Hz", name, text, paced[0]->name);
  }
  ParameterValue old = slot.value;
  slot.value = *value;
  if (slot.on_change) {
    try {
      slot.on_change(slot.value);
    } catch (const std::exception& e) {
      slot.value = std::move(old);
      return fmt::format("parameter '{}' = '{}' refused by the component: {} (the value stays '{}')", name, text,
                         e.what(), format_value(slot.value));
    }
  }
  for (Activity* a : paced) {
    a->rate_hz = std::get<double>(slot.value);
    a->period_ns = period_of(a->rate_hz);
    a->next_due_ns = now_ns + a->period_ns;  // the new rate counts from now
  }
  log.info("parameter '{}' set to '{}' (was '{}')", name, format_value(slot.value), format_value(old));
  return {};
}

}  // namespace pliant::runtime::detail
