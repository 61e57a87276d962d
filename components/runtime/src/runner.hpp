#pragma once
// ComponentRunner: owns the DDS context, the clock, the system endpoints and the executor
// loop of one component process.
//
// Threads: the executor (run()) runs lifecycle hooks, timers, system commands and parameter
// requests under the component lock; DDS threads run on-sample callbacks under the same lock;
// the heartbeat thread publishes the status every 0.5 s (wall) and at once on a new port
// fault, independently of the executor, so a long on_configure() does not look like a hang.
// The status fields are guarded by status_mutex_ (lock order: component, then status).

#include <atomic>
#include <condition_variable>
#include <map>
#include <mutex>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "pliant/runtime/component.hpp"
#include "pliant/runtime/dds.hpp"
#include "clock_hub.hpp"
#include "execution.hpp"
#include "lockstep_trace.hpp"
#include "system.h"

namespace pliant::runtime {

struct RunnerOptions {
  std::string type;
  std::string description;
  std::string name;
  std::string deployment;
  std::string host;
  int domain = 0;
  ClockKind clock = ClockKind::kWall;
  bool clock_master = false;
  ClockMode clock_mode = ClockMode::kFree;  // sim clocks: how the master drives it (clock.hpp)
  double real_time_factor = 1.0;
  double sim_step_s = 0.005;
  std::string qos_file;
  std::vector<std::pair<std::string, std::string>> params;  // in command-line order
  std::map<std::string, std::string> remaps;                // port -> topic
  std::map<std::string, std::string> qos;                   // port -> profile
  /// Output port -> how many readers the deployment wires to it (--expect-readers, from the
  /// launcher): the status lists an output short of them beside the unmatched inputs, so that
  /// the launcher can hold sim time until the first samples have somewhere to go.
  std::map<std::string, std::string> expected_readers;
  /// How many readers the task result has to reach before the participant goes
  /// (--expect-result-readers, from the launcher: itself and the recorder of --record). A
  /// finalising component with a result waits, bounded, until that many matched: a reader
  /// that matches after the writer is gone never gets the latched result.
  int expect_result_readers = 0;
  /// Lockstep master: the participants the deployment has (--lockstep-followers a,b,..., from
  /// the launcher: each sim-clock component of this host, or its container when the
  /// container's clock hub answers for its members). The first grant waits until a reply
  /// (their latched joining reply) from each has been read, at most kLockstepStartGateNs.
  std::vector<std::string> lockstep_followers;
  std::string log_level;
  /// The launch this process belongs to (--run-id): carried by status and task results;
  /// lifecycle commands and stops addressed to another run are ignored. "" when run by hand.
  std::string run_id;
  /// Fault injection for tests of the result-lost path (env PLIANT_INJECT_RESULT_WRITE_FAILURES):
  /// the first N task-result writes are treated as refused by DDS.
  int inject_result_write_failures = 0;
  bool autostart = false;
  bool describe = false;
  /// In a container (container.hpp): the container's participant, shared with the other
  /// components of the process; null: the runner creates its own.
  DdsContext* shared_dds = nullptr;
  /// In a container: the process-wide slot of the calling thread's chain of component calls
  /// (runner.cpp, ReentryScope); null: this runtime's own.
  void** (*reentry_slot)() = nullptr;
};

class ComponentRunner : public detail::ComponentHost {
 public:
  ComponentRunner(RunnerOptions options, const std::function<std::unique_ptr<Component>()>& factory);
  ~ComponentRunner() override;
  /// Runs until shutdown; returns the process exit code.
  int run();
  const Component& component() const { return *component_; }

  void publish_result(bool success, const std::vector<Figure>& figures, const std::string& message) override;
  void request_shutdown(const std::string& why) override;
  /// Current lifecycle state (thread-safe).
  pliant::system::LifecycleState state() const;
  /// Called from the signal thread.
  void on_signal(int signo);
  /// New data on `port`, called on a DDS thread.
  void dispatch(PortBase& port);

 private:
  class ClockListener;
  class SystemListener;
  class HubMember;
  class DoneListener;

