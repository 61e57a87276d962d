#include "runner.hpp"

#include <dlfcn.h>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fmt/ranges.h>
#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <limits>
#include <set>
#include <thread>

#include "construction.hpp"
#include "dds_env.hpp"
#include "pliant/idl/system_traits.hpp"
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
constexpr std::int64_t kIdleWakeNs = 1'000'000'000;        // executor, when nothing is due
constexpr int kShutdownBoundSeconds = 5;
// dispatch(): inputs taken on the delivering thread after the first, at most (containers).
constexpr int kMaxSameThreadRounds = 64;
// Sim clock (clock.hpp). Free mode: a follower's clock drifts from the master's by at most
// its wall clock's drift over this period (none on one host).
constexpr std::int64_t kFreeReferencePeriodNs = 200'000'000;        // wall
// Lockstep: the grant when no participant has anything due (data-driven deployments).
constexpr std::int64_t kLockstepMaxHorizonNs = 1'000'000'000;       // sim
// A round is resent to those who have not answered (a lost best-effort sample, a late match).
constexpr std::int64_t kLockstepResendNs = lockstep::kResendNs;                // wall
// A participant that answers no round for this long is not waited for until it answers again
// (a killed or hung process must not freeze the deployment).
// The launcher's default heartbeat timeout: a process that slow is judged hung anyway.
constexpr std::int64_t kLockstepTimeoutNs = lockstep::kTimeoutNs;              // wall
// Lockstep follower: a declared long-running activity sends busy notes once it has run this
// long (wall); an undeclared one is named in a warning once it has run kLockstepBusyWarnNs.
constexpr std::int64_t kLockstepBusyNoteAfterNs = 400'000'000;
constexpr std::int64_t kLockstepBusyWarnNs = 3'000'000'000;
// Master: a busy note this old no longer stands for a live follower (the heartbeat sends one
// every 0.5 s): the round is resent again and the timeout counts from that note.
constexpr std::int64_t kLockstepBusyFreshNs = lockstep::kBusyFreshNs;
// Pacing: a lockstep run later than this behind its rtf schedule starts a new schedule
// instead of bursting through the backlog.
constexpr std::int64_t kLockstepMaxLagNs = 100'000'000;             // wall
// Lockstep: the longest the master runs grants in one executor pass (then commands, signals).
constexpr std::int64_t kLockstepMaxPassNs = 20'000'000;             // wall
// Lockstep: rounds of one grant at most (an on-sample loop at one instant never settles).
constexpr std::uint32_t kLockstepMaxRounds = 256;
// Lockstep start gate: the master waits at most this long (wall, from its activation) for the
// joining reply of every participant named by --lockstep-followers before its first grant.
constexpr std::int64_t kLockstepStartGateNs = 5'000'000'000;
// Lockstep: a respawned master waits at most this long for its outputs to be matched.
constexpr std::int64_t kResumeMatchWaitNs = 1'000'000'000;          // wall
// Free mode: a respawned master listens this long for followers ahead of it.
constexpr std::int64_t kFreeResumeWindowNs = 3'000'000'000;         // wall

// Which components' code the calling thread is inside, innermost first: a frame per held
// component lock (executor pass, on-sample delivery). In a container the writer's thread
// delivers to the other components of the process synchronously (Fast DDS's intra-process
// path), so A's timer may write to B whose callback writes back to A: A's own (recursive)
// lock would let A's callback run nested inside A's timer, which a component in its own
// process never sees. dispatch() leaves such a sample to A's executor instead. The chain is
// process-wide: a container hands every module its own slot (ContainedRun::thread_slot), so
// that modules with separate runtime copies see one chain.
struct ReentryFrame {
  const void* runner;
  ReentryFrame* prev;
};
void** local_reentry_slot() {
  static thread_local void* slot = nullptr;
  return &slot;
}
class ReentryScope {
 public:
  ReentryScope(void** slot, const void* runner) : slot_(slot), frame_{runner, static_cast<ReentryFrame*>(*slot)} {
    *slot_ = &frame_;
  }
  ~ReentryScope() { *slot_ = frame_.prev; }
  ReentryScope(const ReentryScope&) = delete;
  ReentryScope& operator=(const ReentryScope&) = delete;
  /// `runner` is inside some outer frame, but is not the innermost one.
  static bool nested_in_other(void** slot, const void* runner) {
    const auto* f = static_cast<const ReentryFrame*>(*slot);
    if (!f || f->runner == runner) return false;
    for (f = f->prev; f; f = f->prev)
      if (f->runner == runner) return true;
    return false;
  }

 private:
  void** slot_;
  ReentryFrame frame_;
};

}  // namespace

// Sim time arrives on a DDS thread. Ticks advance the clock right there and a free-mode
// reference is installed there, so that stamps taken by any thread agree; a lockstep grant is
// handed to the executor, which runs it. Samples of another run (a concurrent launch on the
// domain) are not ours.
class ComponentRunner::ClockListener : public dds::DataReaderListener {
 public:
  explicit ClockListener(ComponentRunner& runner) : r_(runner) {}
  void on_data_available(dds::DataReader* reader) override {
    pliant::system::Clock sample;
    dds::SampleInfo info;
    bool any = false;
    while (reader->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      if (!sample.run_id().empty() && !r_.options_.run_id.empty() && sample.run_id() != r_.options_.run_id) continue;
      if (r_.trace_->on() && sample.mode() == pliant::system::ClockMode::CLOCK_LOCKSTEP)
        r_.trace_->add("rx", sample.grant(), sample.round(), info.source_timestamp.to_ns());
      // A lockstep round this process would run as a no-op is answered here (no wake-up).
      if (r_.take_clock_sample(hub::clock_sample_of(sample))) any = true;
    }
    if (any) r_.wake_.notify();
  }

 private:
  ComponentRunner& r_;
};

// The container's hub hands us its clock samples (on its DDS thread, its lock held).
class ComponentRunner::HubMember final : public hub::ClockMember {
 public:
  explicit HubMember(ComponentRunner& runner) : r_(runner) {}
  void on_clock(const hub::ClockSample& sample) override {
    r_.trace_->add("mrx", sample.grant, sample.round);
    r_.take_clock_sample(sample);
    r_.wake_.notify();
  }
  bool skip_round(const hub::ClockSample& s, std::int64_t next_due_ns, std::uint64_t* outstanding) override {
    // Work outside a round since the member's last reply (a command, a lifecycle hook): its
    // next due instant and its writes are only known once it replied itself.
    if (r_.off_round_work_.load(std::memory_order_acquire)) return false;
    std::uint64_t pending = 0;
    if (s.round == 0) {
      if (next_due_ns <= s.ns) return false;  // a timer is due: the member runs the round
      pending = r_.pending_inputs();          // round 0 delivers nothing: reported, run in round 1
    } else {
      if (r_.clock_.now_ns() < s.ns) return false;  // it has not run this grant's round 0
      if (r_.pending_inputs() > 0) return false;
    }
    r_.clock_samples_received_.fetch_add(1, std::memory_order_relaxed);
    r_.clock_.advance_to(s.ns);
    *outstanding = pending;
    return true;
  }
  bool run_here(const hub::ClockSample& s) override {
    // A component with a declared long-running activity runs its rounds on its own executor:
    // on the hub's thread (the container's DDS receive thread) its computation would stop
    // every sample and command to the container until it ended (clock_test.cpp).
    for (const auto& a : r_.component_->activities_)
      if (a.max_wall_s > 0) return false;
    // The executor's pass holds the component lock: busy, or about to run something of its
    // own (a command, a lifecycle step): it is woken and runs the round itself.
    std::unique_lock<std::recursive_mutex> lock(r_.component_mutex_, std::try_to_lock);
    if (!lock.owns_lock()) return false;
    if (r_.state_ != LifecycleState::ACTIVE || r_.shutdown_requested_ ||
        r_.system_pending_.load(std::memory_order_acquire))
      return false;
    {
      std::lock_guard<std::mutex> g(r_.grant_mutex_);
      if (r_.pending_grant_ || r_.in_round_) return false;  // the executor has a round of its own to run
    }
    ReentryScope inside(r_.reentry_slot(), &r_);
    r_.trace_->add("mhere", s.grant, s.round);
    r_.take_clock_sample(s);
    r_.follow_lockstep();  // runs the round and reports it to the hub (done())
    r_.rounds_run_here_.fetch_add(1, std::memory_order_relaxed);
    // A failure or a stop inside the round is the executor's to finish.
    if (r_.shutdown_requested_ || r_.state_ != LifecycleState::ACTIVE) r_.wake_.notify();
    return true;
  }

 private:
  ComponentRunner& r_;
};

bool ComponentRunner::take_clock_sample(const hub::ClockSample& s) {
  using pliant::system::ClockMode;
  clock_samples_received_.fetch_add(1, std::memory_order_relaxed);
  const auto kind = static_cast<ClockMode>(s.mode);
  const runtime::ClockMode mode = kind == ClockMode::CLOCK_TICKS  ? runtime::ClockMode::kTicks
                                  : kind == ClockMode::CLOCK_FREE ? runtime::ClockMode::kFree
                                                                  : runtime::ClockMode::kLockstep;
  clock_mode_.store(static_cast<int>(mode), std::memory_order_release);
  clock_.set_mode(mode);
  switch (kind) {
    case ClockMode::CLOCK_TICKS: clock_.advance_to(s.ns); break;
    case ClockMode::CLOCK_FREE:
      if (s.real_time_factor > 0) clock_.set_reference(s.ns, s.wall_ns, s.real_time_factor);
      break;
    case ClockMode::CLOCK_LOCKSTEP: {
      const GrantKey key{s.epoch, s.grant, s.round};
      std::lock_guard<std::mutex> lock(grant_mutex_);
      // Through the hub the hub answers idle rounds (skip_round); on our own reader, we do.
      if (!clock_hub_ && answer_idle_round_locked(key, s.ns)) return false;
      pending_grant_ = std::make_pair(key, s.ns);
      break;
    }
  }
  return true;
}

bool ComponentRunner::answer_idle_round_locked(const GrantKey& key, std::int64_t ns) {
  // The executor is in a round, has one queued, did work outside rounds since its reply, or
  // has not run a round of this master yet (joining: follow_lockstep decides where it starts).
  if (lockstep_compat_ || !following_.load(std::memory_order_acquire) || off_round_work_.load(std::memory_order_acquire) ||
      shutdown_requested_ || in_round_ || pending_grant_ || answered_.epoch == 0 || answered_.epoch != key.epoch)
    return false;
  if (key == answered_) {  // a resend: our reply was lost or the master matched late
    write_clock_done(last_done_);
    return true;
  }
  std::uint64_t pending = 0;
  if (key.round == 0) {
    if (last_done_.next_due_ns() <= ns) return false;  // a timer is due
    pending = pending_inputs();
  } else {
    if (clock_.now_ns() < ns || pending_inputs() > 0) return false;
  }
  clock_.advance_to(ns);
  pliant::system::ClockDone d = last_done_;
  d.epoch(key.epoch);
  d.grant(key.grant);
  d.round(key.round);
  d.ns(clock_.now_ns());
  d.delivered(pending);
  write_clock_done(d);
  last_done_ = std::move(d);
  answered_ = key;
  idle_rounds_answered_.fetch_add(1, std::memory_order_relaxed);
  trace_->add("idle", key.grant, key.round, static_cast<std::int64_t>(pending));
  return true;
}

