#pragma once
// pliant::runtime::testing — a component in a unit test, in one process, without the runner.
//
// ComponentHarness constructs a component the way its executable does (instance name and
// clock known to the Component base while the derived constructor declares its ports) and
// then stands in for the runner and for the rest of the deployment:
//   - a manual clock: a sim clock that only the test advances (advance / step / run_for);
//   - parameter values in deployment text, parsed and range-checked at configure exactly as
//     at start (ParameterSpec::parse / validate); a bad or unknown one fails configure() with
//     the message the launcher would show;
//   - a real DDS participant (DdsContext) on a test domain: every port opens exactly as in
//     production (topic registration, the shipped QoS profiles, the lifecycle's output gate);
//   - inject<T>(port, sample): a writer of the port's topic and profile publishes the sample,
//     and the harness takes it on the test's thread: the on-sample callback has run when
//     inject returns (active), or the sample is held and delivered once on activation
//     (inactive), as the runner does;
//   - outputs<T>(port): every sample the component wrote on an output port, in order, read
//     back by a reader of the port's topic and profile (history kept whole);
//   - the lifecycle (configure / activate / deactivate / finalize), pliant/stop (set_stop),
//     and step(dt): the clock advances by dt, pending samples are taken, and every periodic
//     activity that fell due runs, in declaration order, as the runner's executor does on a
//     sim-clock step (up to 16 periods of one activity per step; beyond that one overrun is
//     counted and the activity rescheduled one period after now, as the runner does).
//
// Why a real participant rather than in-process loopback: it is what the component meets in
// production — QoS profile names are resolved, types registered, samples serialised and the
// history/durability of the profile applies (a latched input really keeps its last sample);
// a fake transport would need a second implementation of every port. It costs a participant
// per harness and nothing else: same-participant endpoints are matched and served by Fast
// DDS's intra-process delivery, so no sample crosses a transport (measured on shape_servo:
// construct + configure + activate 0.11 s, then 43 us per inject + step). Each harness prefixes
// every port's topic with a unique "harness/<pid>-<n>/" so concurrent tests (ctest -j, several
// harnesses in one binary) never see each other's samples even on the same domain.
//
// Errors: misuse (unknown port, wrong direction or type, a call in the wrong lifecycle state)
// throws std::invalid_argument / std::logic_error naming the port or state. A lifecycle hook,
// activity or callback that throws puts the harness in FAILED and rethrows as ConfigureError
// (configure) or ComponentError (anything else) with the runner's message, e.g.
// "activity 'control' failed: ...". A sample that does not arrive within
// HarnessOptions::delivery_timeout_s throws std::runtime_error rather than hanging.
//
// Run-time parameter changes: set_parameter(name, text) is `pliant param set` — the same
// function as the runner's (parse and range check as at configure, on_change callback, the old
// value restored if it throws, a dynamic rate rescheduled from now).
//
// Results and shutdown: Component::publish_result is recorded (results()), not published;
// Component::request_shutdown is recorded (shutdown_requested()) and, as under the runner,
// stops the periodic activities; the test then calls finalize() (the runner would).
//
// Threading: call the harness from one thread. Component code runs on that thread only.
//
//   HarnessOptions o;
//   o.params = {{"rate", "50"}};
//   ComponentHarness h(o, [] { return std::make_unique<Talker>(); });
//   h.activate();                       // configures first
//   h.step(0.02);                       // one period: "publish" ran once
//   auto out = h.outputs<pliant::common::VectorStamped>("out");

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "pliant/runtime/clock.hpp"
#include "pliant/runtime/component.hpp"
#include "pliant/runtime/dds.hpp"
#include "pliant/runtime/errors.hpp"
#include "pliant/runtime/lifecycle.hpp"
#include "pliant/runtime/ports.hpp"

namespace pliant::runtime::testing {

/// A task result the component published (Component::publish_result), with the sim time.
struct HarnessResult {
  bool success = false;
  std::vector<Figure> figures;
  std::string message;
  std::int64_t stamp_ns = 0;
};

struct HarnessOptions {
  std::string name = "under_test";                          ///< instance name (logs)
  std::string type = "component";                           ///< type name in error messages
  std::vector<std::pair<std::string, std::string>> params;  ///< name, deployment text; applied in order
  std::map<std::string, std::string> qos;                   ///< port -> QoS profile (else the port's default)
  int domain = 200;                                         ///< DDS domain of the participant, 0..232
  std::int64_t start_ns = 0;                                ///< initial sim time, >= 0
  std::string log_level;                                    ///< debug|info|warn|error; "" keeps info
  double delivery_timeout_s = 5.0;                          ///< bound on every wait for DDS, > 0
  /// Checks domain, start time, timeout and the log level's spelling.
  bool IsValid(std::string* why = nullptr) const;
};

class ComponentHarness {
 public:
  using Factory = std::function<std::unique_ptr<Component>()>;

  /// Constructs the component (no DDS yet) and the participant. Throws std::invalid_argument
  /// for invalid options or an unknown port in options.qos, DdsError if DDS refuses, and
  /// whatever the component's constructor throws.
  ComponentHarness(HarnessOptions options, const Factory& factory);
  /// Finalizes the component if it was not (on_finalize runs; exceptions are logged, not thrown).
  ~ComponentHarness();
  ComponentHarness(const ComponentHarness&) = delete;
  ComponentHarness& operator=(const ComponentHarness&) = delete;

