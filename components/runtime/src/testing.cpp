#include "pliant/runtime/testing.hpp"

#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>

#include "construction.hpp"
#include "execution.hpp"

namespace pliant::runtime::testing {

namespace dds = eprosima::fastdds::dds;
using pliant::system::LifecycleState;

namespace {

// Every DDS event the harness waits for wakes the same signal as the ports' own events.
class WakeWriterListener : public dds::DataWriterListener {
 public:
  explicit WakeWriterListener(WakeSignal& wake) : wake_(wake) {}
  void on_publication_matched(dds::DataWriter*, const dds::PublicationMatchedStatus&) override { wake_.notify(); }

 private:
  WakeSignal& wake_;
};

class WakeReaderListener : public dds::DataReaderListener {
 public:
  explicit WakeReaderListener(WakeSignal& wake) : wake_(wake) {}
  void on_data_available(dds::DataReader*) override { wake_.notify(); }
  void on_subscription_matched(dds::DataReader*, const dds::SubscriptionMatchedStatus&) override { wake_.notify(); }

 private:
  WakeSignal& wake_;
};

// Restores the construction context the runner (or an enclosing harness) had set.
class ConstructionScope {
 public:
  ConstructionScope(const std::string& name, const Clock* clock) : saved_(detail::construction_context()) {
    detail::construction_context().name = name;
    detail::construction_context().clock = clock;
  }
  ~ConstructionScope() { detail::construction_context() = saved_; }

 private:
  detail::ConstructionContext saved_;
};

std::int64_t seconds_to_ns(double s) { return static_cast<std::int64_t>(std::llround(s * 1e9)); }

void check_duration(const char* what, double s) {
  if (!(s > 0.0) || !std::isfinite(s))
    throw std::invalid_argument(fmt::format("ComponentHarness::{}: {} s must be > 0 and finite", what, s));
}

// Writers/readers created by the harness may outlive a reader's KEEP_LAST depth within one
// operation (a 100 Hz output over a 1 s step): the capture keeps every sample.
constexpr std::int32_t kCaptureMaxSamples = 100000;

}  // namespace

// Where the component's publish_result / request_shutdown go under the harness.
class ComponentHarness::Host : public detail::ComponentHost {
 public:
  explicit Host(ComponentHarness& harness) : h_(harness) {}
  void publish_result(bool success, const std::vector<Figure>& figures, const std::string& message) override {
    h_.results_.push_back(HarnessResult{success, figures, message, h_.clock_.now_ns()});
    h_.component_->log().info("task result recorded by the harness: {} {}", success ? "success" : "failure", message);
  }
  void request_shutdown(const std::string& why) override {
    if (h_.shutdown_reason_.empty()) h_.shutdown_reason_ = why;
  }

 private:
  ComponentHarness& h_;
};

struct ComponentHarness::Endpoints {
  struct Capture {
    dds::DataReader* reader = nullptr;
    dds::TypeSupport type;
    std::vector<std::shared_ptr<void>> samples;
    std::uint64_t cleared = 0;  // samples forgotten by clear_outputs
  };
  explicit Endpoints(WakeSignal& wake) : writer_listener(wake), reader_listener(wake) {}
  WakeWriterListener writer_listener;
  WakeReaderListener reader_listener;
  std::map<const PortBase*, dds::DataWriter*> injectors;  // input port -> the test's writer
  std::map<const PortBase*, Capture> captures;            // output port -> the test's reader
};

bool HarnessOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (name.empty()) return fail("name must not be empty");
  if (domain < 0 || domain > 232) return fail(fmt::format("domain {} is outside 0..232", domain));
  if (start_ns < 0) return fail(fmt::format("start_ns {} must be >= 0", start_ns));
  if (!(delivery_timeout_s > 0.0) || !std::isfinite(delivery_timeout_s))
    return fail(fmt::format("delivery_timeout_s {} must be > 0 and finite", delivery_timeout_s));
  if (!log_level.empty() && log_level != "debug" && log_level != "info" && log_level != "warn" && log_level != "error")
    return fail(fmt::format("log_level '{}': expected debug, info, warn or error", log_level));
  return true;
}

