#include "runner.hpp"

#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <cstdio>
#include <iostream>
#include <thread>

#include "construction.hpp"
#include "pliant/idl/pliant_idl_traits.hpp"
#include "pliant/runtime/lifecycle.hpp"
#include "pliant/runtime/main.hpp"
#include "pliant/runtime/system_topics.hpp"

namespace pliant::runtime {

namespace dds = eprosima::fastdds::dds;
using pliant::system::LifecycleState;
using pliant::system::LifecycleTransition;

namespace detail {
ConstructionContext& construction_context() {
  static thread_local ConstructionContext ctx;
  return ctx;
}
}  // namespace detail

namespace {

constexpr std::int64_t kHeartbeatPeriodNs = 500'000'000;  // wall
constexpr int kShutdownBoundSeconds = 5;

}  // namespace

// Sim time arrives on a DDS thread; the clock is advanced right there so that stamps
// taken by any thread agree, and the executor is woken to run due timers.
class ComponentRunner::ClockListener : public dds::DataReaderListener {
 public:
  ClockListener(Clock& clock, WakeSignal& wake) : clock_(clock), wake_(wake) {}
  void on_data_available(dds::DataReader* reader) override {
    pliant::system::Clock sample;
    dds::SampleInfo info;
    bool any = false;
    while (reader->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      clock_.advance_to(sample.ns());
      any = true;
    }
    if (any) wake_.notify();
  }

 private:
  Clock& clock_;
  WakeSignal& wake_;
};

class ComponentRunner::SystemListener : public dds::DataReaderListener {
 public:
  explicit SystemListener(WakeSignal& wake) : wake_(wake) {}
  void on_data_available(dds::DataReader*) override { wake_.notify(); }