  Component& component() { return *component_; }
  /// The component as its class; throws std::logic_error if it is not a C.
  template <class C>
  C& component_as() {
    auto* c = dynamic_cast<C*>(component_.get());
    if (!c) throw std::logic_error("ComponentHarness::component_as: the component is not of the requested class");
    return *c;
  }
  const Clock& clock() const { return clock_; }
  std::int64_t now_ns() const { return clock_.now_ns(); }
  double now_s() const { return clock_.now_s(); }
  pliant::system::LifecycleState state() const { return state_; }
  /// The topic a port is wired to (its default topic under this harness's unique prefix).
  const std::string& topic(const std::string& port) const;

  // Lifecycle, as the launcher drives it. Each throws std::logic_error when called in a state
  // the transition does not start from (configure: unconfigured; activate: unconfigured or
  // inactive — it configures first, as --autostart does; deactivate: active; finalize: any
  // but finalized). Writes from inside the hooks are published (e.g. a hold command on
  // deactivation); other writes only while active, as under the runner.
  /// Applies options.params (unknown name, unparsable or out-of-range text: ConfigureError
  /// with the parameter's message), checks every value, resolves parameter rates, runs
  /// on_configure and opens the ports with the harness's endpoints matched to them.
  void configure();
  /// Runs on_activate, schedules every periodic activity one period after now, and delivers
  /// each input's sample held while inactive.
  void activate();
  /// Runs on_deactivate; periodic activities stop and injected samples are held again.
  void deactivate();
  /// Deactivates if active, runs on_finalize (unless failed) and closes the ports.
  void finalize();

  // Time. dt and durations in s, > 0 and finite (else std::invalid_argument).
  /// Advances the clock only: nothing runs (staleness tests).
  void advance(double dt_s);
  /// Advances the clock by dt, takes pending samples (delivered if active), then runs every
  /// periodic activity that is due, in declaration order (only while active).
  void step(double dt_s);
  /// step(dt) repeatedly until `duration` has passed (the last step is shortened to land on it).
  void run_for(double duration_s, double dt_s);

  /// Engages or releases pliant/stop as a stop sample would: stop_engaged() changes and
  /// on_stop runs (only on a change, as under the runner).
  void set_stop(bool engaged, const std::string& reason = "test");

  /// Publishes `sample` on input port `port` and delivers it before returning (see above).
  /// Throws std::invalid_argument for an unknown port, an output, or a T that is not the
  /// port's type; std::logic_error before configure or after finalize.
  template <class T>
  void inject(const std::string& port, T sample) {
    auto& p = port_of(port, PortDirection::kInput);
    if (!dynamic_cast<InputPort<T>*>(&p)) throw type_mismatch(p, pliant::idl::TypeTraits<T>::name);
    inject_raw(p, &sample);
  }

  /// Every sample written on output port `port` since configure (or since clear_outputs), in
  /// write order. Throws like inject for a bad port or type, and std::runtime_error if fewer
  /// samples reach the harness than the port published within the delivery timeout.
  template <class T>
  std::vector<T> outputs(const std::string& port) {
    auto& p = port_of(port, PortDirection::kOutput);
    auto* typed = dynamic_cast<OutputPort<T>*>(&p);
    if (!typed) throw type_mismatch(p, pliant::idl::TypeTraits<T>::name);
    std::vector<T> out;
    for (const auto& raw : captured(p, typed->published())) out.push_back(*static_cast<const T*>(raw.get()));
    return out;
  }
  /// Forgets the samples captured so far on every output (counting restarts from now).
  void clear_outputs();

  /// Sets parameter `name` from deployment text while the component runs, as `pliant param
  /// set` does (see above). Throws std::invalid_argument for an unknown name and ParameterError
  /// with the requester's message when the change is refused (not dynamic, unconfigured,
  /// finalized or failed, unparsable or out of range, a rate <= 0, on_change threw).
  void set_parameter(const std::string& name, const std::string& text);

  /// Every task result the component published, in order.
  const std::vector<HarnessResult>& results() const { return results_; }
  /// Whether the component called request_shutdown().
  bool shutdown_requested() const { return !shutdown_reason_.empty(); }

  /// Periods of `activity` skipped because a step spanned more than 16 of them.
  std::uint64_t overruns(const std::string& activity) const;

 private:
  struct Endpoints;  // the harness's DDS entities (testing.cpp)
  class Host;        // the component's runtime services: results and shutdown (testing.cpp)

  PortBase* find_port(const std::string& name) const;
  std::string no_port(const std::string& name) const;
  PortBase& port_of(const std::string& name, PortDirection direction) const;
  static std::invalid_argument type_mismatch(const PortBase& port, const std::string& requested);
  void inject_raw(PortBase& port, void* sample);
  /// Samples taken from `port`'s capture reader (waits until `published` have arrived).
  const std::vector<std::shared_ptr<void>>& captured(PortBase& port, std::uint64_t published);
  void require(bool ok, const char* what) const;
  [[noreturn]] void fail(const std::string& message, bool configuring);
  template <class Fn>
  void run_hook(const char* what, Fn&& fn, bool configuring = false);
  void drain_inputs();
  void run_due_timers();
  void collect_outputs();
  bool wait_for(const std::function<bool()>& done);

  HarnessOptions options_;
  std::string prefix_;
  Clock clock_{ClockKind::kSim};
  WakeSignal wake_;
  std::atomic<bool> outputs_open_{false};
  std::unique_ptr<DdsContext> dds_;
  std::unique_ptr<Component> component_;
  std::unique_ptr<Endpoints> endpoints_;
  std::unique_ptr<Host> host_;
  std::vector<HarnessResult> results_;
  std::string shutdown_reason_;
  pliant::system::LifecycleState state_ = pliant::system::LifecycleState::UNCONFIGURED;
  std::string failure_;
};

}  // namespace pliant::runtime::testing