namespace {
/// The container's clock hub, when this runtime runs inside pliant_container with the hub on.
hub::ClockHub* find_container_clock_hub() {
  auto fn = reinterpret_cast<pliant_container_clock_hub_fn>(::dlsym(RTLD_DEFAULT, hub::kClockHubSymbol));
  return fn ? fn() : nullptr;
}
}  // namespace

class ComponentRunner::SystemListener : public dds::DataReaderListener {
 public:
  SystemListener(WakeSignal& wake, std::atomic<bool>& pending) : wake_(wake), pending_(pending) {}
  void on_data_available(dds::DataReader*) override {
    pending_.store(true, std::memory_order_release);
    wake_.notify();
  }

 private:
  WakeSignal& wake_;
  std::atomic<bool>& pending_;
};

// The lockstep master's pliant/clock_done reader: replies are taken on the DDS thread and the
// executor is woken once per round, when the last participant it waits for has answered (or
// for anything else: a join, a leave, a late or foreign reply), not once per reply.
// PLIANT_LOCKSTEP_TRACE: "exp" (round opened, a = participants waited for), "drx" (a reply
// to it taken here, on the DDS thread: a = its source timestamp, b = still waited for; 0 is
// the wake-up) and "dro" (any other reply, which wakes at once) tell a reply delivered late
// from an executor woken late (tests/bench/lockstep_slow_grants.py).
class ComponentRunner::DoneListener : public dds::DataReaderListener {
 public:
  struct Reply {
    pliant::system::ClockDone done;
    std::int64_t source_ns = 0;
  };
  /// `every_reply`: wake for each reply (PLIANT_LOCKSTEP_COMPAT, for benchmarks).
  DoneListener(WakeSignal& wake, bool every_reply, trace::LockstepTrace& trace)
      : wake_(wake), every_reply_(every_reply), trace_(trace) {}
  void on_data_available(dds::DataReader* reader) override {
    bool wake = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      Reply r;
      dds::SampleInfo info;
      while (reader->take_next_sample(&r.done, &info) == ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data) continue;
        r.source_ns = info.source_timestamp.to_ns();
        if (r.done.round() & hub::kBusyRoundFlag) {
          // A busy note (clock_hub.hpp): not a reply. No wake-up: while a round waits, the
          // executor looks at least once per resend period.
          trace_.add("dbusy", r.done.grant(), r.done.round() & ~hub::kBusyRoundFlag, r.source_ns,
                     static_cast<std::int64_t>(waiting_.size()));
          inbox_.push_back(std::move(r));
          continue;
        }
        const GrantKey key{r.done.epoch(), r.done.grant(), r.done.round()};
        const auto it = waiting_.find(r.done.name());
        if (key == expected_ && it != waiting_.end() && r.done.active()) {
          waiting_.erase(it);
          if (waiting_.empty() || every_reply_) wake = true;
          trace_.add("drx", key.grant, key.round, r.source_ns, static_cast<std::int64_t>(waiting_.size()));
        } else {
          wake = true;
          trace_.add("dro", key.grant, key.round, r.source_ns, static_cast<std::int64_t>(waiting_.size()));
        }
        inbox_.push_back(std::move(r));
      }
    }
    if (wake) wake_.notify();
  }
  /// The executor opens round `key` and waits for `names`.
  void expect(const GrantKey& key, std::set<std::string> names) {
    std::lock_guard<std::mutex> lock(mutex_);
    expected_ = key;
    waiting_ = std::move(names);
    trace_.add("exp", key.grant, key.round, static_cast<std::int64_t>(waiting_.size()));
  }
  /// Every reply taken since the last call, in arrival order.
  std::vector<Reply> take() {
    std::vector<Reply> out;
    std::lock_guard<std::mutex> lock(mutex_);
    out.swap(inbox_);
    return out;
  }

 private:
  WakeSignal& wake_;
  const bool every_reply_;
  trace::LockstepTrace& trace_;
  std::mutex mutex_;
  std::vector<Reply> inbox_;
  GrantKey expected_;
  std::set<std::string> waiting_;
};

ComponentRunner::ComponentRunner(RunnerOptions options, const std::function<std::unique_ptr<Component>()>& factory)
    : options_(std::move(options)), clock_(options_.clock, options_.clock_mode) {
  clock_mode_ = static_cast<int>(options_.clock_mode);
  if (options_.name.empty()) options_.name = options_.type;
  trace_ = std::make_unique<trace::LockstepTrace>(options_.name);
  if (const char* compat = std::getenv("PLIANT_LOCKSTEP_COMPAT"); compat && *compat && std::string(compat) != "0") {
    // 1: the protocol before aece1ea; 2: aece1ea's (before the counts of deliveries and the
    // master's own last delivery); benchmarks compare them in one build.
    if (std::string(compat) == "2") lockstep_deliveries_ = false;
    else lockstep_compat_ = true, lockstep_deliveries_ = false;
  }
  start_wall_ns_ = Clock::wall_ns();
  auto& ctx = detail::construction_context();
  ctx.name = options_.name;
  ctx.clock = &clock_;
  component_ = factory();
  component_->host_ = this;
  if (!options_.log_level.empty() && !component_->logger_->set_level(options_.log_level)) {
    throw std::invalid_argument(fmt::format("--log-level '{}': expected debug, info, warn or error", options_.log_level));
  }
  for (auto& port : component_->ports_) {
    port->set_fault_handler([this](const PortBase& p, PortFault kind, const std::string& detail, bool first) {
      on_port_fault(p, kind, detail, first);
    });
    if (port->direction() == PortDirection::kOutput) port->set_publish_gate(&outputs_open_);
  }
}

ComponentRunner::~ComponentRunner() {
  stop_heartbeat();
  if (component_) {
    for (auto& p : component_->ports_) p->close();
  }
  close_system_endpoints();
  component_.reset();
  own_dds_.reset();
  dds_ = nullptr;
}

pliant::system::LifecycleState ComponentRunner::state() const {
  std::lock_guard<std::mutex> lock(status_mutex_);
  return state_;
}

std::uint32_t ComponentRunner::shm_segment_size() const {
  if (const std::optional<std::uint32_t> from_env = shm_segment_size_from_env()) return *from_env;
  // Only what this process writes occupies its segment; the system endpoints' samples (status,
  // parameters, clock) are a few hundred bytes.
  std::size_t largest = 0;
  for (const auto& port : component_->ports_) largest = std::max(largest, port->max_sample_bytes());
  return shm_segment_for_outputs(largest);
}

void ComponentRunner::open_system_endpoints() {
  if (options_.shared_dds) {
    dds_ = options_.shared_dds;
  } else {
    DdsOptions o;
    o.domain = options_.domain;
    o.profiles_file = options_.qos_file;
    o.participant_name = options_.name;
    o.shm_segment_size = shm_segment_size();
    // Under a discovery server ($ROS_DISCOVERY_SERVER, set by `pliant launch --discovery-server`)
    // a component learns only the endpoints matching its own.
    o.env_discovery_role = "client";
    own_dds_ = std::make_unique<DdsContext>(o);
    dds_ = own_dds_.get();
  }
  system_listener_ = std::make_unique<SystemListener>(wake_, system_pending_);
  status_writer_ = dds_->create_writer(dds_->topic<pliant::system::ComponentStatus>(topics::kStatus), "latched");
  result_writer_ = dds_->create_writer(dds_->topic<pliant::system::TaskResult>(topics::kTaskResult), "latched");
  lifecycle_reader_ = dds_->create_reader(dds_->topic<pliant::system::LifecycleCommand>(topics::kLifecycle),
                                          "reliable", system_listener_.get(), dds::StatusMask::data_available());
  stop_reader_ = dds_->create_reader(dds_->topic<pliant::system::Stop>(topics::kStop), "latched",
                                     system_listener_.get(), dds::StatusMask::data_available());
  parameter_reader_ = dds_->create_reader(dds_->topic<pliant::system::ParameterRequest>(topics::kParameterRequest),
                                          "reliable", system_listener_.get(), dds::StatusMask::data_available());
  parameter_writer_ =
      dds_->create_writer(dds_->topic<pliant::system::ParameterReply>(topics::kParameterReply), "reliable");
  if (options_.clock == ClockKind::kSim) {
    auto* topic = dds_->topic<pliant::system::Clock>(topics::kClock);
    auto* done_topic = dds_->topic<pliant::system::ClockDone>(topics::kClockDone);
    // Best effort: a tick or a free-mode reference supersedes the previous one, and a
    // lockstep master resends the current grant round until everyone answered, so a lost
    // sample costs a resend, while a reliable stream could stall followers behind repairs.
    if (options_.clock_master) {
      clock_writer_ = dds_->create_writer(topic, "sensor");
      // Latched: a (respawned) master gets each follower's newest reply, hence its time.
      done_listener_ = std::make_unique<DoneListener>(wake_, lockstep_compat_, *trace_);
      clock_done_reader_ = dds_->create_reader(done_topic, "latched", done_listener_.get(),
                                               dds::StatusMask::data_available());
      peer_status_reader_ = dds_->create_reader(dds_->topic<pliant::system::ComponentStatus>(topics::kStatus),
                                                "latched", nullptr, dds::StatusMask::none());
    } else {
      // In a container the container follows the clock once for all its members (clock_hub.hpp).
      if (options_.shared_dds) clock_hub_ = find_container_clock_hub();
      if (clock_hub_) {
        hub_member_ = std::make_unique<HubMember>(*this);
        if (!clock_hub_->join(hub_member_.get(), options_.name.c_str(), options_.run_id.c_str())) clock_hub_ = nullptr;
      }
      if (!clock_hub_) {
        clock_listener_ = std::make_unique<ClockListener>(*this);
        clock_reader_ = dds_->create_reader(topic, "sensor", clock_listener_.get(), dds::StatusMask::data_available());
        clock_done_writer_ = dds_->create_writer(done_topic, "latched");
      }
    }
  }
}