 private:
  WakeSignal& wake_;
};

ComponentRunner::ComponentRunner(RunnerOptions options, const std::function<std::unique_ptr<Component>()>& factory)
    : options_(std::move(options)), clock_(options_.clock) {
  if (options_.name.empty()) options_.name = options_.type;
  auto& ctx = detail::construction_context();
  ctx.name = options_.name;
  ctx.clock = &clock_;
  component_ = factory();
  component_->runner_ = this;
  if (!options_.log_level.empty() && !component_->logger_->set_level(options_.log_level)) {
    throw std::invalid_argument(fmt::format("--log-level '{}': expected debug, info, warn or error", options_.log_level));
  }
}

ComponentRunner::~ComponentRunner() {
  if (component_) {
    for (auto& p : component_->ports_) p->close();
  }
  close_system_endpoints();
  component_.reset();
  dds_.reset();
}

void ComponentRunner::open_system_endpoints() {
  DdsOptions o;
  o.domain = options_.domain;
  o.profiles_file = options_.qos_file;
  o.participant_name = options_.name;
  dds_ = std::make_unique<DdsContext>(o);
  system_listener_ = std::make_unique<SystemListener>(wake_);
  status_writer_ = dds_->create_writer(dds_->topic<pliant::system::ComponentStatus>(topics::kStatus), "latched");
  result_writer_ = dds_->create_writer(dds_->topic<pliant::system::TaskResult>(topics::kTaskResult), "latched");
  lifecycle_reader_ = dds_->create_reader(dds_->topic<pliant::system::LifecycleCommand>(topics::kLifecycle),
                                          "reliable", system_listener_.get(), dds::StatusMask::data_available());
  stop_reader_ = dds_->create_reader(dds_->topic<pliant::system::Stop>(topics::kStop), "latched",
                                     system_listener_.get(), dds::StatusMask::data_available());
  if (options_.clock == ClockKind::kSim) {
    auto* topic = dds_->topic<pliant::system::Clock>(topics::kClock);
    // Best effort: every tick supersedes the previous one, so a lost tick costs nothing,
    // while a reliable stream could stall followers behind repairs at thousands of ticks/s.
    if (options_.clock_master) {
      clock_writer_ = dds_->create_writer(topic, "sensor");
    } else {
      clock_listener_ = std::make_unique<ClockListener>(clock_, wake_);
      clock_reader_ = dds_->create_reader(topic, "sensor", clock_listener_.get(), dds::StatusMask::data_available());
    }
  }
}

void ComponentRunner::close_system_endpoints() {
  if (!dds_) return;
  dds_->delete_writer(status_writer_);
  dds_->delete_writer(result_writer_);
  dds_->delete_writer(clock_writer_);
  dds_->delete_reader(lifecycle_reader_);
  dds_->delete_reader(stop_reader_);
  dds_->delete_reader(clock_reader_);
  status_writer_ = result_writer_ = clock_writer_ = nullptr;
  lifecycle_reader_ = stop_reader_ = clock_reader_ = nullptr;
}

void ComponentRunner::publish_status() {
  if (!status_writer_) return;
  pliant::system::ComponentStatus s;
  s.name(options_.name);
  s.type(options_.type);
  s.deployment(options_.deployment);
  s.host(options_.host);
  s.pid(static_cast<int32_t>(::getpid()));
  s.state(state_);
  s.heartbeat(heartbeat_++);
  s.stamp_ns(clock_.now_ns());
  s.wall_ns(Clock::wall_ns());
  std::vector<std::string> unmatched;
  for (const auto& p : component_->ports_) {
    if (p->direction() == PortDirection::kInput && p->is_open() && p->matched() == 0) {
      unmatched.push_back(fmt::format("{} ({})", p->name(), p->topic()));
    }
  }
  published_unmatched_ = unmatched.size();
  s.unmatched_inputs(unmatched);
  s.message(status_message_);
  status_writer_->write(&s);
  next_heartbeat_steady_ns_ = Clock::steady_ns() + kHeartbeatPeriodNs;
}

std::size_t ComponentRunner::unmatched_inputs() const {
  std::size_t n = 0;
  for (const auto& p : component_->ports_) {
    if (p->direction() == PortDirection::kInput && p->is_open() && p->matched() == 0) ++n;
  }
  return n;
}

void ComponentRunner::set_state(LifecycleState state, const std::string& message) {
  const bool changed = state != state_;
  state_ = state;
  if (!message.empty()) status_message_ = message;
  if (changed) component_->log().debug("state -> {}", to_string(state));
  publish_status();
}

void ComponentRunner::fail(const std::string& what) {
  failed_ = true;
  component_->log().error("{}", what);
  set_state(LifecycleState::FAILED, what);
  request_shutdown(what);
}

bool ComponentRunner::configure() {
  if (state_ != LifecycleState::UNCONFIGURED) {
    publish_status();
    return state_ == LifecycleState::INACTIVE || state_ == LifecycleState::ACTIVE;
  }
  try {
    // Parameters: every given value must name a declared parameter and validate.
    for (const auto& [name, text] : options_.params) {
      auto it = std::find_if(component_->parameters_.begin(), component_->parameters_.end(),
                             [&](const ParameterSlot& s) { return s.spec.name == name; });
      if (it == component_->parameters_.end()) {
        throw ConfigureError(fmt::format("unknown parameter '{}' for component type {}", name, options_.type));
      }
      std::string error;
      auto value = it->spec.parse(text, &error);
      if (!value) throw ConfigureError(error);
      it->value = std::move(*value);
    }
    for (const auto& slot : component_->parameters_) {
      std::string error;
      if (!slot.spec.validate(slot.value, &error)) throw ConfigureError(error);
    }
    for (auto& activity : component_->activities_) {
      if (activity.rate_value) {
        activity.rate_hz = std::get<double>(*activity.rate_value);
        if (!(activity.rate_hz > 0)) {
          throw ConfigureError(fmt::format("activity '{}': rate parameter '{}' = {} must be > 0 Hz", activity.name,
                                           activity.rate_parameter, activity.rate_hz));
        }
      }
    }
    for (auto& port : component_->ports_) {
      auto topic = options_.remaps.count(port->name()) ? options_.remaps.at(port->name()) : std::string();
      auto qos = options_.qos.count(port->name()) ? options_.qos.at(port->name()) : std::string();
      port->remap(topic, qos);
    }
    component_->on_configure();
    for (auto& port : component_->ports_) port->open(*dds_, clock_, wake_);
  } catch (const std::exception& e) {
    for (auto& port : component_->ports_) port->close();
    fail(fmt::format("configure failed: {}", e.what()));
    return false;
  }
  set_state(LifecycleState::INACTIVE, "");
  return true;
}

void ComponentRunner::schedule_timers() {
  const std::int64_t now = clock_.now_ns();
  for (auto& a : component_->activities_) {
    if (a.kind != Activity::Kind::kPeriodic) continue;
    a.period_ns = static_cast<std::int64_t>(1e9 / a.rate_hz);
    a.next_due_ns = now + a.period_ns;
  }
}

template <class Activity>
bool ComponentRunner::run_port_activity(PortBase& port, Activity&& activity) {
  try {
    activity();
    return true;
  } catch (const std::exception& e) {
    fail(fmt::format("on-sample activity of port '{}' failed: {}", port.name(), e.what()));
    return false;
  }
}

bool ComponentRunner::activate() {
  if (state_ == LifecycleState::UNCONFIGURED && !configure()) return false;
  if (state_ != LifecycleState::INACTIVE) {
    publish_status();
    return state_ == LifecycleState::ACTIVE;
  }
  try {
    component_->on_activate();
  } catch (const std::exception& e) {
    fail(fmt::format("activate failed: {}", e.what()));
    return false;
  }
  if (options_.clock_master) {
    master_sim_ns_ = clock_.now_ns();
    next_master_tick_steady_ns_ = Clock::steady_ns();
  }
  schedule_timers();
  set_state(LifecycleState::ACTIVE, "");
  component_->log().info("active");
  // Samples that arrived before activation were taken without their callbacks (the executor
  // keeps the newest); hand each port's newest to its callback now, or a latched input
  // published before this activation (a target shape, a contact plan) would never arrive.
  for (auto& port : component_->ports_) {
    if (port->direction() != PortDirection::kInput) continue;
    const bool ok = run_port_activity(*port, [&] {
      if (port->deliver_held()) component_->log().debug("port '{}': delivered the sample held while inactive", port->name());
    });
    if (!ok) return false;
  }
  return true;
}

void ComponentRunner::deactivate() {
  if (state_ != LifecycleState::ACTIVE) return;
  try {
    component_->on_deactivate();
  } catch (const std::exception& e) {
    fail(fmt::format("deactivate failed: {}", e.what()));
    return;
  }
  set_state(LifecycleState::INACTIVE);
}

void ComponentRunner::finalize() {
  if (state_ == LifecycleState::ACTIVE) deactivate();
  if (state_ != LifecycleState::FINALIZED && state_ != LifecycleState::FAILED) {
    try {
      component_->on_finalize();
    } catch (const std::exception& e) {
      failed_ = true;
      status_message_ = fmt::format("finalize failed: {}", e.what());
      component_->log().error("{}", status_message_);
    }
  }
  for (auto& port : component_->ports_) port->close();
  if (state_ != LifecycleState::FAILED) set_state(LifecycleState::FINALIZED);
  // Let the final status (and any task result) reach the launcher before the participant goes.
  if (status_writer_) status_writer_->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(0, 300'000'000));
  if (result_writer_) result_writer_->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(0, 300'000'000));
}

