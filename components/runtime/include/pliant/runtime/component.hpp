#pragma once
// pliant::runtime::Component — base class of every component.
//
// A component declares, in its constructor and without side effects:
//   - typed input and output ports by logical name, with a default topic and QoS profile;
//   - typed parameters with defaults, ranges, units and descriptions;
//   - activities: periodic at a rate (fixed or from a parameter) or on each new sample, and
//     which of them may run for long (declare_long_running: the lockstep clock waits).
// The deployment wires ports to topics and sets parameters; the launcher (or `pliant
// lifecycle`) drives the lifecycle unconfigured -> inactive -> active -> finalized. Parameter
// values are valid from on_configure() on. Activities run only while active, all on one
// executor thread; while not active, output writes are not published (see OutputPort::write)
// except from inside the lifecycle hooks, so an actuator can command a hold on deactivation.
//
// Dynamic parameters: a parameter declared `.dynamic()` (or with `.on_change(fn)`) may be set
// while the component runs (`pliant param set`, any state from inactive on). The new value is
// parsed and range-checked exactly as at start, then stored under the component's lock, so
// component code sees it change only between two of its callbacks; then the on_change
// callback runs (same lock) with the new value. A throwing callback rejects the change: the
// old value is restored and the requester gets the exception's message. The rate parameter
// of a periodic activity may be dynamic: the activity is rescheduled at the new rate from
// now. Static parameters are read at configure and refused at run time.
//
// Role: a component that scores a run against the truth (reads `truth/*` topics) declares
// itself a scorer, a hardware emulator (it publishes the truth and the sensors) a bench:
// `declare_role(Role::kScorer)` in the constructor. `--describe` prints it as "role":
// "scorer" | "bench" | "none" (the default), and `pliant check` rejects a `truth/*` input on a
// component that is not a scorer: the truth reaches only what grades the chain, never the chain.
//
//   class Talker : public pliant::runtime::Component {
//    public:
//     Talker() {
//       out_ = &declare_output<pliant::common::VectorStamped>("out", "chatter", "counter");
//       rate_ = declare_parameter("rate", 10.0, "publish rate").range(0.1, 1000).unit("Hz");
//       add_periodic("publish", rate_, [this] { ... out_->write(sample); });
//     }
//   };
//   PLIANT_REGISTER_COMPONENT(Talker, "test_talker", "Publishes a counter")

#include <cmath>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "pliant/idl/common_traits.hpp"  // Header; a component includes its own modules' traits
#include "pliant/runtime/clock.hpp"
#include "pliant/runtime/errors.hpp"
#include "pliant/runtime/logger.hpp"
#include "pliant/runtime/parameters.hpp"
#include "pliant/runtime/ports.hpp"

namespace pliant::runtime {

class ComponentRunner;
namespace testing { class ComponentHarness; }  // testing.hpp: a component in a unit test
namespace detail { class ComponentHost; }      // the runner or the harness (src/execution.hpp)

/// What a component is to the truth of a run (see "Role" above).
enum class Role { kNone, kScorer, kBench };
/// "none", "scorer", "bench" (the --describe spelling).
const char* to_string(Role role);

/// Read-only handle to a declared parameter's value (valid from on_configure on).
template <class T>
class Param {
 public:
  Param() = default;
  const T& get() const { return std::get<T>(*value_); }
  const T& operator*() const { return get(); }
  const T* operator->() const { return &get(); }
  const std::string& name() const { return *name_; }
  bool declared() const { return value_ != nullptr; }