ComponentHarness::ComponentHarness(HarnessOptions options, const Factory& factory) : options_(std::move(options)) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("HarnessOptions: " + why);
  static std::atomic<int> instances{0};
  prefix_ = fmt::format("harness/{}-{}/", ::getpid(), instances++);
  clock_.advance_to(options_.start_ns);
  {
    ConstructionScope scope(options_.name, &clock_);
    component_ = factory();
  }
  if (!component_) throw std::invalid_argument("ComponentHarness: the factory returned no component");
  host_ = std::make_unique<Host>(*this);
  component_->host_ = host_.get();
  if (!options_.log_level.empty()) component_->logger_->set_level(options_.log_level);
  for (const auto& [port, profile] : options_.qos)
    if (!find_port(port)) throw std::invalid_argument(fmt::format("HarnessOptions::qos: {}", no_port(port)));
  for (const auto& port : component_->ports_) {
    const auto qos = options_.qos.find(port->name());
    port->remap(prefix_ + port->default_topic(), qos == options_.qos.end() ? std::string() : qos->second);
  }
  DdsOptions o;
  o.domain = options_.domain;
  o.participant_name = fmt::format("harness:{}", options_.name);
  dds_ = std::make_unique<DdsContext>(o);
  endpoints_ = std::make_unique<Endpoints>(wake_);
}

ComponentHarness::~ComponentHarness() {
  if (state_ != LifecycleState::FINALIZED && state_ != LifecycleState::FAILED) {
    try {
      finalize();
    } catch (const std::exception& e) {
      component_->log().error("harness: finalize at destruction failed: {}", e.what());
    }
  }
  for (auto& port : component_->ports_) port->close();
  for (auto& [port, writer] : endpoints_->injectors) dds_->delete_writer(writer);
  for (auto& [port, capture] : endpoints_->captures) dds_->delete_reader(capture.reader);
  endpoints_.reset();  // drops the captured samples while their type support is alive
  component_.reset();
  dds_.reset();
}

PortBase* ComponentHarness::find_port(const std::string& name) const {
  for (const auto& p : component_->ports_)
    if (p->name() == name) return p.get();
  return nullptr;
}

std::string ComponentHarness::no_port(const std::string& name) const {
  std::string names;
  for (const auto& p : component_->ports_) names += (names.empty() ? "" : ", ") + p->name();
  return fmt::format("{} has no port '{}' (ports: {})", options_.type, name, names);
}

const std::string& ComponentHarness::topic(const std::string& port) const {
  if (const PortBase* p = find_port(port)) return p->topic();
  throw std::invalid_argument(no_port(port));
}

PortBase& ComponentHarness::port_of(const std::string& name, PortDirection direction) const {
  PortBase* p = find_port(name);
  if (!p) throw std::invalid_argument(no_port(name));
  if (p->direction() != direction)
    throw std::invalid_argument(fmt::format("port '{}' of {} is an {}, not an {}", name, options_.type,
                                            p->direction() == PortDirection::kInput ? "input" : "output",
                                            direction == PortDirection::kInput ? "input" : "output"));
  return *p;
}

std::invalid_argument ComponentHarness::type_mismatch(const PortBase& port, const std::string& requested) {
  return std::invalid_argument(
      fmt::format("port '{}' carries {}, not {}", port.name(), port.type_name(), requested));
}

void ComponentHarness::require(bool ok, const char* what) const {
  if (ok) return;
  if (state_ == LifecycleState::FAILED)
    throw std::logic_error(fmt::format("ComponentHarness::{}: the component failed: {}", what, failure_));
  throw std::logic_error(fmt::format("ComponentHarness::{}: not allowed while the component is {}", what,
                                     to_string(state_)));
}