void ComponentRunner::publish_result(bool success, const std::vector<Figure>& figures, const std::string& message) {
  pliant::system::TaskResult r;
  r.header().stamp_ns(clock_.now_ns());
  r.header().seq(result_seq_++);
  r.source(options_.name);
  r.success(success);
  std::vector<pliant::system::Figure> out;
  std::string summary;
  for (const auto& f : figures) {
    pliant::system::Figure x;
    x.name(f.name);
    x.value(f.value);
    x.unit(f.unit);
    out.push_back(x);
    summary += fmt::format(" {}={:.4g}", f.name, f.value);
  }
  r.figures(out);
  r.message(message);
  result_writer_->write(&r);
  component_->log().info("task result: {}{} {}", success ? "success" : "failure", summary, message);
}

void ComponentRunner::request_shutdown(const std::string& why) {
  if (!shutdown_requested_.exchange(true)) shutdown_reason_ = why;
  wake_.notify();
}

void ComponentRunner::on_signal(int signo) {
  signal_received_ = signo;
  request_shutdown(fmt::format("signal {}", signo));
}

void ComponentRunner::dispatch(PortBase& port) {
  // Never block a DDS thread on the component: it may hold Fast DDS locks that the
  // executor needs for its own writes (deadlock). If the executor is busy, it takes the
  // sample itself on its next pass.
  std::unique_lock<std::recursive_mutex> lock(component_mutex_, std::try_to_lock);
  if (!lock.owns_lock() || state_ != LifecycleState::ACTIVE || shutdown_requested_) {
    wake_.notify();  // the executor keeps the newest sample while inactive (deliver_held)
    return;
  }
  run_port_activity(port, [&] { port.drain(true); });
}