  void open_system_endpoints();
  /// The shared-memory segment of this component's own participant: $PLIANT_SHM_SEGMENT_SIZE,
  /// else sized for its largest output (shm_segment_for_outputs).
  std::uint32_t shm_segment_size() const;
  void close_system_endpoints();
  void publish_status();
  void publish_status_locked();  // status_mutex_ held
  /// Asks the heartbeat thread to publish a status now (any thread; does not block).
  void request_status();
  void heartbeat_loop();
  /// Heartbeat thread, lockstep follower: while the executor is inside a round in an activity
  /// declared long-running, sends the master a busy note (clock_hub.hpp kBusyRoundFlag) so
  /// the clock waits; logs an activity that runs long undeclared or past its bound.
  void report_long_activity();
  /// The on-sample activity of input `port` (null: none).
  const Activity* on_sample_activity(const PortBase& port) const;
  void stop_heartbeat();
  /// Inputs without a writer plus outputs short of their expected readers (status entries).
  std::size_t unmatched_inputs() const;
  /// --expect-readers of output `p`; 0 for an input or an output without one.
  int expected_readers(const PortBase& p) const;
  void set_state(pliant::system::LifecycleState state, const std::string& message = {});
  void on_port_fault(const PortBase& port, PortFault kind, const std::string& detail, bool first);
  /// Runs a lifecycle hook with the outputs open (writes from inside it are published).
  template <class Hook>
  void run_hook(Hook&& hook);
  void update_output_gate();
  bool configure();
  bool activate();
  /// Each input's sample held while inactive, to its callback; false when one failed (fail()).
  bool deliver_held_inputs();
  void deactivate();
  void finalize();
  void fail(const std::string& what);
  /// Runs `activity` (a port's drain or held delivery, i.e. its on-sample callbacks); an
  /// exception fails the component, naming the port. Returns false when it did.
  template <class Activity>
  bool run_port_activity(PortBase& port, Activity&& activity);
  void handle_lifecycle_commands();
  void handle_stop_commands();
  void handle_parameter_requests();
  pliant::system::ParameterReply answer(const pliant::system::ParameterRequest& request);
  pliant::system::ParameterDescription describe_parameter(const ParameterSlot& slot) const;
  void run_due_timers();
  void** reentry_slot() const;
  void advance_master_clock();
  std::int64_t next_wall_deadline_ns() const;

  // Sim clock, lockstep and free modes (clock.hpp). Followers answer grants; the master runs
  // the grant rounds, publishes free-mode references and resumes from the followers' time.
  struct GrantKey {
    std::uint64_t epoch = 0, grant = 0;
    std::uint32_t round = 0;
    bool operator==(const GrantKey& o) const { return epoch == o.epoch && grant == o.grant && round == o.round; }
  };
  /// The mode this process runs: the master's option; a follower's --clock-mode until the
  /// first clock sample, then the mode the master uses (a follower started by hand follows).
  ClockMode clock_mode() const { return static_cast<ClockMode>(clock_mode_.load(std::memory_order_acquire)); }
  bool lockstep() const { return options_.clock == ClockKind::kSim && clock_mode() == ClockMode::kLockstep; }
  /// The clock master of a free-mode sim clock: paces its own clock (run_free_master_timers).
  bool free_master() const {
    return options_.clock == ClockKind::kSim && options_.clock_master && options_.clock_mode == ClockMode::kFree;
  }
  void follow_lockstep();
  /// Runs this process's share of a grant round: the timers up to `until_ns` (round 0), then
  /// every sample that arrived to its callbacks. Returns the samples delivered.
  std::uint64_t run_grant_round(std::int64_t until_ns, bool run_timers);
  /// What a lockstep reply reports as outstanding (clock.hpp): samples this component published
  /// since its previous reply (`since` is the count then, see published_total) plus its inputs
  /// with a sample waiting. 0 from every participant: the instant is settled.
  std::uint64_t outstanding(std::uint64_t since) const;
  /// The deliveries this component's writes owe since `marks` (each output port's published
  /// count then; moved to now): samples times the port's matched readers. With the inputs
  /// holding a sample, what a reply reports as outstanding (clock.hpp; not in compat modes).
  std::uint64_t take_deliveries(std::vector<std::uint64_t>& marks) const;
  std::uint64_t published_total() const;
  std::uint64_t pending_inputs() const;
  /// A follower's reply to round `key` (its outstanding samples); the join / leave reply when
  /// `key` is empty. Takes grant_mutex_.
  void send_clock_done(const GrantKey& key, bool active);
  /// A follower's DDS thread: answers lockstep round (key, ns) itself, without waking the
  /// executor, when the round would do nothing here (the hub's skip_round for a process);
  /// returns whether it did. grant_mutex_ held.
  bool answer_idle_round_locked(const GrantKey& key, std::int64_t ns);
  void drive_lockstep();
  void publish_grant();
  void publish_free_reference();
  /// Master: the largest sim time a follower of this run reports (done samples, statuses).
  std::int64_t followers_time_ns();
  /// Master: jumps its own clock forward to `ns` (a respawned master meeting the followers'
  /// time): timers restart from there instead of running every period in between.
  void resume_at(std::int64_t ns, const char* how);
  void read_clock_dones();
  /// A pliant/clock sample of this run, from our own reader or the container's hub (any thread).
  /// Returns whether the executor has to be woken (false: an idle round answered here).
  bool take_clock_sample(const hub::ClockSample& sample);
  /// A lockstep reply: to the container's hub, else on pliant/clock_done.
  void write_clock_done(const pliant::system::ClockDone& done);