void ComponentRunner::close_system_endpoints() {
  if (!dds_) return;
  if (clock_hub_) {
    clock_hub_->leave(hub_member_.get());  // it never calls us again
    clock_hub_ = nullptr;
  }
  dds_->delete_writer(status_writer_);
  dds_->delete_writer(result_writer_);
  dds_->delete_writer(clock_writer_);
  dds_->delete_writer(clock_done_writer_);
  dds_->delete_reader(clock_done_reader_);
  dds_->delete_reader(peer_status_reader_);
  clock_done_writer_ = nullptr;
  clock_done_reader_ = peer_status_reader_ = nullptr;
  dds_->delete_writer(parameter_writer_);
  dds_->delete_reader(lifecycle_reader_);
  dds_->delete_reader(stop_reader_);
  dds_->delete_reader(clock_reader_);
  dds_->delete_reader(parameter_reader_);
  status_writer_ = result_writer_ = clock_writer_ = parameter_writer_ = nullptr;
  lifecycle_reader_ = stop_reader_ = clock_reader_ = parameter_reader_ = nullptr;
}

void ComponentRunner::publish_status() {
  std::lock_guard<std::mutex> lock(status_mutex_);
  publish_status_locked();
}

void ComponentRunner::publish_status_locked() {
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
  s.run_id(options_.run_id);
  s.timer_overruns(timer_overruns_.load());
  std::vector<std::string> unmatched;
  std::vector<pliant::system::PortFaults> faults;
  for (const auto& p : component_->ports_) {
    if (p->direction() == PortDirection::kInput && p->is_open() && p->matched() == 0) {
      unmatched.push_back(fmt::format("{} ({})", p->name(), p->topic()));
    }
    if (const int want = expected_readers(*p); want > 0 && p->matched() < want) {
      unmatched.push_back(fmt::format("{} ({}, {} of {} readers)", p->name(), p->topic(), p->matched(), want));
    }
    const PortFaultCounts f = p->faults();
    if (!f.any()) continue;
    pliant::system::PortFaults x;
    x.port(p->name());
    x.topic(p->topic());
    x.incompatible_qos(f.incompatible_qos);
    x.samples_lost(f.samples_lost);
    x.samples_rejected(f.samples_rejected);
    x.deadlines_missed(f.deadlines_missed);
    x.write_failures(f.write_failures);
    x.last_fault(f.last_fault);
    faults.push_back(std::move(x));
  }
  published_unmatched_ = unmatched.size();
  s.unmatched_inputs(unmatched);
  s.port_faults(faults);
  s.message(status_message_);
  if (!status_writer_->write(&s) && worth_logging(++status_write_failures_)) {
    component_->log().warn("status write failed on {} ({} so far): the launcher may judge this process hung",
                           topics::kStatus, status_write_failures_);
  }
  next_heartbeat_steady_ns_ = Clock::steady_ns() + kHeartbeatPeriodNs;
}

void ComponentRunner::request_status() {
  {
    std::lock_guard<std::mutex> lock(heartbeat_wake_mutex_);
    status_requested_ = true;
  }
  status_cv_.notify_one();
}

void ComponentRunner::heartbeat_loop() {
  std::int64_t due = Clock::steady_ns() + kHeartbeatPeriodNs;
  for (;;) {
    bool requested = false;
    {
      std::unique_lock<std::mutex> lock(heartbeat_wake_mutex_);
      status_cv_.wait_until(lock, std::chrono::steady_clock::time_point(std::chrono::nanoseconds(due)),
                            [&] { return heartbeat_stop_ || status_requested_; });
      if (heartbeat_stop_) return;
      requested = status_requested_;
      status_requested_ = false;
    }
    report_long_activity();
    std::lock_guard<std::mutex> lock(status_mutex_);
    // Any status sample (a state change on the executor too) restarts the period.
    if (requested || Clock::steady_ns() >= next_heartbeat_steady_ns_) publish_status_locked();
    due = next_heartbeat_steady_ns_;
  }
}