void ComponentRunner::handle_lifecycle_commands() {
  pliant::system::LifecycleCommand cmd;
  dds::SampleInfo info;
  while (lifecycle_reader_->take_next_sample(&cmd, &info) == ReturnCode_t::RETCODE_OK) {
    if (!info.valid_data || cmd.target() != options_.name) continue;
    if (!cmd.deployment().empty() && cmd.deployment() != options_.deployment) continue;
    switch (cmd.transition()) {
      case LifecycleTransition::CONFIGURE: configure(); break;
      case LifecycleTransition::ACTIVATE: activate(); break;
      case LifecycleTransition::DEACTIVATE: deactivate(); break;
      case LifecycleTransition::SHUTDOWN: request_shutdown("shutdown requested by the launcher"); break;
    }
  }
}

void ComponentRunner::handle_stop_commands() {
  pliant::system::Stop stop;
  dds::SampleInfo info;
  while (stop_reader_->take_next_sample(&stop, &info) == ReturnCode_t::RETCODE_OK) {
    if (!info.valid_data) continue;
    if (stop.engaged() == component_->stop_engaged_) continue;
    component_->stop_engaged_ = stop.engaged();
    component_->log().warn("stop {} by {}: {}", stop.engaged() ? "engaged" : "released", stop.source(), stop.reason());
    try {
      component_->on_stop(stop.engaged(), stop.reason());
    } catch (const std::exception& e) {
      fail(fmt::format("on_stop failed: {}", e.what()));
    }
  }
}

void ComponentRunner::advance_master_clock() {
  if (!options_.clock_master || state_ != LifecycleState::ACTIVE) return;
  const std::int64_t step_ns = static_cast<std::int64_t>(options_.sim_step_s * 1e9);
  const std::int64_t wall_step_ns = static_cast<std::int64_t>(options_.sim_step_s * 1e9 / options_.real_time_factor);
  const std::int64_t now = Clock::steady_ns();
  // One step per executor pass so that the master's own timers see every step.
  if (now < next_master_tick_steady_ns_) return;
  master_sim_ns_ += step_ns;
  clock_.advance_to(master_sim_ns_);
  pliant::system::Clock c;
  c.ns(master_sim_ns_);
  c.real_time_factor(options_.real_time_factor);
  clock_writer_->write(&c);
  next_master_tick_steady_ns_ += wall_step_ns;
  // Fell far behind (e.g. the machine is loaded): do not burst to catch up.
  if (now - next_master_tick_steady_ns_ > 20 * wall_step_ns) next_master_tick_steady_ns_ = now + wall_step_ns;
}

void ComponentRunner::run_due_timers() {
  if (state_ != LifecycleState::ACTIVE) return;
  for (auto& a : component_->activities_) {
    if (a.kind != Activity::Kind::kPeriodic) continue;
    int fired = 0;
    while (clock_.now_ns() >= a.next_due_ns && state_ == LifecycleState::ACTIVE && !shutdown_requested_) {
      try {
        a.fn();
      } catch (const std::exception& e) {
        fail(fmt::format("activity '{}' failed: {}", a.name, e.what()));
        return;
      }
      a.next_due_ns += a.period_ns;
      // Sim time jumps by whole steps: run every period that fell inside the step (keeps
      // rates exact), but never spiral when the process cannot keep up.
      if (++fired >= 16 || options_.clock == ClockKind::kWall) {
        if (clock_.now_ns() >= a.next_due_ns) {
          ++a.overruns;
          a.next_due_ns = clock_.now_ns() + a.period_ns;
        }
        break;
      }
    }
  }
}

std::int64_t ComponentRunner::next_wall_deadline_ns() const {
  std::int64_t deadline = next_heartbeat_steady_ns_;
  if (state_ == LifecycleState::ACTIVE) {
    if (options_.clock_master) deadline = std::min(deadline, next_master_tick_steady_ns_);
    if (options_.clock == ClockKind::kWall) {
      const std::int64_t wall_now = clock_.now_ns();
      const std::int64_t steady_now = Clock::steady_ns();
      for (const auto& a : component_->activities_) {
        if (a.kind == Activity::Kind::kPeriodic) {
          deadline = std::min(deadline, steady_now + std::max<std::int64_t>(0, a.next_due_ns - wall_now));
        }
      }
    }
  }
  return deadline;
}