 private:
  template <class>
  friend class ParamBuilder;
  friend class Component;
  const ParameterValue* value_ = nullptr;
  const std::string* name_ = nullptr;
};

struct ParameterSlot {
  ParameterSpec spec;
  ParameterValue value;
  /// Dynamic parameters: called with the new value after a run-time change (may throw to refuse).
  std::function<void(const ParameterValue&)> on_change;
};

/// Returned by declare_parameter: refine the declaration, then assign to a Param<T>.
template <class T>
class ParamBuilder {
 public:
  explicit ParamBuilder(ParameterSlot* slot) : slot_(slot) {}
  ParamBuilder& range(double lo, double hi) {
    slot_->spec.min = lo;
    slot_->spec.max = hi;
    return *this;
  }
  ParamBuilder& min(double lo) {
    slot_->spec.min = lo;
    return *this;
  }
  ParamBuilder& max(double hi) {
    slot_->spec.max = hi;
    return *this;
  }
  ParamBuilder& unit(std::string u) {
    slot_->spec.unit = std::move(u);
    return *this;
  }
  ParamBuilder& choices(std::vector<std::string> c) {
    slot_->spec.choices = std::move(c);
    return *this;
  }
  ParamBuilder& must_exist(bool yes = true) {
    slot_->spec.must_exist = yes;
    return *this;
  }
  /// Settable while the component runs (see "Dynamic parameters" above). Only declare a
  /// parameter dynamic if the component reads it where it is used (Param::get at each step),
  /// not once at configure.
  ParamBuilder& dynamic(bool yes = true) {
    slot_->spec.dynamic = yes;
    return *this;
  }
  /// Marks the parameter dynamic and calls `fn(new_value)` after each run-time change, under
  /// the component's lock. Throwing from `fn` refuses the change and restores the old value.
  ParamBuilder& on_change(std::function<void(const T&)> fn) {
    slot_->spec.dynamic = true;
    slot_->on_change = [fn = std::move(fn)](const ParameterValue& v) { fn(std::get<T>(v)); };
    return *this;
  }
  operator Param<T>() const {
    Param<T> p;
    p.value_ = &slot_->value;
    p.name_ = &slot_->spec.name;
    return p;
  }

 private:
  ParameterSlot* slot_;
};

/// One named figure of a task result, e.g. {"tip_error_mm", 0.8, "mm"}.
struct Figure {
  std::string name;
  double value = 0.0;
  std::string unit;
};

struct Activity {
  enum class Kind { kPeriodic, kOnSample };
  std::string name;
  Kind kind = Kind::kPeriodic;
  double rate_hz = 0.0;                        // fixed rate, or the default of rate_parameter
  const ParameterValue* rate_value = nullptr;  // when the rate is a parameter
  std::string rate_parameter;
  std::string port;                            // on-sample activities
  std::function<void()> fn;                    // periodic activities
  /// > 0: declared long-running (Component::declare_long_running): one run may take this long,
  /// wall s, and a lockstep clock waits for it; 0: the clock's 5 s bound.
  double max_wall_s = 0.0;
  // Executor state.
  std::int64_t period_ns = 0;
  std::int64_t next_due_ns = 0;
  std::uint64_t overruns = 0;                  // periods skipped because a run came late
  std::uint64_t overruns_logged = 0;           // overruns at the last (rate-limited) log line
  std::int64_t next_overrun_log_steady_ns = 0;
};

class Component {
 public:
  virtual ~Component();
  Component(const Component&) = delete;
  Component& operator=(const Component&) = delete;

  /// Instance name (with group namespace), e.g. "left/camera".
  const std::string& name() const { return name_; }
  /// Deployment clock.
  std::int64_t now_ns() const { return clock_->now_ns(); }
  double now_s() const { return clock_->now_s(); }
  const Clock& clock() const { return *clock_; }
  const Logger& log() const { return *logger_; }
  /// True while a stop is engaged on pliant/stop (actuation must hold / zero its outputs).
  bool stop_engaged() const { return stop_engaged_; }
  /// Declared role (Role::kNone unless the constructor declared one).
  Role role() const { return role_; }

  // Introspection (used by --describe and by the runner).
  const std::vector<std::unique_ptr<PortBase>>& ports() const { return ports_; }
  const std::deque<ParameterSlot>& parameters() const { return parameters_; }
  const std::deque<Activity>& activities() const { return activities_; }

 protected:
  Component();

  template <class T>
  OutputPort<T>& declare_output(const std::string& name, const std::string& default_topic,
                                const std::string& description, const std::string& default_qos = "reliable") {
    check_new_port(name);
    auto port = std::make_unique<OutputPort<T>>(name, default_topic, default_qos, description);
    auto& ref = *port;
    ports_.push_back(std::move(port));
    return ref;
  }
  template <class T>
  InputPort<T>& declare_input(const std::string& name, const std::string& default_topic,
                              const std::string& description, const std::string& default_qos = "reliable") {
    check_new_port(name);
    auto port = std::make_unique<InputPort<T>>(name, default_topic, default_qos, description);
    auto& ref = *port;
    ports_.push_back(std::move(port));
    return ref;
  }