void ComponentRunner::report_long_activity() {
  if (options_.clock != ClockKind::kSim || options_.clock_master || !lockstep() ||
      !following_.load(std::memory_order_acquire))
    return;
  const Activity* a = watch_.running.load(std::memory_order_acquire);
  if (!a) return;
  const std::int64_t since = watch_.since_steady_ns.load(std::memory_order_relaxed);
  const std::int64_t ran = Clock::steady_ns() - since;
  GrantKey key;
  {
    std::lock_guard<std::mutex> lock(grant_mutex_);
    if (!in_round_) return;  // not inside a round: nobody waits for this run
    key = running_round_;
  }
  if (long_run_.activity != a || long_run_.since != since) long_run_ = LongRun{a, since};
  const double ran_s = static_cast<double>(ran) * 1e-9;
  if (a->max_wall_s <= 0) {
    if (ran >= kLockstepBusyWarnNs && !long_run_.warned) {
      long_run_.warned = true;
      component_->log().warn("activity '{}' has run {:.1f} s wall inside lockstep grant {} round {}: the clock master "
                             "goes on without this component after {} s; a computation that may take this long "
                             "should be declared long-running (Component::declare_long_running)",
                             a->name, ran_s, key.grant, key.round, kLockstepTimeoutNs / 1'000'000'000);
    }
    return;
  }
  if (ran > static_cast<std::int64_t>(a->max_wall_s * 1e9)) {
    if (!long_run_.past) {
      long_run_.past = true;
      component_->log().warn("activity '{}' has run {:.1f} s wall, past the {:g} s it was declared for: no more busy "
                             "notes, the clock master goes on without this component {} s after the last one",
                             a->name, ran_s, a->max_wall_s, kLockstepTimeoutNs / 1'000'000'000);
    }
    return;
  }
  if (ran < kLockstepBusyNoteAfterNs) return;
  if (clock_hub_) {
    hub::DoneReport r;
    r.epoch = key.epoch;
    r.grant = key.grant;
    r.round = key.round;
    r.active = true;
    clock_hub_->busy(hub_member_.get(), r);
  } else {
    std::lock_guard<std::mutex> lock(grant_mutex_);
    // Still in that round (its reply not written): a note never follows the reply it precedes.
    if (!in_round_ || !(running_round_ == key)) return;
    pliant::system::ClockDone note;
    note.name(options_.name);
    note.run_id(options_.run_id);
    note.epoch(key.epoch);
    note.grant(key.grant);
    note.round(key.round | hub::kBusyRoundFlag);
    note.delivered(0);
    note.active(true);
    note.ns(clock_.now_ns());
    note.next_due_ns(last_done_.next_due_ns());
    if (clock_done_writer_ && !clock_done_writer_->write(&note) && worth_logging(++clock_write_failures_))
      component_->log().warn("busy note write failed on {} ({} so far)", topics::kClockDone, clock_write_failures_);
  }
  busy_notes_sent_.fetch_add(1, std::memory_order_relaxed);
  trace_->add("busy", key.grant, key.round, ran);
  if (!long_run_.held) {
    long_run_.held = true;
    component_->log().info("activity '{}' runs long ({:.1f} s so far, declared for up to {:g} s): the lockstep clock "
                           "waits for it (busy notes to the master)",
                           a->name, ran_s, a->max_wall_s);
  }
}

const Activity* ComponentRunner::on_sample_activity(const PortBase& port) const {
  for (const auto& a : component_->activities_)
    if (a.kind == Activity::Kind::kOnSample && a.port == port.name()) return &a;
  return nullptr;
}

void ComponentRunner::stop_heartbeat() {
  {
    std::lock_guard<std::mutex> lock(heartbeat_wake_mutex_);
    heartbeat_stop_ = true;
  }
  status_cv_.notify_one();
  if (heartbeat_thread_.joinable()) heartbeat_thread_.join();
}

std::size_t ComponentRunner::unmatched_inputs() const {
  std::size_t n = 0;
  for (const auto& p : component_->ports_) {
    if (p->direction() == PortDirection::kInput && p->is_open() && p->matched() == 0) ++n;
    if (const int want = expected_readers(*p); want > 0 && p->matched() < want) ++n;
  }
  return n;
}

int ComponentRunner::expected_readers(const PortBase& p) const {
  if (p.direction() != PortDirection::kOutput || !p.is_open()) return 0;
  const auto it = options_.expected_readers.find(p.name());
  return it == options_.expected_readers.end() ? 0 : std::atoi(it->second.c_str());
}

void ComponentRunner::set_state(LifecycleState state, const std::string& message) {
  std::lock_guard<std::mutex> lock(status_mutex_);
  const bool changed = state != state_;
  state_ = state;
  if (!message.empty()) status_message_ = message;
  if (changed) component_->log().debug("state -> {}", to_string(state));
  update_output_gate();
  publish_status_locked();
}

void ComponentRunner::update_output_gate() {
  outputs_open_.store(state_ == LifecycleState::ACTIVE || hook_depth_ > 0, std::memory_order_release);
}

template <class Hook>
void ComponentRunner::run_hook(Hook&& hook) {
  struct Scope {
    ComponentRunner& r;
    explicit Scope(ComponentRunner& runner) : r(runner) {
      ++r.hook_depth_;
      r.update_output_gate();
    }
    ~Scope() {
      --r.hook_depth_;
      r.update_output_gate();
    }
  } scope(*this);
  hook();
}

void ComponentRunner::on_port_fault(const PortBase& port, PortFault kind, const std::string& detail, bool first) {
  if (!first) return;  // counted by the port; shown in every status from now on
  if (kind == PortFault::kNotPublished) {
    component_->log().info("output '{}': {}; further ones are counted only", port.name(), detail);
    return;
  }
  if (kind == PortFault::kOversizeForSegment) {
    component_->log().warn("output '{}': {} (reported once)", port.name(), detail);
    return;
  }
  component_->log().warn("{} '{}': {}; further {} are counted in the status (pliant ps)",
                         port.direction() == PortDirection::kInput ? "input" : "output", port.name(), detail,
                         to_string(kind));
  request_status();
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
  {
    // The heartbeat keeps flowing while on_configure() runs (it may take long: a calibration,
    // a model load); the message says why the state has not moved yet.
    std::lock_guard<std::mutex> lock(status_mutex_);
    status_message_ = "configuring";
    publish_status_locked();
  }
  auto close_ports = [&] {
    std::lock_guard<std::mutex> lock(status_mutex_);
    for (auto& port : component_->ports_) port->close();
  };
  try {
    // Parameters: every given value must name a declared parameter and validate.
    detail::apply_parameters(component_->parameters_, component_->activities_, options_.params, options_.type);
    {
      std::lock_guard<std::mutex> lock(status_mutex_);
      for (auto& port : component_->ports_) {
        auto topic = options_.remaps.count(port->name()) ? options_.remaps.at(port->name()) : std::string();
        auto qos = options_.qos.count(port->name()) ? options_.qos.at(port->name()) : std::string();
        port->remap(topic, qos);
      }
    }
    component_->on_configure();
    std::lock_guard<std::mutex> lock(status_mutex_);
    for (auto& port : component_->ports_) port->open(*dds_, clock_, wake_);
  } catch (const std::exception& e) {
    close_ports();
    {
      std::lock_guard<std::mutex> lock(status_mutex_);
      status_message_.clear();
    }
    fail(fmt::format("configure failed: {}", e.what()));
    return false;
  }
  {
    std::lock_guard<std::mutex> lock(status_mutex_);
    if (status_message_ == "configuring") status_message_.clear();
  }
  set_state(LifecycleState::INACTIVE, "");
  return true;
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
    run_hook([&] { component_->on_activate(); });
  } catch (const std::exception& e) {
    fail(fmt::format("activate failed: {}", e.what()));
    return false;
  }
  active_since_steady_ns_ = Clock::steady_ns();
  if (options_.clock_master) {
    // A respawned master: the followers hold the deployment's time; continue from it.
    const std::int64_t held = followers_time_ns();
    if (held > clock_.now_ns()) {
      clock_.advance_to(held);
      component_->log().info("sim time resumes at {:.3f} s, the followers' clock (a master restarted mid-run)",
                             static_cast<double>(held) * 1e-9);
    }
    master_sim_ns_ = clock_.now_ns();
    next_master_tick_steady_ns_ = Clock::steady_ns();
    pace_steady_ns_ = Clock::steady_ns();
    pace_sim_ns_ = clock_.now_ns();
    if (options_.clock_mode == ClockMode::kFree) {
      // The master's own clock does not extrapolate the reference: it follows it only as far
      // as the master's activities have run (run_free_master_timers).
      free_pace_.ref_sim_ns = clock_.now_ns();
      free_pace_.ref_wall_ns = Clock::wall_ns();
      free_pace_.rate = options_.real_time_factor;
    }
    if (options_.clock_mode == ClockMode::kLockstep) {
      // Replies of an earlier incarnation of this master carry its epoch: a new one is never equal.
      epoch_ = (static_cast<std::uint64_t>(Clock::wall_ns()) << 16) ^ static_cast<std::uint64_t>(::getpid());
      current_ = GrantKey{epoch_, 0, 0};
      round_open_ = false;
      start_gate_open_ = false;
      grant_ns_ = clock_.now_ns();
    }
  }
  detail::schedule_timers(component_->activities_, clock_.now_ns());
  set_state(LifecycleState::ACTIVE, "");
  component_->log().info("active");
  if (options_.clock == ClockKind::kSim && !options_.clock_master) {
    send_clock_done(GrantKey{}, true);  // joins the lockstep set; tells a new master our time
    following_.store(true, std::memory_order_release);
  }
  // Samples that arrived before activation were taken without their callbacks (the executor
  // keeps the newest); each port's newest goes to its callback, or a latched input published
  // before this activation (a target shape, a contact plan) would never arrive. A lockstep
  // follower hands them over in its first grant round instead: only then does its clock have
  // the run's time. One respawned into a run under way stands at 0 until that grant, and a
  // callback run now would take a sample stamped seconds ahead and write its answer stamped 0
  // (clock_test.cpp ClockLockstep.KilledFollowerRejoinsAtTheRunsTime).
  if (lockstep() && !options_.clock_master) {
    held_inputs_due_ = true;
    return true;
  }
  return deliver_held_inputs();
}

bool ComponentRunner::deliver_held_inputs() {
  held_inputs_due_ = false;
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
  if (state_ != LifecycleState::ACTIVE) {
    publish_status();
    return;
  }
  try {
    run_hook([&] { component_->on_deactivate(); });
  } catch (const std::exception& e) {
    fail(fmt::format("deactivate failed: {}", e.what()));
    return;
  }
  set_state(LifecycleState::INACTIVE);
  if (options_.clock == ClockKind::kSim && !options_.clock_master) {
    following_.store(false, std::memory_order_release);
    GrantKey last;
    {
      std::lock_guard<std::mutex> lock(grant_mutex_);
      last = answered_;
    }
    send_clock_done(last, false);
  }
  if (!shutdown_requested_) component_->log().info("inactive: activities, on-sample callbacks and outputs paused");
}

void ComponentRunner::finalize() {
  if (options_.clock == ClockKind::kSim && active_since_steady_ns_ > 0) {
    // Read by tests/bench/clock_bench: the clock's traffic per process.
    const double wall_s = static_cast<double>(Clock::steady_ns() - active_since_steady_ns_) * 1e-9;
    if (options_.clock_master) {
      component_->log().info("clock master ({}): sent {} clock samples over {:.2f} s wall, sim time {:.3f} s "
                             "(achieved rtf {:.2f}); {} grants in {} rounds ({:.2f} per grant, {:.0f} us wall per "
                             "round, {} executor wake-ups in rounds, {} instants settled by the master's own "
                             "delivery, {} rounds held past 5 s by busy notes), {} participants not waited for; "
                             "lockstep participants: {}",
                             to_string(options_.clock_mode), clock_samples_sent_, wall_s, clock_.now_s(),
                             wall_s > 0 ? clock_.now_s() / wall_s : 0.0, grants_, rounds_,
                             grants_ > 0 ? static_cast<double>(rounds_) / static_cast<double>(grants_) : 0.0,
                             rounds_ > 0 ? wall_s * 1e6 / static_cast<double>(rounds_) : 0.0, master_wakes_,
                             local_settles_, busy_holds_, lockstep_exclusions_, members_.size());
    } else {
      const std::uint64_t n = clock_samples_received_.load();
      const std::uint64_t idle = idle_rounds_answered_.load();
      component_->log().info("clock follower ({}): received {} clock samples over {:.2f} s wall ({:.1f}/s), "
                             "sent {} replies{}; {} busy notes",
                             to_string(clock_mode()), n, wall_s, wall_s > 0 ? static_cast<double>(n) / wall_s : 0.0,
                             clock_dones_sent_ + idle,
                             clock_hub_ ? fmt::format(" (through the container's clock hub; {} rounds run on its thread)",
                                                      rounds_run_here_.load())
                                        : fmt::format(" ({} idle rounds answered without waking the executor)", idle),
                             busy_notes_sent_.load());
    }
  }
  if (state_ == LifecycleState::ACTIVE) deactivate();
  if (state_ != LifecycleState::FINALIZED && state_ != LifecycleState::FAILED) {
    try {
      run_hook([&] { component_->on_finalize(); });
    } catch (const std::exception& e) {
      failed_ = true;
      std::lock_guard<std::mutex> lock(status_mutex_);
      status_message_ = fmt::format("finalize failed: {}", e.what());
      component_->log().error("{}", status_message_);
    }
  }
  {
    std::lock_guard<std::mutex> lock(status_mutex_);
    for (auto& port : component_->ports_) port->close();
  }
  if (state_ != LifecycleState::FAILED) set_state(LifecycleState::FINALIZED);
  else publish_status();
  // Let the final status and any task result reach their readers (the launcher, a recorder)
  // before the participant goes: a sample still unacknowledged when its writer is deleted is
  // lost for a reader that has not taken it yet. The result gets up to 2 s (seen: a recorder
  // under load 20 had not acknowledged it after 300 ms and the recording lacked the result);
  // the launcher's SIGINT grace is 3 s. Both return at once when every reader has acknowledged.
  if (status_writer_) status_writer_->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(0, 300'000'000));
  if (result_writer_ && result_seq_ > 0 && options_.expect_result_readers > 0) {
    // The recorder of `launch --record` discovers the result's topic while the deployment runs;
    // a result written before its reader matched reaches it on the match (latched), if this
    // writer still exists then (seen: a run recorded without its result, CI 2026-12-21).
    const std::int64_t until = Clock::steady_ns() + 2'000'000'000;
    dds::PublicationMatchedStatus matched;
    while (result_writer_->get_publication_matched_status(matched) == ReturnCode_t::RETCODE_OK &&
           matched.current_count < options_.expect_result_readers && Clock::steady_ns() < until)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  if (result_writer_) result_writer_->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(2, 0));
}

void ComponentRunner::publish_result(bool success, const std::vector<Figure>& figures, const std::string& message) {
  pliant::system::TaskResult r;
  r.header().stamp_ns(clock_.now_ns());
  r.header().seq(result_seq_++);
  r.source(options_.name);
  r.success(success);
  r.run_id(options_.run_id);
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
  // The result is latched: once a write succeeds, a launcher that joins later still gets it.
  // A refused write is retried a bounded number of times; after that the loss is reported
  // in the status, so the launcher can say "result lost" instead of timing out.
  constexpr int kTries = 5;
  constexpr auto kRetryDelay = std::chrono::milliseconds(250);
  bool written = false;
  const char* injected = "";
  for (int attempt = 1; attempt <= kTries && !written; ++attempt) {
    if (options_.inject_result_write_failures > 0) {
      --options_.inject_result_write_failures;
      injected = " [injected: PLIANT_INJECT_RESULT_WRITE_FAILURES]";
    } else {
      written = result_writer_->write(&r);
    }
    if (!written && attempt < kTries) {
      component_->log().warn("task result write failed on {} (try {}/{}){}; retrying", topics::kTaskResult, attempt,
                             kTries, injected);
      std::this_thread::sleep_for(kRetryDelay);
    }
  }
  if (!written) {
    const std::string why =
        fmt::format("result lost: DDS refused the task result on {} {} times over {} ms ({}{} {}){}", topics::kTaskResult,
                    kTries, (kTries - 1) * kRetryDelay.count(), success ? "success" : "failure", summary, message,
                    injected);
    component_->log().error("{}", why);
    std::lock_guard<std::mutex> lock(status_mutex_);
    status_message_ = why;
    publish_status_locked();
    return;
  }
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
  // Lockstep: samples reach callbacks only inside a grant round (the executor drains them
  // there), never at whatever sim time they happen to arrive.
  if (lockstep() && state_ == LifecycleState::ACTIVE) return;
  void** slot = reentry_slot();
  if (ReentryScope::nested_in_other(slot, this)) {
    // A sample from a component this one is calling into, on this thread: this component's
    // own frame further out (a dispatch below, or an executor pass) takes it when the call
    // returns (the port is pending), without waking the executor thread.
    return;
  }
  std::unique_lock<std::recursive_mutex> lock(component_mutex_, std::try_to_lock);
  if (!lock.owns_lock() || state_ != LifecycleState::ACTIVE || shutdown_requested_) {
    wake_.notify();  // the executor keeps the newest sample while inactive (deliver_held)
    return;
  }
  ReentryScope inside(slot, this);
  if (!run_port_activity(port, [&] { port.drain(true); })) return;
  // Samples that reached this component while it was calling into others (a reply from the
  // component it wrote to, left pending above) are taken here, on this thread, rather than
  // after a hop to the executor; bounded, so a ping-pong does not hold the lock for ever.
  for (int round = 0; round < kMaxSameThreadRounds; ++round) {
    if (shutdown_requested_ || state_ != LifecycleState::ACTIVE) break;
    PortBase* next = nullptr;
    for (auto& p : component_->ports_) {
      if (p->direction() == PortDirection::kInput && p->has_pending()) {
        next = p.get();
        break;
      }
    }
    if (!next || !run_port_activity(*next, [&] { next->drain(true); })) return;
  }
  for (auto& p : component_->ports_) {
    if (p->direction() == PortDirection::kInput && p->has_pending()) return wake_.notify();  // the rest: executor
  }
}