int ComponentRunner::run() {
  open_system_endpoints();
  component_->log().debug("started (pid {}, domain {}, clock {})", ::getpid(), options_.domain,
                          options_.clock == ClockKind::kSim ? "sim" : "wall");
  publish_status();
  if (options_.autostart) activate();

  for (auto& port : component_->ports_) {
    if (port->direction() == PortDirection::kInput) port->set_dispatcher([this](PortBase& p) { dispatch(p); });
  }
  while (!shutdown_requested_) {
    const std::uint64_t seen = wake_.generation();
    std::int64_t deadline = 0;
    {
      std::lock_guard<std::recursive_mutex> lock(component_mutex_);
      handle_lifecycle_commands();
      handle_stop_commands();
      for (auto& port : component_->ports_) {
        if (shutdown_requested_) break;
        if (!port->has_pending()) continue;
        run_port_activity(*port, [&] { port->drain(state_ == LifecycleState::ACTIVE && !shutdown_requested_); });
      }
      advance_master_clock();
      run_due_timers();
      // The launcher activates a deployment once every input has a writer: tell it as soon
      // as that changes rather than at the next heartbeat.
      if (Clock::steady_ns() >= next_heartbeat_steady_ns_ || unmatched_inputs() != published_unmatched_) {
        publish_status();
      }
      if (shutdown_requested_) break;
      deadline = next_wall_deadline_ns();
    }
    const auto tp = std::chrono::steady_clock::time_point(std::chrono::nanoseconds(deadline));
    wake_.wait_until(seen, tp);
  }
  std::lock_guard<std::recursive_mutex> lock(component_mutex_);
  if (!failed_) component_->log().info("shutting down ({})", shutdown_reason_);
  finalize();
  return failed_ ? 1 : 0;
}

// ---------------------------------------------------------------------------------------
// Command line and process setup.

namespace {

void usage(const std::string& type, const std::string& description) {
  std::fprintf(stderr,
               "%s — %s\n"
               "usage: %s --describe\n"
               "       %s --name N [--deployment D] [--domain 0..232] [--clock wall|sim]\n"
               "          [--clock-master] [--real-time-factor R] [--sim-step S] [--qos-file F]\n"
               "          [--param name=value]... [--remap port=topic]... [--qos port=profile]...\n"
               "          [--host H] [--log-level debug|info|warn|error] [--autostart]\n",
               type.c_str(), description.c_str(), type.c_str(), type.c_str());
}

std::pair<std::string, std::string> split_assignment(const std::string& flag, const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw std::invalid_argument(fmt::format("{} '{}': expected name=value", flag, text));
  }
  return {text.substr(0, eq), text.substr(eq + 1)};
}

double parse_double_flag(const std::string& flag, const std::string& text) {
  try {
    std::size_t used = 0;
    const double v = std::stod(text, &used);
    if (used != text.size()) throw std::invalid_argument("");
    return v;
  } catch (const std::exception&) {
    throw std::invalid_argument(fmt::format("{} '{}': not a number", flag, text));
  }
}

RunnerOptions parse_command_line(int argc, char** argv, const std::string& type, const std::string& description) {
  RunnerOptions o;
  o.type = type;
  o.description = description;
  char host[256] = {0};
  ::gethostname(host, sizeof host - 1);
  o.host = host;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(fmt::format("{} needs a value", arg));
      return argv[++i];
    };
    if (arg == "--describe") o.describe = true;
    else if (arg == "--name") o.name = value();
    else if (arg == "--deployment") o.deployment = value();
    else if (arg == "--host") o.host = value();
    else if (arg == "--domain") {
      const double d = parse_double_flag(arg, value());
      if (d != static_cast<int>(d) || d < 0 || d > 232) throw std::invalid_argument("--domain: expected 0..232");
      o.domain = static_cast<int>(d);
    } else if (arg == "--clock") {
      const std::string c = value();
      if (c == "wall") o.clock = ClockKind::kWall;
      else if (c == "sim") o.clock = ClockKind::kSim;
      else throw std::invalid_argument(fmt::format("--clock '{}': expected wall or sim", c));
    } else if (arg == "--clock-master") o.clock_master = true;
    else if (arg == "--real-time-factor") {
      o.real_time_factor = parse_double_flag(arg, value());
      if (!(o.real_time_factor > 0)) throw std::invalid_argument("--real-time-factor must be > 0");
    } else if (arg == "--sim-step") {
      o.sim_step_s = parse_double_flag(arg, value());
      if (!(o.sim_step_s > 0)) throw std::invalid_argument("--sim-step must be > 0 s");
    } else if (arg == "--qos-file") o.qos_file = value();
    else if (arg == "--param") o.params.push_back(split_assignment(arg, value()));
    else if (arg == "--remap") o.remaps.insert(split_assignment(arg, value()));
    else if (arg == "--qos") o.qos.insert(split_assignment(arg, value()));
    else if (arg == "--log-level") o.log_level = value();
    else if (arg == "--autostart") o.autostart = true;
    else if (arg == "--help" || arg == "-h") {
      usage(type, description);
      std::exit(0);
    } else {
      throw std::invalid_argument(fmt::format("unknown option '{}'", arg));
    }
  }
  if (o.clock_master && o.clock != ClockKind::kSim) throw std::invalid_argument("--clock-master needs --clock sim");
  return o;
}