  RunnerOptions options_;
  Clock clock_;
  WakeSignal wake_;
  // Serialises every call into the component (executor thread and DDS threads). Recursive:
  // a component writing a topic it also reads gets the sample delivered synchronously.
  std::recursive_mutex component_mutex_;
  std::unique_ptr<Component> component_;
  std::unique_ptr<DdsContext> own_dds_;  // null in a container
  DdsContext* dds_ = nullptr;            // own_dds_, or the container's (RunnerOptions::shared_dds)
  std::unique_ptr<ClockListener> clock_listener_;
  // In a container: the container's clock hub (clock_hub.hpp) follows the clock for us; null
  // when we follow on our own (a process, the master, or the hub is off).
  hub::ClockHub* clock_hub_ = nullptr;
  std::unique_ptr<HubMember> hub_member_;
  std::unique_ptr<SystemListener> system_listener_;
  /// A system command reader (lifecycle, stop, parameters) has data: the executor reads them.
  std::atomic<bool> system_pending_{true};

  eprosima::fastdds::dds::DataWriter* status_writer_ = nullptr;
  eprosima::fastdds::dds::DataWriter* result_writer_ = nullptr;
  eprosima::fastdds::dds::DataWriter* clock_writer_ = nullptr;
  eprosima::fastdds::dds::DataReader* lifecycle_reader_ = nullptr;
  eprosima::fastdds::dds::DataReader* stop_reader_ = nullptr;
  eprosima::fastdds::dds::DataReader* clock_reader_ = nullptr;
  eprosima::fastdds::dds::DataWriter* clock_done_writer_ = nullptr;
  eprosima::fastdds::dds::DataReader* clock_done_reader_ = nullptr;   // master
  eprosima::fastdds::dds::DataReader* peer_status_reader_ = nullptr;  // master: followers' clocks
  eprosima::fastdds::dds::DataReader* parameter_reader_ = nullptr;
  eprosima::fastdds::dds::DataWriter* parameter_writer_ = nullptr;
  pliant::system::ParameterReply last_parameter_reply_;  // answered again to a resent request

  // Status: written by the executor, read by the heartbeat thread, under status_mutex_.
  // The executor writes state_ with the component lock held too, so DDS threads holding the
  // component lock may read it.
  mutable std::mutex status_mutex_;
  pliant::system::LifecycleState state_ = pliant::system::LifecycleState::UNCONFIGURED;
  std::string status_message_;
  std::uint64_t heartbeat_ = 0;
  std::uint64_t status_write_failures_ = 0;
  std::int64_t next_heartbeat_steady_ns_ = 0;
  // Heartbeat thread wake-up; a leaf lock, so DDS threads may request a status (port faults)
  // whatever else they hold.
  std::mutex heartbeat_wake_mutex_;
  std::condition_variable status_cv_;
  bool status_requested_ = false;
  bool heartbeat_stop_ = false;
  std::thread heartbeat_thread_;
  std::atomic<std::size_t> published_unmatched_{0};
  std::atomic<std::uint64_t> timer_overruns_{0};