void ComponentHarness::fail(const std::string& message, bool configuring) {
  failure_ = message;
  state_ = LifecycleState::FAILED;
  outputs_open_ = false;
  component_->log().error("{}", message);
  if (configuring) throw ConfigureError(message);
  throw ComponentError(message);
}

template <class Fn>
void ComponentHarness::run_hook(const char* what, Fn&& fn, bool configuring) {
  // As under the runner: a hook may publish (a hold command on deactivation) in any state.
  outputs_open_ = true;
  try {
    fn();
  } catch (const std::exception& e) {
    fail(fmt::format("{} failed: {}", what, e.what()), configuring);
  }
  outputs_open_ = state_ == LifecycleState::ACTIVE;
}

bool ComponentHarness::wait_for(const std::function<bool()>& done) {
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::nanoseconds(seconds_to_ns(options_.delivery_timeout_s));
  for (;;) {
    const std::uint64_t seen = wake_.generation();
    if (done()) return true;
    if (std::chrono::steady_clock::now() >= deadline) return false;
    wake_.wait_until(seen, deadline);
  }
}

void ComponentHarness::configure() {
  require(state_ == LifecycleState::UNCONFIGURED, "configure");
  auto& c = *component_;
  try {
    // As the runner's configure: every given value names a declared parameter and validates.
    detail::apply_parameters(c.parameters_, c.activities_, options_.params, options_.type);
    c.on_configure();
    for (auto& port : c.ports_) {
      port->set_publish_gate(&outputs_open_);
      port->open(*dds_, clock_, wake_);
    }
    // The test's end of every port, on the port's topic and profile.
    for (auto& port : c.ports_) {
      dds::Topic* topic = dds_->topic_for(port->topic(), port->type_name(), [&]() -> dds::TypeSupport {
        throw std::logic_error(fmt::format("port '{}': its type {} is not registered", port->name(), port->type_name()));
      });
      if (port->direction() == PortDirection::kInput) {
        endpoints_->injectors[port.get()] = dds_->create_writer(topic, port->qos(), &endpoints_->writer_listener,
                                                                dds::StatusMask::publication_matched());
        continue;
      }
      dds::DataReaderQos qos;
      if (dds_->subscriber()->get_datareader_qos_from_profile(port->qos(), qos) != ReturnCode_t::RETCODE_OK)
        throw ConfigureError(fmt::format("port '{}': unknown reader QoS profile '{}'", port->name(), port->qos()));
      qos.history().kind = dds::KEEP_ALL_HISTORY_QOS;
      qos.resource_limits().max_samples = kCaptureMaxSamples;
      qos.resource_limits().max_samples_per_instance = kCaptureMaxSamples;
      qos.data_sharing().off();  // a data-sharing pool would hold the writer's few slots
      Endpoints::Capture capture;
      capture.reader = dds_->subscriber()->create_datareader(
          topic, qos, &endpoints_->reader_listener,
          dds::StatusMask::data_available() << dds::StatusMask::subscription_matched());
      if (!capture.reader)
        throw ConfigureError(fmt::format("port '{}': cannot create the harness's reader", port->name()));
      capture.type = dds_->participant()->find_type(port->type_name());
      endpoints_->captures[port.get()] = std::move(capture);
    }
    const bool matched = wait_for([&] {
      for (const auto& port : c.ports_)
        if (port->matched() < 1) return false;
      for (const auto& [port, writer] : endpoints_->injectors) {
        dds::PublicationMatchedStatus st;
        if (writer->get_publication_matched_status(st) != ReturnCode_t::RETCODE_OK || st.current_count < 1) return false;
      }
      for (const auto& [port, capture] : endpoints_->captures) {
        dds::SubscriptionMatchedStatus st;
        if (capture.reader->get_subscription_matched_status(st) != ReturnCode_t::RETCODE_OK || st.current_count < 1)
          return false;
      }
      return true;
    });
    if (!matched)
      throw ConfigureError(fmt::format("harness: the ports did not match the test's endpoints within {} s",
                                       options_.delivery_timeout_s));
  } catch (const std::exception& e) {
    for (auto& port : c.ports_) port->close();
    fail(fmt::format("configure failed: {}", e.what()), true);
  }
  state_ = LifecycleState::INACTIVE;
}