nlohmann::json describe(const Component& c, const std::string& type, const std::string& description) {
  nlohmann::json j;
  j["type"] = type;
  j["description"] = description;
  j["ports"] = nlohmann::json::array();
  for (const auto& p : c.ports()) {
    j["ports"].push_back({{"name", p->name()},
                          {"direction", p->direction() == PortDirection::kInput ? "input" : "output"},
                          {"type", p->type_name()},
                          {"topic", p->default_topic()},
                          {"qos", p->default_qos()},
                          {"description", p->description()}});
  }
  j["parameters"] = nlohmann::json::array();
  for (const auto& s : c.parameters()) j["parameters"].push_back(s.spec.to_json());
  j["activities"] = nlohmann::json::array();
  for (const auto& a : c.activities()) {
    nlohmann::json x{{"name", a.name}};
    if (a.kind == Activity::Kind::kPeriodic) {
      x["kind"] = "periodic";
      x["rate_hz"] = a.rate_hz;
      if (!a.rate_parameter.empty()) x["rate_parameter"] = a.rate_parameter;
    } else {
      x["kind"] = "on_sample";
      x["port"] = a.port;
    }
    j["activities"].push_back(x);
  }
  return j;
}

std::atomic<ComponentRunner*> g_runner{nullptr};

}  // namespace

int run_component(int argc, char** argv, const std::string& type, const std::string& description,
                  const ComponentFactory& factory) {
  // Block the stop signals in every thread (DDS threads inherit the mask); one thread
  // receives them with sigwait and turns them into an orderly shutdown.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  RunnerOptions options;
  try {
    options = parse_command_line(argc, argv, type, description);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", type.c_str(), e.what());
    usage(type, description);
    return 2;
  }

  std::unique_ptr<ComponentRunner> runner;
  try {
    runner = std::make_unique<ComponentRunner>(options, factory);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: cannot construct the component: %s\n", type.c_str(), e.what());
    return 2;
  }
  if (options.describe) {
    // Construct only: --describe must work without DDS, a network or a deployment.
    std::cout << describe(runner->component(), type, description).dump(2) << std::endl;
    return 0;
  }
  for (const auto* mapping : {&options.remaps, &options.qos}) {
    for (const auto& [port, value] : *mapping) {
      const auto& ports = runner->component().ports();
      if (std::none_of(ports.begin(), ports.end(), [&](const auto& p) { return p->name() == port; })) {
        std::fprintf(stderr, "%s: unknown port '%s' in --%s %s=%s\n", type.c_str(), port.c_str(),
                     mapping == &options.remaps ? "remap" : "qos", port.c_str(), value.c_str());
        return 2;
      }
    }
  }

  g_runner = runner.get();
  std::thread signal_thread([signals] {
    int signo = 0;
    while (sigwait(&signals, &signo) == 0) {
      ComponentRunner* r = g_runner.load();
      if (!r) return;
      static int count = 0;
      if (++count > 1) _exit(130);  // second signal: the user insists
      r->on_signal(signo);
      // Bounded stop: whatever a hook or DDS does, the process is gone within the bound.
      std::thread([] {
        std::this_thread::sleep_for(std::chrono::seconds(kShutdownBoundSeconds));
        std::fprintf(stderr, "shutdown did not complete within %d s; exiting\n", kShutdownBoundSeconds);
        _exit(124);
      }).detach();
    }
  });
  signal_thread.detach();

  int code = 0;
  try {
    code = runner->run();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "[%s] fatal: %s\n", options.name.c_str(), e.what());
    code = 1;
  }
  g_runner = nullptr;
  runner.reset();
  return code;
}

}  // namespace pliant::runtime