  /// Outputs publish while this is true: active, or inside a lifecycle hook.
  std::atomic<bool> outputs_open_{false};
  int hook_depth_ = 0;  // executor only
  std::int64_t start_wall_ns_ = 0;
  std::uint64_t result_seq_ = 0;
  std::uint64_t clock_write_failures_ = 0;
  std::int64_t next_master_tick_steady_ns_ = 0;
  std::int64_t master_sim_ns_ = 0;
  std::atomic<std::uint64_t> clock_samples_received_{0};
  std::atomic<int> clock_mode_{0};
  std::uint64_t clock_samples_sent_ = 0, clock_dones_sent_ = 0;
  std::int64_t active_since_steady_ns_ = 0;
  // Lockstep follower: the newest grant round seen (DDS thread -> executor).
  std::mutex grant_mutex_;
  // grant_mutex_ also guards answered_, last_done_ and the reply writes (in round order).
  std::optional<std::pair<GrantKey, std::int64_t>> pending_grant_;
  GrantKey answered_;
  pliant::system::ClockDone last_done_;
  std::uint64_t published_at_reply_ = 0;  // published_total() at the last reply (executor)
  std::vector<std::uint64_t> published_marks_;  // take_deliveries() at the last reply (executor)
  /// Member of a container: rounds the hub ran on its thread (ClockMember::run_here).
  std::atomic<std::uint64_t> rounds_run_here_{0};
  /// The executor did work outside a round (system commands, lifecycle) since its last reply:
  /// nothing answers a round for it until it replied itself (its next due instant, its writes).
  std::atomic<bool> off_round_work_{true};
  /// Follower: active and joined the lockstep set (the DDS thread may answer idle rounds).
  std::atomic<bool> following_{false};
  std::atomic<std::uint64_t> idle_rounds_answered_{0};
  bool in_round_ = false;  // the executor took a grant round and has not replied yet (grant_mutex_)
  GrantKey running_round_;                     // that round, while in_round_ (grant_mutex_)
  /// The activity the executor runs (written by the executor, read by the heartbeat thread).
  detail::ActivityWatch watch_;
  struct LongRun {  // heartbeat thread: what report_long_activity said about the current run
    const Activity* activity = nullptr;
    std::int64_t since = 0;
    bool held = false, past = false, warned = false;
  } long_run_;
  std::atomic<std::uint64_t> busy_notes_sent_{0};
  // Lockstep master.
  struct Member {
    bool active = false;
    bool excluded = false;  // did not answer within the lockstep timeout; waited for again once it answers
    GrantKey answered;
    std::int64_t ns = 0;
    std::int64_t next_due_ns = 0;
    std::uint64_t outstanding = 0;
    int index = 0;  // trace id (order of first reply)
    std::int64_t busy_steady_ns = 0;  // its last busy note for the open round (clock_hub.hpp)
    GrantKey busy_logged;             // the round for which the wait past the timeout was logged
  };
  std::map<std::string, Member> members_;
  std::unique_ptr<DoneListener> done_listener_;
  std::unique_ptr<trace::LockstepTrace> trace_;  // PLIANT_LOCKSTEP_TRACE (lockstep_trace.hpp)
  std::uint64_t epoch_ = 0;
  GrantKey current_;
  std::int64_t grant_ns_ = 0;
  bool round_open_ = false;
  bool start_gate_open_ = false;  // the first grant of this activation may go out (drive_lockstep)
  std::uint64_t own_outstanding_ = 0, own_published_ = 0;
  std::int64_t round_started_steady_ns_ = 0, round_sent_steady_ns_ = 0;
  std::int64_t pace_steady_ns_ = 0, pace_sim_ns_ = 0;
  std::uint64_t grants_ = 0, rounds_ = 0, lockstep_exclusions_ = 0, round_cap_hits_ = 0;
  std::uint64_t master_wakes_ = 0;
  std::uint64_t busy_holds_ = 0;  // rounds in which busy notes held the clock past kLockstepTimeoutNs
  /// PLIANT_LOCKSTEP_COMPAT=1 (benchmarks compare in one build): the protocol's cost before
  /// 2026-12-21: a quiet round after the settling one, the master woken by every reply, every
  /// round run by the executor (no idle rounds answered on the DDS thread).
  bool lockstep_compat_ = false;
  /// Outstanding counts are deliveries (take_deliveries), and the master runs its share of a
  /// round >= 1 before sending it, which settles an instant whose last samples all went to the
  /// master without another round. Off with PLIANT_LOCKSTEP_COMPAT=1 or 2 (2: aece1ea's rules).
  bool lockstep_deliveries_ = true;
  std::vector<std::uint64_t> own_marks_;  // master: take_deliveries() of its own writes
  std::uint64_t local_settles_ = 0;       // master: instants settled by its own early share
  bool compat_quiet_round_ = false;  // executor passes into drive_lockstep while a round was open
  // Free master: the reference it publishes, and its own pace (execution.hpp).
  detail::FreeMasterPace free_pace_;
  bool free_reference_seen_ = false;  // executor: timers rescheduled at the first reference
  bool held_inputs_due_ = false;      // a lockstep follower's held samples wait for its first grant
  std::atomic<bool> shutdown_requested_{false};
  std::atomic<int> signal_received_{0};
  std::string shutdown_reason_;
  bool failed_ = false;
};

}  // namespace pliant::runtime