void ComponentHarness::activate() {
  if (state_ == LifecycleState::UNCONFIGURED) configure();
  require(state_ == LifecycleState::INACTIVE, "activate");
  auto& c = *component_;
  run_hook("activate", [&] { c.on_activate(); });
  detail::schedule_timers(c.activities_, clock_.now_ns());
  state_ = LifecycleState::ACTIVE;
  outputs_open_ = true;
  // A sample that arrived while inactive (a latched target) reaches its callback now.
  for (auto& port : c.ports_) {
    if (port->direction() != PortDirection::kInput) continue;
    try {
      port->deliver_held();
    } catch (const std::exception& e) {
      fail(fmt::format("on-sample activity of port '{}' failed: {}", port->name(), e.what()), false);
    }
  }
  collect_outputs();
}

void ComponentHarness::deactivate() {
  require(state_ == LifecycleState::ACTIVE, "deactivate");
  run_hook("deactivate", [&] { component_->on_deactivate(); });
  state_ = LifecycleState::INACTIVE;
  outputs_open_ = false;
  collect_outputs();
}

void ComponentHarness::finalize() {
  require(state_ != LifecycleState::FINALIZED, "finalize");
  if (state_ == LifecycleState::ACTIVE) deactivate();
  if (state_ != LifecycleState::FAILED) {
    try {
      run_hook("finalize", [&] { component_->on_finalize(); });
    } catch (...) {
      collect_outputs();
      for (auto& port : component_->ports_) port->close();
      throw;
    }
    collect_outputs();
  }
  for (auto& port : component_->ports_) port->close();
  if (state_ != LifecycleState::FAILED) state_ = LifecycleState::FINALIZED;
}

void ComponentHarness::advance(double dt_s) {
  check_duration("advance", dt_s);
  clock_.advance_to(clock_.now_ns() + seconds_to_ns(dt_s));
}

void ComponentHarness::step(double dt_s) {
  check_duration("step", dt_s);
  require(state_ != LifecycleState::FAILED, "step");
  clock_.advance_to(clock_.now_ns() + seconds_to_ns(dt_s));
  drain_inputs();
  run_due_timers();
  collect_outputs();
}

void ComponentHarness::run_for(double duration_s, double dt_s) {
  check_duration("run_for", duration_s);
  check_duration("run_for", dt_s);
  const std::int64_t end = clock_.now_ns() + seconds_to_ns(duration_s);
  const std::int64_t dt = std::max<std::int64_t>(1, seconds_to_ns(dt_s));
  while (clock_.now_ns() < end) step(static_cast<double>(std::min(dt, end - clock_.now_ns())) * 1e-9);
}

void ComponentHarness::drain_inputs() {
  if (state_ != LifecycleState::INACTIVE && state_ != LifecycleState::ACTIVE) return;
  for (auto& port : component_->ports_) {
    if (!port->has_pending()) continue;
    try {
      port->drain(state_ == LifecycleState::ACTIVE);
    } catch (const std::exception& e) {
      fail(fmt::format("on-sample activity of port '{}' failed: {}", port->name(), e.what()), false);
    }
  }
}

void ComponentHarness::run_due_timers() {
  // The runner's executor pass on a sim clock; a requested shutdown stops it, as there.
  if (state_ != LifecycleState::ACTIVE) return;
  const detail::TimerPass pass = detail::run_due_timers(
      component_->activities_, clock_, component_->log(),
      [&] { return state_ == LifecycleState::ACTIVE && shutdown_reason_.empty(); });
  if (!pass.failure.empty()) fail(pass.failure, false);
}