namespace {
const char* transition_name(LifecycleTransition t) {
  switch (t) {
    case LifecycleTransition::CONFIGURE: return "configure";
    case LifecycleTransition::ACTIVATE: return "activate";
    case LifecycleTransition::DEACTIVATE: return "deactivate";
    case LifecycleTransition::SHUTDOWN: return "shutdown";
  }
  return "?";
}
}  // namespace

void ComponentRunner::handle_lifecycle_commands() {
  pliant::system::LifecycleCommand cmd;
  dds::SampleInfo info;
  while (lifecycle_reader_->take_next_sample(&cmd, &info) == ReturnCode_t::RETCODE_OK) {
    if (!info.valid_data || cmd.target() != options_.name) continue;
    if (!cmd.deployment().empty() && cmd.deployment() != options_.deployment) continue;
    const std::string source = cmd.source().empty() ? "an unnamed sender" : cmd.source();
    if (!cmd.run_id().empty() && cmd.run_id() != options_.run_id) {
      component_->log().info("ignoring lifecycle {} from {} for run '{}': this is run '{}'",
                             transition_name(cmd.transition()), source, cmd.run_id(), options_.run_id);
      continue;
    }
    if (source != "launcher") component_->log().info("lifecycle {} requested by {}", transition_name(cmd.transition()), source);
    switch (cmd.transition()) {
      case LifecycleTransition::CONFIGURE: configure(); break;
      case LifecycleTransition::ACTIVATE: activate(); break;
      case LifecycleTransition::DEACTIVATE: deactivate(); break;
      case LifecycleTransition::SHUTDOWN: request_shutdown(fmt::format("shutdown requested by {}", source)); break;
    }
    if (shutdown_requested_) return;
  }
}

void ComponentRunner::handle_stop_commands() {
  pliant::system::Stop stop;
  dds::SampleInfo info;
  while (stop_reader_->take_next_sample(&stop, &info) == ReturnCode_t::RETCODE_OK) {
    if (!info.valid_data) continue;
    // Addressing: "" is every deployment / every run. A stop for another deployment or another
    // run of this one (pliant/stop is latched: it may be an earlier run's) is not ours.
    if (!stop.deployment().empty() && stop.deployment() != options_.deployment) continue;
    if (!stop.run_id().empty() && stop.run_id() != options_.run_id) {
      component_->log().info("ignoring a stop from {} for run '{}': this is run '{}'", stop.source(), stop.run_id(),
                             options_.run_id);
      continue;
    }
    if (stop.engaged() != component_->stop_engaged_) {
      component_->stop_engaged_ = stop.engaged();
      component_->log().warn("stop {} by {}: {}", stop.engaged() ? "engaged" : "released", stop.source(), stop.reason());
      try {
        run_hook([&] { component_->on_stop(stop.engaged(), stop.reason()); });
      } catch (const std::exception& e) {
        fail(fmt::format("on_stop failed: {}", e.what()));
        return;
      }
    }
    if (!stop.shutdown()) continue;
    // A latched shutdown published before this process started was meant for the processes
    // running then (e.g. the previous run, when the stop did not name a run id).
    if (info.source_timestamp.to_ns() < start_wall_ns_) {
      component_->log().info("ignoring a shutdown stop from {} published before this process started", stop.source());
      continue;
    }
    component_->log().warn("shutdown requested on {} by {}: {}", topics::kStop, stop.source(), stop.reason());
    request_shutdown(fmt::format("stop by {}: {}", stop.source(), stop.reason()));
    return;
  }
}

pliant::system::ParameterDescription ComponentRunner::describe_parameter(const ParameterSlot& slot) const {
  pliant::system::ParameterDescription d;
  d.parameter(slot.spec.name);
  d.kind(to_string(slot.spec.type));
  d.value(format_value(slot.value));
  d.default_value(format_value(slot.spec.default_value));
  d.unit(slot.spec.unit);
  d.range(slot.spec.range_text());
  d.dynamic(slot.spec.dynamic);
  d.description(slot.spec.description);
  return d;
}

pliant::system::ParameterReply ComponentRunner::answer(const pliant::system::ParameterRequest& request) {
  using pliant::system::ParameterOperation;
  pliant::system::ParameterReply reply;
  reply.request_id(request.request_id());
  reply.source(options_.name);
  auto& slots = component_->parameters_;
  if (request.operation() == ParameterOperation::PARAMETER_LIST) {
    std::vector<pliant::system::ParameterDescription> all;
    for (const auto& slot : slots) all.push_back(describe_parameter(slot));
    reply.parameters(all);
    reply.ok(true);
    return reply;
  }
  auto it = std::find_if(slots.begin(), slots.end(),
                         [&](const ParameterSlot& s) { return s.spec.name == request.parameter(); });
  if (it == slots.end()) {
    reply.ok(false);
    reply.error(fmt::format("component '{}' (type {}) has no parameter '{}'", options_.name, options_.type,
                            request.parameter()));
    return reply;
  }
  if (request.operation() == ParameterOperation::PARAMETER_SET) {
    const std::string error = detail::set_dynamic_parameter(*it, component_->activities_, request.value(), options_.name,
                                                            state_, clock_.now_ns(), component_->log());
    if (!error.empty()) {
      component_->log().info("parameter set refused: {}", error);
      reply.ok(false);
      reply.error(error);
    }
  }
  if (reply.error().empty()) reply.ok(true);
  reply.parameters({describe_parameter(*it)});
  return reply;
}