  ParamBuilder<bool> declare_parameter(const std::string& name, bool default_value, const std::string& description);
  ParamBuilder<std::int64_t> declare_parameter(const std::string& name, int default_value,
                                               const std::string& description);
  ParamBuilder<std::int64_t> declare_parameter(const std::string& name, std::int64_t default_value,
                                               const std::string& description);
  ParamBuilder<double> declare_parameter(const std::string& name, double default_value,
                                         const std::string& description);
  ParamBuilder<std::string> declare_parameter(const std::string& name, const char* default_value,
                                              const std::string& description);
  ParamBuilder<std::string> declare_parameter(const std::string& name, const std::string& default_value,
                                              const std::string& description);
  /// Fixed-size real vector: the size is the default's size.
  ParamBuilder<std::vector<double>> declare_parameter(const std::string& name, const std::vector<double>& default_value,
                                                      const std::string& description);
  ParamBuilder<std::string> declare_path_parameter(const std::string& name, const std::string& default_value,
                                                   const std::string& description);

  /// Runs `fn` periodically while active, at a fixed rate (Hz, deployment clock).
  void add_periodic(const std::string& name, double rate_hz, std::function<void()> fn);
  /// Same, at the rate held by a real parameter (read at configure; if the parameter is
  /// dynamic, a run-time change reschedules the activity at the new rate).
  void add_periodic(const std::string& name, const Param<double>& rate_hz, std::function<void()> fn);
  /// Runs `fn` for each new sample on `port` while active.
  template <class T>
  void add_on_sample(const std::string& name, InputPort<T>& port, typename InputPort<T>::Callback fn) {
    Activity a;
    a.name = name;
    a.kind = Activity::Kind::kOnSample;
    a.port = port.name();
    check_new_activity(name);
    activities_.push_back(std::move(a));
    port.set_callback(std::move(fn));
  }

  /// Declares that one run of activity `activity` (declared before) may take up to
  /// `max_wall_s` of wall time: a solver, a fit, a planner that does not return in a few
  /// seconds. Call in the constructor, or in on_configure for a bound read from a parameter.
  /// On a lockstep sim clock the master waits for a participant at most 5 s wall per round,
  /// then goes on without it (sim time advances under a computation that may still answer);
  /// while a declared activity runs, the runner's heartbeat thread tells the master twice a
  /// second that this component is busy in the round, so the clock holds (clock.hpp). Past
  /// `max_wall_s` the notes stop and it is treated as hung again, as is a process whose
  /// heartbeat stops (killed, stopped). Throws std::logic_error for an unknown activity or a
  /// bound that is not a finite number > 0.
  void declare_long_running(const std::string& activity, double max_wall_s) {
    if (!(max_wall_s > 0) || !std::isfinite(max_wall_s))
      throw std::logic_error("declare_long_running('" + activity + "'): the bound must be > 0 s");
    for (auto& a : activities_) {
      if (a.name != activity) continue;
      a.max_wall_s = max_wall_s;
      return;
    }
    throw std::logic_error("declare_long_running('" + activity + "'): no such activity (declare it first)");
  }

  // Lifecycle hooks. Throwing from any of them (ideally ConfigureError / ComponentError with
  // a message a user can act on) puts the component in FAILED and the process exits 1.
  virtual void on_configure() {}
  virtual void on_activate() {}
  virtual void on_deactivate() {}
  virtual void on_finalize() {}
  /// A stop was engaged or released on pliant/stop (addressed to every deployment, or to this
  /// one and this run). A stop with shutdown=true then finalizes the component.
  virtual void on_stop(bool engaged, const std::string& reason) {}

  /// Publishes the task result on pliant/task_result (with this run's id); `pliant launch`
  /// then ends the run. A write DDS refuses is retried (5 tries over about 1 s); if the result
  /// is still lost, the error is logged and the status message says "result lost: ...".
  /// Under testing::ComponentHarness the result is recorded instead (results()).
  void publish_result(bool success, const std::vector<Figure>& figures, const std::string& message);
  /// Asks the runtime to finalize this component and exit 0 after the current activity.
  void request_shutdown();
  /// Declares the component's role (see "Role" above); call in the constructor.
  void declare_role(Role role) { role_ = role; }
  /// A header stamped now on the deployment clock (seq is filled by the output port).
  pliant::common::Header make_header(const std::string& frame_id) const;

 private:
  friend class ComponentRunner;
  friend class testing::ComponentHarness;
  ParameterSlot* add_parameter(ParameterSpec spec);
  void check_new_port(const std::string& name) const;
  void check_new_activity(const std::string& name) const;

  std::string name_;
  const Clock* clock_ = nullptr;
  std::unique_ptr<Logger> logger_;
  std::vector<std::unique_ptr<PortBase>> ports_;
  std::deque<ParameterSlot> parameters_;
  std::deque<Activity> activities_;
  bool stop_engaged_ = false;
  Role role_ = Role::kNone;
  detail::ComponentHost* host_ = nullptr;  // set by the runner or the harness
};

}  // namespace pliant::runtime