void ComponentHarness::set_parameter(const std::string& name, const std::string& text) {
  auto& slots = component_->parameters_;
  auto it = std::find_if(slots.begin(), slots.end(), [&](const ParameterSlot& s) { return s.spec.name == name; });
  if (it == slots.end()) {
    std::string names;
    for (const auto& s : slots) names += (names.empty() ? "" : ", ") + s.spec.name;
    throw std::invalid_argument(fmt::format("{} has no parameter '{}' (parameters: {})", options_.type, name, names));
  }
  const std::string error = detail::set_dynamic_parameter(*it, component_->activities_, text, options_.name, state_,
                                                          clock_.now_ns(), component_->log());
  collect_outputs();  // an on_change callback may have written
  if (!error.empty()) throw ParameterError(error);
}

void ComponentHarness::set_stop(bool engaged, const std::string& reason) {
  require(state_ != LifecycleState::FAILED && state_ != LifecycleState::FINALIZED, "set_stop");
  auto& c = *component_;
  if (engaged == c.stop_engaged_) return;
  c.stop_engaged_ = engaged;
  c.log().warn("stop {} by test: {}", engaged ? "engaged" : "released", reason);
  run_hook("on_stop", [&] { c.on_stop(engaged, reason); });
  collect_outputs();
}

void ComponentHarness::inject_raw(PortBase& port, void* sample) {
  require(state_ == LifecycleState::INACTIVE || state_ == LifecycleState::ACTIVE, "inject");
  dds::DataWriter* writer = endpoints_->injectors.at(&port);
  if (!writer->write(sample))
    throw std::runtime_error(fmt::format("inject: DDS refused the sample for port '{}' (topic '{}')", port.name(),
                                         port.topic()));
  if (!wait_for([&] { return port.has_pending(); }))
    throw std::runtime_error(fmt::format("inject: the sample did not reach port '{}' within {} s", port.name(),
                                         options_.delivery_timeout_s));
  std::size_t taken = 0;
  try {
    taken = port.drain(state_ == LifecycleState::ACTIVE);
  } catch (const std::exception& e) {
    fail(fmt::format("on-sample activity of port '{}' failed: {}", port.name(), e.what()), false);
  }
  if (taken == 0)
    throw std::runtime_error(fmt::format("inject: port '{}' took no valid sample", port.name()));
  collect_outputs();
}

void ComponentHarness::collect_outputs() {
  for (auto& [port, capture] : endpoints_->captures) {
    dds::TypeSupport type = capture.type;
    for (;;) {
      std::shared_ptr<void> sample(type.create_data(), [type](void* p) mutable { type.delete_data(p); });
      dds::SampleInfo info;
      if (capture.reader->take_next_sample(sample.get(), &info) != ReturnCode_t::RETCODE_OK) break;
      if (info.valid_data) capture.samples.push_back(std::move(sample));
    }
  }
}

const std::vector<std::shared_ptr<void>>& ComponentHarness::captured(PortBase& port, std::uint64_t published) {
  require(state_ != LifecycleState::UNCONFIGURED, "outputs");
  auto& capture = endpoints_->captures.at(&port);
  auto arrived = [&] {
    collect_outputs();
    return capture.cleared + capture.samples.size() >= published;
  };
  if (!wait_for(arrived))
    throw std::runtime_error(fmt::format("outputs: port '{}' published {} samples, {} reached the harness within {} s",
                                         port.name(), published - capture.cleared, capture.samples.size(),
                                         options_.delivery_timeout_s));
  return capture.samples;
}

void ComponentHarness::clear_outputs() {
  collect_outputs();
  for (auto& [port, capture] : endpoints_->captures) {
    capture.cleared += capture.samples.size();
    capture.samples.clear();
  }
}

std::uint64_t ComponentHarness::overruns(const std::string& activity) const {
  for (const auto& a : component_->activities_)
    if (a.name == activity) return a.overruns;
  throw std::invalid_argument(fmt::format("{} has no activity '{}'", options_.type, activity));
}

}  // namespace pliant::runtime::testing