void ComponentRunner::handle_parameter_requests() {
  pliant::system::ParameterRequest request;
  dds::SampleInfo info;
  while (parameter_reader_->take_next_sample(&request, &info) == ReturnCode_t::RETCODE_OK) {
    if (!info.valid_data || request.target() != options_.name) continue;
    if (!request.deployment().empty() && request.deployment() != options_.deployment) continue;
    // A requester that saw no reply resends the same request: answer it again, do not apply
    // a SET (and its on_change callback) twice.
    const bool repeat = !request.request_id().empty() && request.request_id() == last_parameter_reply_.request_id();
    if (!repeat) last_parameter_reply_ = answer(request);
    pliant::system::ParameterReply& reply = last_parameter_reply_;
    // The requester's reply reader is announced with its request writer, but its match may
    // trail the request by a moment (volatile topic: a reply before the match is lost).
    dds::PublicationMatchedStatus matched;
    for (int i = 0; i < 100; ++i) {
      if (parameter_writer_->get_publication_matched_status(matched) == ReturnCode_t::RETCODE_OK &&
          matched.current_count > 0)
        break;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    if (!parameter_writer_->write(&reply)) {
      component_->log().warn("parameter reply to request '{}' could not be written on {}", request.request_id(),
                             topics::kParameterReply);
    }
  }
}

void ComponentRunner::advance_master_clock() {
  if (!options_.clock_master || state_ != LifecycleState::ACTIVE) return;
  if (options_.clock_mode == ClockMode::kLockstep) return drive_lockstep();
  if (options_.clock_mode == ClockMode::kFree) return publish_free_reference();
  // Legacy ticks: one sample per sim_step.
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
  c.mode(pliant::system::ClockMode::CLOCK_TICKS);
  c.run_id(options_.run_id);
  if (!clock_writer_->write(&c) && worth_logging(++clock_write_failures_)) {
    component_->log().warn("clock write failed on {} ({} so far): followers miss a tick", topics::kClock,
                           clock_write_failures_);
  }
  ++clock_samples_sent_;
  next_master_tick_steady_ns_ += wall_step_ns;
  // Fell far behind (e.g. the machine is loaded): do not burst to catch up.
  if (now - next_master_tick_steady_ns_ > 20 * wall_step_ns) next_master_tick_steady_ns_ = now + wall_step_ns;
}

void ComponentRunner::publish_free_reference() {
  const std::int64_t now = Clock::steady_ns();
  if (now - active_since_steady_ns_ < kFreeResumeWindowNs) {
    // Followers that ran on while this master was down are ahead of a fresh one.
    const std::int64_t held = followers_time_ns();
    if (held > clock_.now_ns() + static_cast<std::int64_t>(0.05e9 * options_.real_time_factor)) {
      resume_at(held, "the followers' clock");
      next_master_tick_steady_ns_ = now;
    }
  }
  if (now < next_master_tick_steady_ns_) return;
  pliant::system::Clock c;
  c.ns(free_pace_.ref_sim_ns);
  c.wall_ns(free_pace_.ref_wall_ns);
  c.real_time_factor(options_.real_time_factor);
  c.mode(pliant::system::ClockMode::CLOCK_FREE);
  c.epoch(epoch_);
  c.run_id(options_.run_id);
  if (!clock_writer_->write(&c) && worth_logging(++clock_write_failures_)) {
    component_->log().warn("clock write failed on {} ({} so far): followers keep the previous reference", topics::kClock,
                           clock_write_failures_);
  }
  ++clock_samples_sent_;
  next_master_tick_steady_ns_ = now + kFreeReferencePeriodNs;
}

void ComponentRunner::resume_at(std::int64_t ns, const char* how) {
  component_->log().info("sim time resumes at {:.3f} s ({}; was {:.3f} s): a restarted master continues the "
                         "deployment's time", static_cast<double>(ns) * 1e-9, how, clock_.now_s());
  clock_.advance_to(ns);
  if (options_.clock_mode == ClockMode::kFree) {
    free_pace_.ref_sim_ns = ns;
    free_pace_.ref_wall_ns = Clock::wall_ns();
  }
  detail::schedule_timers(component_->activities_, ns);
  grant_ns_ = std::max(grant_ns_, ns);
  master_sim_ns_ = std::max(master_sim_ns_, ns);
  pace_steady_ns_ = Clock::steady_ns();
  pace_sim_ns_ = ns;
}

void ComponentRunner::read_clock_dones() {
  if (!done_listener_) return;
  for (const DoneListener::Reply& r : done_listener_->take()) {
    const pliant::system::ClockDone& d = r.done;
    if (d.run_id() != options_.run_id || d.name() == options_.name) continue;
    const bool fresh = members_.find(d.name()) == members_.end();
    Member& m = members_[d.name()];
    if (fresh) m.index = static_cast<int>(members_.size());
    if (d.round() & hub::kBusyRoundFlag) {
      // A busy note (clock_hub.hpp): alive inside that round, in a declared long-running
      // activity; not a reply (nothing else of the member changes).
      const GrantKey key{d.epoch(), d.grant(), d.round() & ~hub::kBusyRoundFlag};
      m.active = d.active();
      m.ns = std::max(m.ns, d.ns());
      if (epoch_ != 0 && round_open_ && key == current_) m.busy_steady_ns = Clock::steady_ns();
      continue;
    }
    if (d.epoch() == epoch_)
      trace_->add("rd", d.grant(), d.round(), r.source_ns, m.index * 1000000 + static_cast<std::int64_t>(d.delivered()));
    m.active = d.active();
    m.ns = d.ns();
    m.next_due_ns = d.next_due_ns();
    if (epoch_ != 0 && d.epoch() == epoch_) {
      m.answered = GrantKey{d.epoch(), d.grant(), d.round()};
      m.outstanding = d.delivered();  // ClockDone::delivered carries the outstanding count (clock.hpp)
      if (m.busy_logged == current_ && m.answered == current_)
        component_->log().info("lockstep: '{}' answered grant {} round {} after {:.1f} s wall (busy in a declared "
                               "long-running activity)",
                               d.name(), current_.grant, current_.round,
                               static_cast<double>(Clock::steady_ns() - round_started_steady_ns_) * 1e-9);
      if (m.excluded) component_->log().info("lockstep: '{}' answers again; waiting for it from now on", d.name());
      m.excluded = false;
    }
  }
}

std::int64_t ComponentRunner::followers_time_ns() {
  read_clock_dones();
  std::int64_t held = 0;
  for (const auto& [name, m] : members_) held = std::max(held, m.ns);
  if (peer_status_reader_) {
    pliant::system::ComponentStatus st;
    dds::SampleInfo info;
    while (peer_status_reader_->take_next_sample(&st, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data || st.run_id() != options_.run_id || st.name() == options_.name) continue;
      if (st.state() != LifecycleState::ACTIVE) continue;
      held = std::max(held, st.stamp_ns());
    }
  }
  return held;
}

void ComponentRunner::publish_grant() {
  pliant::system::Clock c;
  c.ns(grant_ns_);
  c.real_time_factor(options_.real_time_factor);
  c.mode(pliant::system::ClockMode::CLOCK_LOCKSTEP);
  c.epoch(current_.epoch);
  c.grant(current_.grant);
  c.round(current_.round);
  c.run_id(options_.run_id);
  const std::int64_t before = trace_->on() ? Clock::wall_ns() : 0;
  if (!clock_writer_->write(&c) && worth_logging(++clock_write_failures_)) {
    component_->log().warn("clock write failed on {} ({} so far): the round is resent", topics::kClock,
                           clock_write_failures_);
  }
  trace_->add("pub", current_.grant, current_.round, before, grant_ns_);
  ++clock_samples_sent_;
  round_sent_steady_ns_ = Clock::steady_ns();
}

std::uint64_t ComponentRunner::run_grant_round(std::int64_t until_ns, bool run_timers) {
  if (run_timers && until_ns > clock_.now_ns()) {
    const detail::TimerPass pass =
        detail::run_timers_through(component_->activities_, clock_, until_ns, component_->log(),
                                   [&] { return state_ == LifecycleState::ACTIVE && !shutdown_requested_; }, &watch_);
    timer_overruns_ += pass.overruns;
    if (!pass.failure.empty()) {
      fail(pass.failure);
      return 0;
    }
    // The round that moves the clock to the grant runs the timers only. What they and the
    // other participants' timers write at this instant is queued at every reader before the
    // next round goes out, so that round delivers it in port order; a drain here would take
    // whichever writer happened to be quicker first (fan-in order, pliant play --clock lockstep).
    return 0;
  }
  std::uint64_t delivered = 0;
  for (auto& port : component_->ports_) {
    if (shutdown_requested_ || state_ != LifecycleState::ACTIVE) break;
    if (port->direction() != PortDirection::kInput) continue;
    detail::ActivityScope running(&watch_, port->has_pending() ? on_sample_activity(*port) : nullptr);
    run_port_activity(*port, [&] { delivered += port->drain(true); });
  }
  // No wait for acknowledgments here (Fast DDS acknowledges at the writer's next heartbeat,
  // up to seconds later): on one host a sample written before this reply is already queued
  // at its reader's port, ahead of any later round the master sends there (clock.hpp).
  return delivered;
}

void ComponentRunner::write_clock_done(const pliant::system::ClockDone& d) {
  if (clock_hub_) {
    hub::DoneReport r;
    r.epoch = d.epoch();
    r.grant = d.grant();
    r.round = d.round();
    r.ns = d.ns();
    r.next_due_ns = d.next_due_ns();
    r.outstanding = d.delivered();
    r.active = d.active();
    clock_hub_->done(hub_member_.get(), r);
    return;
  }
  if (clock_done_writer_ && !clock_done_writer_->write(const_cast<pliant::system::ClockDone*>(&d)) &&
      worth_logging(++clock_write_failures_)) {
    component_->log().warn("clock reply write failed on {} ({} so far): the master resends the round",
                           topics::kClockDone, clock_write_failures_);
  }
}

std::uint64_t ComponentRunner::published_total() const {
  std::uint64_t n = 0;
  for (const auto& p : component_->ports_) n += p->samples_published();
  return n;
}

std::uint64_t ComponentRunner::pending_inputs() const {
  std::uint64_t n = 0;
  for (const auto& p : component_->ports_)
    if (p->direction() == PortDirection::kInput && p->has_pending()) ++n;
  return n;
}

std::uint64_t ComponentRunner::outstanding(std::uint64_t since) const {
  return (published_total() - since) + pending_inputs();
}

std::uint64_t ComponentRunner::take_deliveries(std::vector<std::uint64_t>& marks) const {
  const auto& ports = component_->ports_;
  if (marks.size() != ports.size()) marks.resize(ports.size(), 0);
  std::uint64_t n = 0;
  for (std::size_t i = 0; i < ports.size(); ++i) {
    if (ports[i]->direction() != PortDirection::kOutput) continue;
    const std::uint64_t now = ports[i]->samples_published();
    const std::uint64_t k = now - marks[i];
    marks[i] = now;
    // Every matched reader (another process, this participant's own inputs, a tool) gets it;
    // at least one per sample: the port's count follows Fast DDS's match callback, which may
    // come after the writer already sends to a new reader (a round too many, never one too few).
    if (k > 0) n += k * static_cast<std::uint64_t>(std::max(1, ports[i]->matched()));
  }
  return n;
}

void ComponentRunner::send_clock_done(const GrantKey& key, bool active) {
  if (!clock_done_writer_ && !clock_hub_) return;
  pliant::system::ClockDone d;
  d.name(options_.name);
  d.run_id(options_.run_id);
  d.epoch(key.epoch);
  d.grant(key.grant);
  d.round(key.round);
  d.ns(clock_.now_ns());
  d.next_due_ns(active ? detail::next_due_ns(component_->activities_) : std::numeric_limits<std::int64_t>::max());
  const std::uint64_t published = published_total();
  // ClockDone::delivered carries the outstanding count (clock.hpp): deliveries owed (samples
  // since the last reply times their readers) plus inputs holding a sample.
  d.delivered(lockstep_deliveries_ ? take_deliveries(published_marks_) + pending_inputs()
                                   : outstanding(published_at_reply_));
  d.active(active);
  {
    std::lock_guard<std::mutex> lock(grant_mutex_);
    // On our own writer under the lock: in round order with the DDS thread's idle answers.
    if (!clock_hub_) write_clock_done(d);
    published_at_reply_ = published;
    ++clock_dones_sent_;
    last_done_ = d;
    answered_ = key;
    in_round_ = false;
    // What the executor did outside rounds is in this reply: idle rounds may be answered again.
    off_round_work_.store(false, std::memory_order_release);
  }
  // To the hub without grant_mutex_: a member that joins while the container's round is under
  // way is handed that round inside done() (on_clock, which takes grant_mutex_). Under the lock
  // that was a self-deadlock that also held the hub's lock for good, so the container never
  // answered again (the dough runs' "received 1 clock samples", clock_test.cpp
  // ContainerMemberActivatedDuringAnOpenRoundRunsIt). The hub path needs no lock for order:
  // the executor and the hub's run_here both report under the component lock.
  if (clock_hub_) write_clock_done(d);
}

void ComponentRunner::follow_lockstep() {
  if (state_ != LifecycleState::ACTIVE) return;
  std::optional<std::pair<GrantKey, std::int64_t>> request;
  std::optional<pliant::system::ClockDone> again;  // to the hub, outside grant_mutex_ (send_clock_done)
  {
    std::lock_guard<std::mutex> lock(grant_mutex_);
    request.swap(pending_grant_);
    if (!request) return;
    if (request->first == answered_) {  // a resend: our reply was lost or the master (re)matched late
      if (clock_hub_) again = last_done_;
      else write_clock_done(last_done_);
      trace_->add("resent", request->first.grant, request->first.round);
      if (!again) return;
    } else {
      in_round_ = true;  // until our reply: the DDS thread answers nothing for us
      running_round_ = request->first;
    }
  }
  if (again) {
    write_clock_done(*again);
    return;
  }
  const auto& [key, ns] = *request;
  trace_->add("run", key.grant, key.round);
  if (answered_.epoch == 0 && ns > clock_.now_ns() + kLockstepMaxHorizonNs) {
    // Joining a run under way (this follower restarted): start at the granted time instead
    // of running every period since our activation. A fresh follower whose first grant is
    // not the run's first (its reader matched after grant 0 went out) is not joining: one
    // grant never jumps more than kLockstepMaxHorizonNs, and moving its timers to the grant
    // would shift their phase (ClockLockstep.TwoRunsAreBitIdentical saw c's 20 Hz timer at
    // 70, 120, ... ms instead of 50, 100, ...).
    clock_.advance_to(ns);
    detail::schedule_timers(component_->activities_, ns);
  }
  // The samples held while inactive (activate()), at the run's time and inside a round, so the
  // master waits for what their callbacks write; a failing callback leaves the state not active.
  if (held_inputs_due_) deliver_held_inputs();
  const std::uint64_t delivered = run_grant_round(ns, true);
  if (state_ != LifecycleState::ACTIVE) {
    std::lock_guard<std::mutex> lock(grant_mutex_);
    in_round_ = false;
    return;
  }
  trace_->add("ran", key.grant, key.round, static_cast<std::int64_t>(delivered));
  send_clock_done(key, true);
  trace_->add("done", key.grant, key.round);
}

void ComponentRunner::drive_lockstep() {
  trace_->add("wake", current_.grant, current_.round);
  if (round_open_) ++master_wakes_;
  read_clock_dones();
  const std::int64_t pass_start = Clock::steady_ns();
  for (;;) {
    // A master that cannot reach its rtf (nobody to wait for, every grant released at once)
    // never returns from here otherwise: a stop (signal, pliant/stop, lifecycle) is taken
    // between grants, and the executor gets a pass at least every kLockstepMaxPassNs.
    if (shutdown_requested_) return;
    const std::int64_t now = Clock::steady_ns();
    if (now - pass_start >= kLockstepMaxPassNs && !round_open_) {
      next_master_tick_steady_ns_ = now;
      return;
    }
    if (!round_open_) {
      if (current_.grant == 0 && !start_gate_open_) {
        // The start gate: the launcher activates the master once every other component is
        // active, but their joining replies (latched, active) may not have reached our reader
        // yet; a follower first seen after grant 1 would take in grant 2 what the others took
        // in grant 1 (ClockLockstep.TwoRunsAreBitIdentical saw b and c join late under load).
        // A respawned master reads the followers' latched replies the same way.
        std::vector<std::string> missing;
        for (const auto& name : options_.lockstep_followers)
          if (members_.find(name) == members_.end()) missing.push_back(name);
        if (!missing.empty() && now - active_since_steady_ns_ < kLockstepStartGateNs) {
          next_master_tick_steady_ns_ = now + 5'000'000;
          return;
        }
        start_gate_open_ = true;
        if (!missing.empty()) {
          component_->log().warn("lockstep: {} of the {} participants the deployment has did not join within {} s "
                                 "(no reply from: {}); granting without waiting for them to join",
                                 missing.size(), options_.lockstep_followers.size(),
                                 kLockstepStartGateNs / 1'000'000'000, fmt::join(missing, ", "));
        } else if (!options_.lockstep_followers.empty()) {
          component_->log().info("lockstep: start gate open {:.3f} s after activation: every participant joined ({})",
                                 static_cast<double>(now - active_since_steady_ns_) * 1e-9,
                                 fmt::join(options_.lockstep_followers, ", "));
        }
        // Pacing starts at the gate, not at the activation: no burst of grants to catch up.
        pace_steady_ns_ = now;
        pace_sim_ns_ = clock_.now_ns();
      }
      std::int64_t held = 0;
      for (const auto& [name, m] : members_) {
        if (m.active) held = std::max(held, m.ns);
      }
      if (held > clock_.now_ns()) resume_at(held, "the followers' clock");
      std::int64_t t = clock_.now_ns();
      if (current_.grant == 0 && t > 0 && now - active_since_steady_ns_ < kResumeMatchWaitNs) {
        // A restarted master: its new writers are not matched by the followers yet, and what
        // it wrote now would be lost (the launcher gated only its inputs). Give discovery a moment.
        const bool matched = std::all_of(component_->ports_.begin(), component_->ports_.end(), [](const auto& p) {
          return p->direction() != PortDirection::kOutput || !p->is_open() || p->matched() > 0;
        });
        if (!matched) {
          next_master_tick_steady_ns_ = now + 10'000'000;
          return;
        }
      }
      if (current_.grant > 0) {
        // The next instant anyone has something due, idle time skipped, at most the horizon.
        t = detail::next_due_ns(component_->activities_);
        // A member behind the grant (it just joined, or answers again after a timeout) runs
        // what it missed in the next grant; its overdue instant is not granted on its own.
        for (const auto& [name, m] : members_) {
          if (m.active && !m.excluded && m.next_due_ns > grant_ns_) t = std::min(t, m.next_due_ns);
        }
        t = std::min(t, grant_ns_ + kLockstepMaxHorizonNs);
        t = std::max(t, grant_ns_ + 1);
      }
      const std::int64_t release =
          pace_steady_ns_ + static_cast<std::int64_t>(static_cast<double>(t - pace_sim_ns_) / options_.real_time_factor);
      if (now < release) {
        next_master_tick_steady_ns_ = release;
        trace_->add("pace", current_.grant, current_.round, release - now);
        return;
      }
      if (now - release > kLockstepMaxLagNs) {
        pace_steady_ns_ = now;
        pace_sim_ns_ = t;
      }
      ++current_.grant;
      current_.round = 0;
      compat_quiet_round_ = false;
      grant_ns_ = t;
      round_open_ = true;
      ++grants_;
    } else {
      bool all = true, resend = false;
      std::uint64_t followers = 0;  // the followers' outstanding counts (deliveries owed + inputs holding one)
      std::int64_t deadline = std::numeric_limits<std::int64_t>::max();
      for (auto& [name, m] : members_) {
        if (!m.active || m.excluded) continue;
        if (m.answered == current_) {
          followers += m.outstanding;
          continue;
        }
        all = false;
        // A busy note for this round (a declared long-running activity, its heartbeat alive)
        // restarts the timeout: a killed or stopped process sends none and is excluded 5 s
        // after its last one; a hung activity stops sending at its declared bound.
        const bool noted = m.busy_steady_ns > round_started_steady_ns_;
        const std::int64_t heard = noted ? m.busy_steady_ns : round_started_steady_ns_;
        if (now - heard > kLockstepTimeoutNs) {
          m.excluded = true;
          ++lockstep_exclusions_;
          component_->log().warn("lockstep: '{}' did not answer grant {} (t = {:.3f} s) round {} within {} s{}: the "
                                 "deployment goes on without waiting for it until it answers",
                                 name, current_.grant, static_cast<double>(grant_ns_) * 1e-9, current_.round,
                                 kLockstepTimeoutNs / 1'000'000'000, noted ? " of its last busy note" : "");
          continue;
        }
        if (noted && now - round_started_steady_ns_ > kLockstepTimeoutNs && !(m.busy_logged == current_)) {
          m.busy_logged = current_;
          ++busy_holds_;
          component_->log().info("lockstep: waiting for '{}' past {} s on grant {} (t = {:.3f} s) round {}: it is "
                                 "busy in a declared long-running activity (busy notes)",
                                 name, kLockstepTimeoutNs / 1'000'000'000, current_.grant,
                                 static_cast<double>(grant_ns_) * 1e-9, current_.round);
        }
        // Only a member that may not have the round (no fresh note) needs it resent.
        if (!noted || now - m.busy_steady_ns > kLockstepBusyFreshNs) resend = true;
        deadline = std::min(deadline, heard + kLockstepTimeoutNs + 1);
      }
      if (!all) {
        if (resend && now - round_sent_steady_ns_ >= kLockstepResendNs) publish_grant();
        // Notes do not wake the executor: look again at least once per resend period.
        next_master_tick_steady_ns_ =
            std::min(deadline, resend ? round_sent_steady_ns_ + kLockstepResendNs : now + kLockstepResendNs);
        return;
      }
      std::uint64_t total = own_outstanding_ + followers;
      if (lockstep_deliveries_) {
        // The master's share of the next round runs now, before that round goes out: every
        // sample the followers wrote in this round is queued at its inputs already (each
        // replied after writing, clock.hpp), and none of the next round's can be yet. When it
        // takes exactly as many samples as the followers owe deliveries, every one of those
        // went to the master and no follower holds an input: if the master's callbacks wrote
        // nothing either, nobody has anything left to deliver and the instant settles without
        // another round (dough: the controllers' 36 torques). Otherwise the next round goes
        // out, and what the callbacks wrote here is queued ahead of it, so it delivers that.
        const std::uint64_t taken = run_grant_round(grant_ns_, false);
        if (state_ != LifecycleState::ACTIVE) return;
        const std::uint64_t wrote = take_deliveries(own_marks_) + pending_inputs();
        trace_->add("own", current_.grant, current_.round, static_cast<std::int64_t>(wrote + own_outstanding_));
        trace_->add("early", current_.grant, current_.round, static_cast<std::int64_t>(taken),
                    static_cast<std::int64_t>(followers));
        // own_outstanding_: what the master's round-0 timers wrote (after the grant went out:
        // a follower may have answered before it arrived); 0 after a later round.
        total = (taken == followers ? 0 : 1) + wrote + own_outstanding_;
        if (total == 0 && followers > 0) ++local_settles_;
        own_outstanding_ = 0;
      }
      if (total == 0 && lockstep_compat_ && !compat_quiet_round_) {
        compat_quiet_round_ = true;  // PLIANT_LOCKSTEP_COMPAT: the quiet round of before (benchmarks)
        total = 1;
      }
      if (total == 0) {
        // Settled: nobody published a sample in this round (or, round 0, at this instant) and
        // no input holds one; every sample up to grant_ns_ has reached its callback.
        round_open_ = false;
        trace_->add("quiet", current_.grant, current_.round);
        continue;
      }
      if (current_.round + 1 >= kLockstepMaxRounds) {
        // A loop of on-sample callbacks answering each other at one instant never settles.
        if (worth_logging(++round_cap_hits_))
          component_->log().warn("lockstep: grant {} (t = {:.3f} s) still had {} samples outstanding after {} rounds "
                                 "(an on-sample loop?); the next instant is granted ({} such grants so far)",
                                 current_.grant, static_cast<double>(grant_ns_) * 1e-9, total, kLockstepMaxRounds,
                                 round_cap_hits_);
        round_open_ = false;
        continue;
      }
      ++current_.round;
    }
    // Open the round: everyone (this process too) runs it; the replies wake us once, when the
    // last participant waited for has answered.
    ++rounds_;
    {
      std::set<std::string> waiting;
      for (const auto& [name, m] : members_)
        if (m.active && !m.excluded) waiting.insert(name);
      done_listener_->expect(current_, std::move(waiting));
    }
    publish_grant();
    round_started_steady_ns_ = round_sent_steady_ns_;
    if (!lockstep_deliveries_) {
      run_grant_round(grant_ns_, current_.round == 0);
      own_outstanding_ = outstanding(own_published_);
    } else if (current_.round == 0) {
      // The master's share of a later round ran before it went out (above).
      run_grant_round(grant_ns_, true);
      own_outstanding_ = take_deliveries(own_marks_);
    }
    own_published_ = published_total();
    trace_->add("own", current_.grant, current_.round, static_cast<std::int64_t>(own_outstanding_));
    if (state_ != LifecycleState::ACTIVE) return;
    read_clock_dones();
  }
}

void** ComponentRunner::reentry_slot() const {
  return options_.reentry_slot ? options_.reentry_slot() : local_reentry_slot();
}

void ComponentRunner::run_due_timers() {
  if (state_ != LifecycleState::ACTIVE) return;
  const auto keep_running = [&] { return state_ == LifecycleState::ACTIVE && !shutdown_requested_; };
  if (free_master()) {
    const detail::FreeMasterPass pass = detail::run_free_master_timers(
        component_->activities_, clock_, free_pace_, Clock::wall_ns(), component_->log(), keep_running);
    if (pass.rebased) next_master_tick_steady_ns_ = Clock::steady_ns();  // the followers are ahead: tell them
    timer_overruns_ += pass.timers.overruns;
    if (!pass.timers.failure.empty()) fail(pass.timers.failure);
    return;
  }
  const detail::TimerPass pass = detail::run_due_timers(component_->activities_, clock_, component_->log(), keep_running);
  timer_overruns_ += pass.overruns;
  if (!pass.failure.empty()) fail(pass.failure);
}

std::int64_t ComponentRunner::next_wall_deadline_ns() const {
  // Everything else wakes the executor (samples, commands, the clock, a shutdown).
  std::int64_t deadline = Clock::steady_ns() + kIdleWakeNs;
  if (state_ == LifecycleState::ACTIVE) {
    if (options_.clock_master) deadline = std::min(deadline, next_master_tick_steady_ns_);
    if (free_master()) {
      const std::int64_t w = detail::free_master_wait_ns(component_->activities_, free_pace_, Clock::wall_ns());
      if (w < deadline - Clock::steady_ns()) deadline = Clock::steady_ns() + w;
    }
    if (options_.clock == ClockKind::kSim && clock_.has_reference()) {
      // Free mode: the wall instant at which the extrapolated clock reaches each due time.
      const std::int64_t steady_now = Clock::steady_ns();
      for (const auto& a : component_->activities_) {
        if (a.kind != Activity::Kind::kPeriodic) continue;
        const std::int64_t w = clock_.wall_ns_until(a.next_due_ns);
        if (w >= 0) deadline = std::min(deadline, steady_now + w);
      }
    }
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
  component_->log().debug("started (pid {}, domain {}, clock {}, run '{}')", ::getpid(), options_.domain,
                          options_.clock == ClockKind::kSim ? "sim" : "wall", options_.run_id);
  publish_status();
  heartbeat_thread_ = std::thread([this] { heartbeat_loop(); });
  if (options_.autostart) {
    std::lock_guard<std::recursive_mutex> lock(component_mutex_);
    activate();
  }

  for (auto& port : component_->ports_) {
    if (port->direction() == PortDirection::kInput) port->set_dispatcher([this](PortBase& p) { dispatch(p); });
  }
  while (!shutdown_requested_) {
    const std::uint64_t seen = wake_.generation();
    std::int64_t deadline = 0;
    {
      std::lock_guard<std::recursive_mutex> lock(component_mutex_);
      ReentryScope inside(reentry_slot(), this);
      // The command readers are read when their listener saw data (a take on each of them in
      // every pass cost a container of 36 lockstep members ~40k Fast DDS calls per second).
      if (system_pending_.exchange(false, std::memory_order_acq_rel)) {
        handle_lifecycle_commands();
        handle_stop_commands();
        handle_parameter_requests();
        // Their hooks may have written or rescheduled: idle rounds wait for our next reply.
        off_round_work_.store(true, std::memory_order_release);
      }
      const bool in_rounds = lockstep() && state_ == LifecycleState::ACTIVE;  // inputs drained by the rounds
      // Again while a drain left an input pending (a reply that came back on this thread from
      // a component this one wrote to), bounded as in dispatch().
      for (int round = 0; round < kMaxSameThreadRounds && !in_rounds; ++round) {
        bool any = false;
        for (auto& port : component_->ports_) {
          if (shutdown_requested_) break;
          if (!port->has_pending()) continue;
          any = true;
          run_port_activity(*port, [&] { port->drain(state_ == LifecycleState::ACTIVE && !shutdown_requested_); });
        }
        if (!any || shutdown_requested_) break;
      }
      if (options_.clock == ClockKind::kSim && !free_reference_seen_ && clock_.has_reference()) {
        // The first reference: timers scheduled while the clock stood still restart from its time.
        free_reference_seen_ = true;
        if (state_ == LifecycleState::ACTIVE && !options_.clock_master)
          detail::schedule_timers(component_->activities_, clock_.now_ns());
      }
      advance_master_clock();
      if (!lockstep()) run_due_timers();
      else if (!options_.clock_master) follow_lockstep();
      // The launcher activates a deployment once every input has a writer: tell it as soon
      // as that changes rather than at the next heartbeat.
      if (unmatched_inputs() != published_unmatched_.load()) request_status();
      if (shutdown_requested_) break;
      deadline = next_wall_deadline_ns();
    }
    // A reply left pending during this pass (dispatch(): a component this one called into
    // answered on this thread) is taken on the next pass at once.
    const bool pending = std::any_of(component_->ports_.begin(), component_->ports_.end(), [](const auto& p) {
      return p->direction() == PortDirection::kInput && p->has_pending();
    });
    if (pending && !(lockstep() && state_ == LifecycleState::ACTIVE)) continue;
    const auto tp = std::chrono::steady_clock::time_point(std::chrono::nanoseconds(deadline));
    wake_.wait_until(seen, tp);
  }
  std::lock_guard<std::recursive_mutex> lock(component_mutex_);
  ReentryScope inside(reentry_slot(), this);
  if (!failed_) component_->log().info("shutting down ({})", shutdown_reason_);
  finalize();
  stop_heartbeat();
  trace_->flush();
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
               "          [--clock-master] [--clock-mode lockstep|free|ticks] [--real-time-factor R]\n"
               "          [--sim-step S] [--qos-file F]\n"
               "          [--param name=value]... [--remap port=topic]... [--qos port=profile]...\n"
               "          [--expect-readers port=N]... [--expect-result-readers N] [--lockstep-followers name,...]\n"
               "          [--host H] [--run-id R] [--log-level debug|info|warn|error] [--autostart]\n",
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
    else if (arg == "--run-id") o.run_id = value();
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
    else if (arg == "--clock-mode") {
      const std::string m = value();
      if (m == "lockstep") o.clock_mode = ClockMode::kLockstep;
      else if (m == "free") o.clock_mode = ClockMode::kFree;
      else if (m == "ticks") o.clock_mode = ClockMode::kTicks;
      else throw std::invalid_argument(fmt::format("--clock-mode '{}': expected lockstep, free or ticks", m));
    }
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
    else if (arg == "--expect-readers") {
      auto kv = split_assignment(arg, value());
      if (parse_double_flag(arg, kv.second) < 1 || kv.second.find_first_not_of("0123456789") != std::string::npos)
        throw std::invalid_argument(fmt::format("--expect-readers {}={}: expected a whole number >= 1", kv.first, kv.second));
      o.expected_readers.insert(std::move(kv));
    }
    else if (arg == "--expect-result-readers") {
      const std::string v = value();
      if (v.empty() || v.find_first_not_of("0123456789") != std::string::npos || v.size() > 6)
        throw std::invalid_argument(fmt::format("--expect-result-readers {}: expected a whole number", v));
      o.expect_result_readers = std::stoi(v);
    }
    else if (arg == "--lockstep-followers") {
      const std::string list = value();
      for (std::size_t b = 0; b <= list.size();) {
        const std::size_t e = std::min(list.find(',', b), list.size());
        if (e == b) throw std::invalid_argument(fmt::format("--lockstep-followers '{}': an empty name", list));
        o.lockstep_followers.push_back(list.substr(b, e - b));
        b = e + 1;
      }
    }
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
  if (const char* inject = std::getenv("PLIANT_INJECT_RESULT_WRITE_FAILURES"); inject && *inject) {
    const double n = parse_double_flag("PLIANT_INJECT_RESULT_WRITE_FAILURES", inject);
    if (n != static_cast<int>(n) || n < 0)
      throw std::invalid_argument("PLIANT_INJECT_RESULT_WRITE_FAILURES: expected a count >= 0");
    o.inject_result_write_failures = static_cast<int>(n);
  }
  return o;
}

nlohmann::json describe(const Component& c, const std::string& type, const std::string& description) {
  nlohmann::json j;
  j["type"] = type;
  j["description"] = description;
  j["role"] = to_string(c.role());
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
    if (a.max_wall_s > 0) x["max_wall_s"] = a.max_wall_s;
    j["activities"].push_back(x);
  }
  return j;
}

std::atomic<ComponentRunner*> g_runner{nullptr};

/// "unknown port 'x' in --remap x=topic" for the first per-port option (--remap, --qos,
/// --expect-readers) naming no port of the component; "" when every one names a port.
std::string unknown_port_option(const RunnerOptions& options, const Component& component) {
  for (const auto* mapping : {&options.remaps, &options.qos, &options.expected_readers}) {
    for (const auto& [port, value] : *mapping) {
      const auto& ports = component.ports();
      if (std::none_of(ports.begin(), ports.end(), [&](const auto& p) { return p->name() == port; })) {
        return fmt::format("unknown port '{}' in --{} {}={}", port,
                           mapping == &options.remaps ? "remap" : mapping == &options.qos ? "qos" : "expect-readers",
                           port, value);
      }
    }
  }
  return "";
}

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
  if (const std::string why = unknown_port_option(options, runner->component()); !why.empty()) {
    std::fprintf(stderr, "%s: %s\n", type.c_str(), why.c_str());
    return 2;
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

int run_contained_component(int argc, char** argv, const std::string& type, const std::string& description,
                            const ComponentFactory& factory, ContainedRun& run) {
  RunnerOptions options;
  try {
    options = parse_command_line(argc, argv, type, description);
    if (options.describe) throw std::invalid_argument("--describe is for the component executable, not a container");
    if (!run.dds || !run.thread_slot) throw std::invalid_argument("the container passed no participant");
    if (run.dds->domain() != options.domain) {
      throw std::invalid_argument(fmt::format("--domain {} differs from the container's domain {}", options.domain,
                                              run.dds->domain()));
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", type.c_str(), e.what());
    return 2;
  }
  options.shared_dds = run.dds;
  options.reentry_slot = run.thread_slot;
  std::unique_ptr<ComponentRunner> runner;
  try {
    runner = std::make_unique<ComponentRunner>(options, factory);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: cannot construct the component: %s\n", type.c_str(), e.what());
    return 2;
  }
  if (const std::string why = unknown_port_option(options, runner->component()); !why.empty()) {
    std::fprintf(stderr, "%s: %s\n", type.c_str(), why.c_str());
    return 2;
  }
  {
    std::lock_guard<std::mutex> lock(run.mutex);
    run.runner = runner.get();
    run.stop = [](void* r, int signo) {
      auto* runner = static_cast<ComponentRunner*>(r);
      if (signo != 0) runner->on_signal(signo);
      else runner->request_shutdown("the container stops (another of its components exited)");
    };
    if (run.stop_signal >= 0) run.stop(runner.get(), run.stop_signal);
  }
  int code = 0;
  try {
    code = runner->run();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "[%s] fatal: %s\n", options.name.c_str(), e.what());
    code = 1;
  }
  {
    std::lock_guard<std::mutex> lock(run.mutex);
    run.runner = nullptr;
    run.stop = nullptr;
  }
  runner.reset();
  return code;
}

}  // namespace pliant::runtime
