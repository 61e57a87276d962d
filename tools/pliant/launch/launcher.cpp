#include "pliant/runtime/lifecycle.hpp"
#include "tools/pliant/launch/launcher.hpp"

#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/rtps/common/InstanceHandle.h>
#include <fastdds/rtps/participant/ParticipantDiscoveryInfo.h>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <poll.h>
#include <signal.h>
#include <sys/eventfd.h>
#include <sys/prctl.h>
#include <sys/signalfd.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <optional>
#include <set>

#include "pliant/idl/system_traits.hpp"
#include "pliant/runtime/dds.hpp"
#include "pliant/runtime/system_topics.hpp"
#include "tools/pliant/check.hpp"
#include "tools/pliant/deployment.hpp"
#include "tools/pliant/describe.hpp"
#include "tools/pliant/launch/host_launch_lock.hpp"
#include "tools/pliant/launch/process.hpp"
#include "tools/pliant/launch/shm_cleanup.hpp"
#include "tools/pliant/text_util.hpp"

namespace pliant::launch {

namespace dds = eprosima::fastdds::dds;
namespace dep = pliant::deployment;
namespace fs = std::filesystem;
using pliant::system::ComponentStatus;
using pliant::system::LaunchAnnouncement;
using pliant::system::Stop;
using pliant::system::LifecycleCommand;
using pliant::system::LifecycleState;
using pliant::system::LifecycleTransition;
using pliant::system::TaskResult;
using SteadyClock = std::chrono::steady_clock;
using TimePoint = SteadyClock::time_point;

bool LaunchOptions::IsValid(std::string* why) const {
  auto bad = [&](const std::string& what) {
    if (why) *why = what;
    return false;
  };
  if (file.empty()) return bad("no deployment file given");
  if (!(duration_s >= 0) || !std::isfinite(duration_s)) return bad(fmt::format("--duration {}: must be >= 0 s", duration_s));
  if (!(ready_timeout_s > 0) || !std::isfinite(ready_timeout_s)) {
    return bad(fmt::format("--ready-timeout {}: must be > 0 s", ready_timeout_s));
  }
  if (!(resend_period_s > 0)) return bad(fmt::format("resend period {}: must be > 0 s", resend_period_s));
  if (!(sigint_grace_s >= 0) || !(sigterm_grace_s >= 0)) return bad("stop ladder grace periods must be >= 0 s");
  if (extra_readers < 0) return bad(fmt::format("extra readers {}: must be >= 0", extra_readers));
  if (!discovery_server.empty()) {
    try {
      runtime::parse_discovery_server_listen_address(discovery_server, "--discovery-server");
    } catch (const std::exception& e) {
      return bad(e.what());
    }
  }
  return true;
}

void block_launcher_signals() {
  sigset_t set;
  sigemptyset(&set);
  for (int s : {SIGINT, SIGTERM, SIGHUP, SIGCHLD}) sigaddset(&set, s);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  // An ignored signal is discarded even while blocked, so it would never reach the signalfd.
  // Shells start background jobs with SIGINT ignored, and an inherited SIG_IGN for SIGCHLD
  // would make the kernel reap the children before the launcher learns how they exited.
  // (SIGHUP keeps its disposition: `nohup pliant launch` means it.)
  for (int s : {SIGINT, SIGTERM, SIGCHLD}) ::signal(s, SIG_DFL);
  ::signal(SIGPIPE, SIG_IGN);
}


namespace {


const char* signal_name(int sig) {
  switch (sig) {
    case SIGINT: return "SIGINT";
    case SIGTERM: return "SIGTERM";
    case SIGKILL: return "SIGKILL";
    case SIGHUP: return "SIGHUP";
    default: return "a signal";
  }
}

double seconds(SteadyClock::duration d) { return std::chrono::duration<double>(d).count(); }
SteadyClock::duration from_seconds(double s) {
  return std::chrono::duration_cast<SteadyClock::duration>(std::chrono::duration<double>(s));
}

/// DDS delivers samples on its own threads; the supervisor is single-threaded. The listener
/// moves samples into a queue and wakes the supervisor's poll() through an eventfd (the
/// poll-loop equivalent of a condition variable), so nothing in the launcher spins.
template <class T>
class Mailbox : public dds::DataReaderListener {
 public:
  struct Item {
    T sample;
    TimePoint received;
    std::int64_t source_ns;  ///< the writer's timestamp, ns since the Unix epoch
    eprosima::fastrtps::rtps::GuidPrefix_t writer;  ///< participant of the writer
  };
  explicit Mailbox(int wake_fd) : wake_fd_(wake_fd) {}

  void on_data_available(dds::DataReader* reader) override {
    std::vector<Item> got;
    T sample;
    dds::SampleInfo info;
    while (reader->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
      if (info.valid_data) {
        got.push_back({sample, SteadyClock::now(), info.source_timestamp.to_ns(),
                       info.sample_identity.writer_guid().guidPrefix});
      }
    }
    if (got.empty()) return;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      for (auto& g : got) queue_.push_back(std::move(g));
    }
    const std::uint64_t one = 1;
    (void)!::write(wake_fd_, &one, sizeof one);
  }

  std::vector<Item> take() {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<Item> out;
    out.swap(queue_);
    return out;
  }

 private:
  int wake_fd_;
  std::mutex mutex_;
  std::vector<Item> queue_;
};

/// Lifecycle commands are volatile: a command written before the component's lifecycle reader
/// matched the launcher's writer is lost, and the resend period (0.2 s) was spent waiting on
/// almost every start (a component's status reaches the launcher about when its reader
/// matches, either order). The participants whose reader matched since the last take() let
/// the loop resend to exactly those components at once.
class LifecycleMatches : public dds::DataWriterListener {
 public:
  explicit LifecycleMatches(int wake_fd) : wake_fd_(wake_fd) {}

  void on_publication_matched(dds::DataWriter*, const dds::PublicationMatchedStatus& status) override {
    if (status.current_count_change <= 0) return;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      matched_.push_back(eprosima::fastrtps::rtps::iHandle2GUID(status.last_subscription_handle).guidPrefix);
    }
    const std::uint64_t one = 1;
    (void)!::write(wake_fd_, &one, sizeof one);
  }

  std::vector<eprosima::fastrtps::rtps::GuidPrefix_t> take() {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<eprosima::fastrtps::rtps::GuidPrefix_t> out;
    out.swap(matched_);
    return out;
  }

 private:
  int wake_fd_;
  std::mutex mutex_;
  std::vector<eprosima::fastrtps::rtps::GuidPrefix_t> matched_;
};

/// The participants of other launches of this deployment that discovery has shown: every
/// launcher names its participant "pliant launch <deployment>" (participant_name_for), so
/// alone() can stop waiting once each of them has announced itself instead of always waiting
/// kAnnouncementWait.
class LaunchPeers : public dds::DomainParticipantListener {
 public:
  LaunchPeers(std::string participant_name, int wake_fd) : name_(std::move(participant_name)), wake_fd_(wake_fd) {}

  void on_participant_discovery(dds::DomainParticipant*, eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    if (info.status != eprosima::fastrtps::rtps::ParticipantDiscoveryInfo::DISCOVERED_PARTICIPANT) return;
    if (info.info.m_participantName.to_string() != name_) return;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      peers_.insert(info.info.m_guid.guidPrefix);
    }
    const std::uint64_t one = 1;
    (void)!::write(wake_fd_, &one, sizeof one);
  }

  std::set<eprosima::fastrtps::rtps::GuidPrefix_t> peers() {
    std::lock_guard<std::mutex> lock(mutex_);
    return peers_;
  }

 private:
  std::string name_;
  int wake_fd_;
  std::mutex mutex_;
  std::set<eprosima::fastrtps::rtps::GuidPrefix_t> peers_;
};

std::string participant_name_for(const std::string& deployment) { return "pliant launch " + deployment; }

/// The process `pid` runs as this launcher's user (its lock directory is this user's).
bool same_user(std::int32_t pid) {
  struct stat st {};
  return ::stat(fmt::format("/proc/{}", pid).c_str(), &st) == 0 && st.st_uid == ::getuid();
}

enum class Phase {
  kWaiting,      ///< not started yet: its `after` gate is closed
  kRunning,      ///< a process exists (pid > 0)
  kRespawnWait,  ///< exited, restart scheduled
  kDone,         ///< exited for good (status 0), or stopped
};

struct Instance {
  const dep::ComponentSpec* spec = nullptr;
  SpawnRequest request;
  bool clock_master = false;

  Phase phase = Phase::kWaiting;
  pid_t pid = -1;
  int out_fd = -1, err_fd = -1;
  /// Until the exec of the current process is known to have happened (exec_outcome()): the
  /// launcher forks every process without waiting for each exec in turn.
  int exec_fd = -1;
  LineSplitter out_lines, err_lines;
  int start_index = -1;  ///< position in the start order (first start; respawns keep it)
  int respawns = 0;
  int consecutive_respawns = 0;  ///< restarts since the last process that stayed up (backoff)
  /// The current process has been active: from then on its lifecycle is the user's
  /// (`pliant lifecycle`), the launcher no longer drives it.
  bool was_active = false;
  std::optional<TimePoint> finalized_exit;  ///< when it exited with status 0 after FINALIZED
  TimePoint spawned_at, down_since, respawn_at;

  /// Newest status of the current process (samples of earlier processes are ignored).
  std::optional<ComponentStatus> status;
  /// The current process's participant (from its status samples): whose lifecycle reader a
  /// new match of the launcher's writer is.
  std::optional<eprosima::fastrtps::rtps::GuidPrefix_t> participant;
  TimePoint last_heard;
  std::string last_message;  ///< newest non-empty status message of the current process
  bool configured_reported = false;
  bool hung = false;

  std::optional<LifecycleTransition> last_command;
  TimePoint next_command;

  int stop_signal = 0;  ///< strongest signal sent while stopping
  TimePoint signalled_at;

  /// Index of its container in Impl::containers; -1: a process of its own. In a container,
  /// the first member (the leader) holds the process fields (pid, output, respawn counts,
  /// stop signals); every member holds the container's pid and its own lifecycle fields.
  int container = -1;
  bool leader = false;
  /// The prefix of the process's output lines and of its process messages: the instance
  /// name, or the container's name for a container's leader.
  std::string label;

  const std::string& name() const { return spec->name; }
  bool has_state(LifecycleState s) const { return phase == Phase::kRunning && status && status->state() == s; }
  /// Owns a process of its own or a container's (not a container's other members).
  bool owns_process() const { return container < 0 || leader; }
};

/// A <container>: one pliant_container process running its members.
struct Container {
  const dep::ContainerSpec* spec = nullptr;
  std::vector<Instance*> members;  ///< deployment order; members.front() is the leader
  SpawnRequest request;
};
// Inputs still waiting for a writer, leaving out ports the deployment marks external="true"
// (their writer lives outside the deployment, or does not exist in this variant).
// A status entry of an output short of its readers ("port (topic, k of N readers)", the
// runner's --expect-readers) rather than of an input without a writer ("port (topic)").
bool is_output_entry(const std::string& entry) {
  static const std::string kTail = " readers)";
  return entry.size() > kTail.size() && entry.compare(entry.size() - kTail.size(), kTail.size(), kTail) == 0;
}
// Outputs whose readers in the deployment have not all matched yet.
std::vector<std::string> waiting_outputs(const Instance& inst) {
  std::vector<std::string> out;
  if (!inst.status) return out;
  for (const auto& entry : inst.status->unmatched_inputs())
    if (is_output_entry(entry)) out.push_back(inst.name() + "." + entry);
  return out;
}
std::vector<std::string> waiting_inputs(const Instance& inst) {
  std::vector<std::string> out;
  if (!inst.status) return out;
  for (const auto& entry : inst.status->unmatched_inputs()) {
    if (is_output_entry(entry)) continue;
    const std::string port = entry.substr(0, entry.find(' '));  // "port (topic)"
    const auto* mapping = inst.spec ? inst.spec->find_port(port) : nullptr;
    if (mapping && mapping->external) continue;
    out.push_back(entry);
  }
  return out;
}


// Stopping in reverse start order: a component gets SIGINT once the one started after it has
// exited, or has had kOrderedStep to do so. The ordering lets consumers (controllers) stop
// before the producers they depend on; the caps keep the whole ladder bounded however many
// components misbehave: after kOrderedWindow everyone left gets SIGINT at once.
constexpr double kOrderedStep = 0.5;
/// How long after the last component finalised and exited by itself the launcher still
/// waits for the Stop{shutdown} that probably made it do so (delivery order across processes
/// is not guaranteed), before it concludes "all components exited".
constexpr double kStopLinger = 1.0;
constexpr double kOrderedWindow = 1.5;

/// How long the members left in a component's process group (helpers it started) may take
/// to die after SIGKILL before the launcher reports them and stops waiting.
constexpr double kGroupReapBound = 2.0;
constexpr auto kGroupRecheck = std::chrono::milliseconds(100);

/// The process group of a component that exited while some of its members (helpers it
/// started) may still be alive. As a child subreaper the launcher inherits those helpers
/// when the component dies, so it can reap them and know when the group is empty.
struct LingeringGroup {
  pid_t pgid;
  std::string name;
  TimePoint since;
};

}  // namespace

struct Launcher::Impl {
  Impl(LaunchOptions o, std::FILE* out_, std::FILE* err_) : opt(std::move(o)), out(out_), err(err_) {}

  /// LaunchOptions::discovery_server with its port ("127.0.0.1" -> "127.0.0.1:11811"), as
  /// the children get it in ROS_DISCOVERY_SERVER.
  std::string server_address() const {
    return runtime::parse_discovery_server_listen_address(opt.discovery_server, "--discovery-server").str();
  }
  LaunchOptions opt;
  std::FILE* out;
  std::FILE* err;
  TimePoint start;
  /// The ready timeout counts from here: the end of setup (check, joining DDS, waiting for
  /// other launches' announcements), when the first component is started.
  TimePoint ready_from;
  TimePoint joined;  ///< the launcher's participant exists (alone() counts from here)
  TimePoint next_wake;

  dep::ParseResult parsed;
  const dep::Deployment* d = nullptr;
  std::set<std::string> all_names;
  std::vector<Instance> local;  ///< deployment order; never resized after setup (pointers to it are kept)
  std::vector<Container> containers;  ///< those with members on this host
  std::map<std::string, ComponentStatus> remote;  ///< newest status of instances started elsewhere
  std::vector<LingeringGroup> lingering;
  ShmJanitor shm_janitor;  ///< a dead child's shared memory (shm_cleanup.hpp: why respawns need it)
  std::size_t name_width = 0;

  int signal_fd = -1;
  int wake_fd = -1;
  // Declared before the DDS context so that they outlive it (the context's entities call them).
  std::unique_ptr<Mailbox<ComponentStatus>> status_mail;
  std::unique_ptr<Mailbox<TaskResult>> result_mail;
  std::unique_ptr<Mailbox<LaunchAnnouncement>> launch_mail;
  std::unique_ptr<Mailbox<Stop>> stop_mail;
  std::unique_ptr<LifecycleMatches> lifecycle_matches;
  std::unique_ptr<LaunchPeers> launch_peers;
  std::unique_ptr<runtime::DdsContext> dds_ctx;
  HostLaunchLock host_lock;  ///< held for the launcher's lifetime unless allow_concurrent
  dds::DataWriter* lifecycle_writer = nullptr;
  dds::DataWriter* launch_writer = nullptr;

  std::string run_id;
  std::string host_name;
  std::int64_t start_wall_ns = 0;
  std::set<std::string> ignored_runs;  ///< runs whose results were ignored (reported once each)
  std::uint64_t command_seq = 0;
  bool lifecycle_write_failed = false;  ///< reported once

  int next_start_index = 0;
  bool activating = false;
  bool all_active = false;
  std::optional<TimePoint> outputs_wait_since;  ///< when the master's start began to wait for outputs
  bool outputs_wait_reported = false;

  bool stopping = false;
  TimePoint stop_started;
  std::vector<Instance*> stop_order;
  std::size_t stop_next = 0;
  int signals_received = 0;
  int exit_code = kExitSuccess;
  std::string final_line;
  bool final_to_err = false;
  TimePoint ladder_at;  ///< the stop ladder starts then (later than stop_started after a Stop{shutdown})
  // For --json-result.
  std::string outcome;
  bool result_success = false;
  std::vector<ResultFigure> result_figures;
  std::string result_message, result_source;

  // ----------------------------------------------------------------------------------- output

  void print(const std::string& line) {
    std::fprintf(out, "%s\n", line.c_str());
    std::fflush(out);
  }
  void print_err(const std::string& line) {
    std::fflush(out);
    std::fprintf(err, "%s\n", line.c_str());
    std::fflush(err);
  }
  void print_component_line(const Instance& inst, std::string_view line) {
    std::fprintf(out, "%-*s | %.*s\n", static_cast<int>(name_width), inst.label.c_str(), static_cast<int>(line.size()),
                 line.data());
    std::fflush(out);
  }

  void wake_at(TimePoint t) { next_wake = std::min(next_wake, t); }
  double since_start(TimePoint now) const { return seconds(now - start); }

  // ------------------------------------------------------------------------------------ setup

  bool is_local(const dep::ComponentSpec& c) const {
    if (opt.host.empty()) return true;
    return c.host.empty() || c.host == "localhost" || c.host == opt.host;
  }

  std::optional<std::string> find_executable(const std::string& type, const std::vector<std::string>& dirs) const {
    for (const auto& dir : dirs) {
      const fs::path p = fs::path(dir) / type;
      std::error_code ec;
      if (fs::is_regular_file(p, ec) && ::access(p.c_str(), X_OK) == 0) return p.string();
    }
    return std::nullopt;
  }

  bool setup() {
    parsed = dep::load_deployment(opt.file, opt.args);
    const std::vector<std::string> dirs =
        opt.component_dirs.empty() ? dep::ExecutableDescribeProvider::default_search_dirs() : opt.component_dirs;
    dep::ExecutableDescribeProvider provider(dirs);
    dep::CheckOptions check_options;
    check_options.default_qos_file = runtime::default_profiles_file();
    check_options.module_dirs = dep::container_module_dirs(dirs);
    const dep::CheckReport report = dep::check_deployment(parsed, provider, check_options);
    if (!report.ok()) {
      for (const auto& e : report.errors) print_err(e.str());
      print_err(fmt::format("error: {}: {} error{}; nothing was started", opt.file, report.errors.size(),
                            report.errors.size() == 1 ? "" : "s"));
      return false;
    }
    d = &parsed.deployment;
    const std::string qos_file = d->qos_file.empty() ? runtime::default_profiles_file() : d->qos_file;
    const std::string clock_mode = opt.clock_mode.empty() ? dep::to_string(d->clock.mode) : opt.clock_mode;

    // Every port gets an explicit --remap: a default topic is relative to the instance's
    // group, which only the deployment knows. The check resolved them all.
    std::map<std::string, std::vector<std::pair<std::string, std::string>>> remaps;  // instance -> (port, topic)
    for (const auto& t : report.topics) {
      for (const auto& e : t.endpoints) remaps[e.instance].emplace_back(e.port, t.name);
    }
    // The readers the deployment wires to each output: sim time starts (the clock master is
    // activated) once they have matched, so that the first samples are not written to nobody.
    std::map<std::string, std::vector<std::pair<std::string, int>>> readers_of;  // instance -> (port, n)
    for (const auto& t : report.topics) {
      const int readers = opt.extra_readers + static_cast<int>(
          std::count_if(t.endpoints.begin(), t.endpoints.end(), [](const dep::Endpoint& e) { return !e.writer; }));
      if (readers == 0) continue;
      for (const auto& e : t.endpoints)
        if (e.writer) readers_of[e.instance].emplace_back(e.port, readers);
    }

    local.reserve(d->components.size());
    for (const auto& c : d->components) {
      all_names.insert(c.name);
      if (!is_local(c)) continue;
      Instance inst;
      inst.spec = &c;
      inst.clock_master = d->clock.kind == dep::ClockKind::sim && c.name == d->clock.master;
      const auto exe = find_executable(c.type, dirs);
      if (!exe) {
        print_err(fmt::format("error: {}: component '{}': no executable '{}' in {}", c.location.str(), c.name, c.type,
                              dep::join(dirs)));
        return false;
      }
      auto& a = inst.request.args;
      inst.request.executable = *exe;
      inst.request.wait_for_exec = false;
      a = {"--name", c.name, "--deployment", d->name, "--run-id", run_id, "--domain", std::to_string(d->domain),
           "--clock", d->clock.kind == dep::ClockKind::sim ? "sim" : "wall"};
      // Every follower runs the mode's protocol (lockstep: it answers grants), not only the master.
      if (d->clock.kind == dep::ClockKind::sim) a.insert(a.end(), {"--clock-mode", clock_mode});
      if (inst.clock_master) {
        a.insert(a.end(), {"--clock-master", "--real-time-factor", fmt::format("{}", d->clock.real_time_factor),
                           "--sim-step", fmt::format("{}", d->clock.sim_step)});
      }
      if (!qos_file.empty()) a.insert(a.end(), {"--qos-file", qos_file});
      if (!c.host.empty() && c.host != "localhost") a.insert(a.end(), {"--host", c.host});
      for (const auto& p : c.params) a.insert(a.end(), {"--param", p.name + "=" + p.value});
      for (const auto& [port, topic] : remaps[c.name]) a.insert(a.end(), {"--remap", port + "=" + topic});
      // The gate before sim time starts, and before a wall-clock deployment is activated when
      // readers outside it count (--record: the recorder).
      if (d->clock.kind == dep::ClockKind::sim || opt.extra_readers > 0) {
        for (const auto& [port, readers] : readers_of[c.name])
          a.insert(a.end(), {"--expect-readers", port + "=" + std::to_string(readers)});
      }
      // A task result must reach this launcher and the outside readers (the recorder) before
      // its writer goes.
      if (opt.extra_readers > 0)
        a.insert(a.end(), {"--expect-result-readers", std::to_string(1 + opt.extra_readers)});
      for (const auto& m : c.ports) {
        if (!m.qos.empty()) a.insert(a.end(), {"--qos", m.name + "=" + m.qos});
      }
      // The clients of this launcher's server (the runtime reads it; a deployment's <env> may
      // still point a component elsewhere, as it comes later and wins).
      if (!opt.discovery_server.empty())
        inst.request.env.emplace_back(runtime::kDiscoveryServerEnv, server_address());
      // Its own RTPS participant id (DdsOptions::participant_id): no port probe from id 0 while
      // the other processes of the launch come up. 1 + its place in the deployment: the
      // launcher, up first, usually has 0; a taken id falls back to the probe.
      inst.request.env.emplace_back(runtime::kParticipantIdEnv, std::to_string(1 + local.size()));
      for (const auto& e : c.env) inst.request.env.emplace_back(e.name, e.value);
      inst.request.scheduling = c.scheduling;
      inst.label = c.name;
      // The launcher prefixes every line with the instance name; the component leaves it out.
      // In a container the lines of several components share one output: each keeps its name.
      if (c.container.empty()) inst.request.env.emplace_back("PLIANT_LOG_PREFIXED", "1");
      name_width = std::max(name_width, c.name.size());
      local.push_back(std::move(inst));
    }
    // Lockstep start gate (runner.cpp): the master's first grant waits for the joining reply
    // of every participant: each sim-clock component of this host, or its container when the
    // container's clock hub answers for its members (clock_hub.hpp; PLIANT_CONTAINER_CLOCK=
    // members: each member). Components on other hosts are started by their own launcher and
    // are not counted: they join whenever their replies arrive, as before.
    if (d->clock.kind == dep::ClockKind::sim && clock_mode == "lockstep") {
      const auto master = std::find_if(local.begin(), local.end(), [](const Instance& i) { return i.clock_master; });
      if (master != local.end()) {
        auto hub_on = [&](const std::string& container) {
          std::string mode;
          if (const char* e = std::getenv("PLIANT_CONTAINER_CLOCK")) mode = e;
          for (const auto& c : d->components) {  // the deployment's env wins (one per container: pliant check)
            if (c.container != container) continue;
            for (const auto& e : c.env)
              if (e.name == "PLIANT_CONTAINER_CLOCK") mode = e.value;
          }
          return mode != "members";
        };
        std::vector<std::string> followers;
        for (const auto& inst : local) {
          if (inst.clock_master) continue;
          const std::string& c = inst.spec->container;
          const std::string who = !c.empty() && hub_on(c) ? c : inst.spec->name;
          if (std::find(followers.begin(), followers.end(), who) == followers.end()) followers.push_back(who);
        }
        if (!followers.empty())
          master->request.args.insert(master->request.args.end(), {"--lockstep-followers", dep::join(followers, ",")});
      }
    }
    if (!setup_containers(dirs, qos_file)) return false;

    if (!opt.allow_concurrent && !lock_this_host()) return false;
    status_mail = std::make_unique<Mailbox<ComponentStatus>>(wake_fd);
    result_mail = std::make_unique<Mailbox<TaskResult>>(wake_fd);
    launch_mail = std::make_unique<Mailbox<LaunchAnnouncement>>(wake_fd);
    stop_mail = std::make_unique<Mailbox<Stop>>(wake_fd);
    lifecycle_matches = std::make_unique<LifecycleMatches>(wake_fd);
    launch_peers = std::make_unique<LaunchPeers>(participant_name_for(d->name), wake_fd);
    try {
      runtime::DdsOptions o;
      o.domain = d->domain;
      o.profiles_file = qos_file;
      o.participant_name = participant_name_for(d->name);
      o.listener = launch_peers.get();
      // The launcher writes only the framework's small samples (lifecycle, stop, launch).
      o.shm_segment_size = runtime::kMinComponentShmSegment;
      if (!opt.discovery_server.empty()) {
        o.discovery = "server";
        o.discovery_servers = server_address();
      }
      dds_ctx = std::make_unique<runtime::DdsContext>(o);
      joined = SteadyClock::now();
      lifecycle_writer =
          dds_ctx->create_writer(dds_ctx->topic<LifecycleCommand>(runtime::topics::kLifecycle), "reliable",
                                 lifecycle_matches.get(), dds::StatusMask::publication_matched());
      dds_ctx->create_reader(dds_ctx->topic<ComponentStatus>(runtime::topics::kStatus), "latched", status_mail.get(),
                             dds::StatusMask::data_available());
      dds_ctx->create_reader(dds_ctx->topic<TaskResult>(runtime::topics::kTaskResult), "latched", result_mail.get(),
                             dds::StatusMask::data_available());
      dds_ctx->create_reader(dds_ctx->topic<Stop>(runtime::topics::kStop), "latched", stop_mail.get(),
                             dds::StatusMask::data_available());
      dds_ctx->create_reader(dds_ctx->topic<LaunchAnnouncement>(runtime::topics::kLaunch), "latched",
                             launch_mail.get(), dds::StatusMask::data_available());
      launch_writer = dds_ctx->create_writer(dds_ctx->topic<LaunchAnnouncement>(runtime::topics::kLaunch), "latched");
      LaunchAnnouncement me;
      me.run_id(run_id);
      me.deployment(d->name);
      me.file(opt.file);
      me.host(host_name);
      me.pid(static_cast<std::int32_t>(::getpid()));
      me.started_wall_ns(start_wall_ns);
      me.concurrent(opt.allow_concurrent);
      if (!launch_writer->write(&me)) {  // Fast DDS 2.9: write() returns bool
        print_err(fmt::format("warning: could not announce this launch on {}: another launch of '{}' will not see it",
                              runtime::topics::kLaunch, d->name));
      }
    } catch (const std::exception& e) {
      print_err(fmt::format("error: cannot join DDS domain {}: {}; nothing was started", d->domain, e.what()));
      return false;
    }

    std::string elsewhere;
    for (const auto& c : d->components) {
      if (!is_local(c)) elsewhere += fmt::format("{}{} (host {})", elsewhere.empty() ? "" : ", ", c.name, c.host);
    }
    if (!opt.allow_concurrent && !alone()) return false;
    print(fmt::format("launch {}: deployment '{}', domain {}, {} clock, {} component{} on this host{}; run {}", opt.file,
                      d->name, d->domain,
                      d->clock.kind == dep::ClockKind::sim
                          ? fmt::format("sim ({}, rtf {:g})", opt.clock_mode.empty() ? dep::to_string(d->clock.mode)
                                                                                      : opt.clock_mode,
                                        d->clock.real_time_factor)
                          : std::string("wall"),
                      local.size(),
                      local.size() == 1 ? "" : "s", elsewhere.empty() ? "" : "; started elsewhere: " + elsewhere,
                      run_id));
    if (!opt.discovery_server.empty())
      print(fmt::format("discovery server {} (this launcher; tools: {}={} pliant topic list)", server_address(),
                        runtime::kDiscoveryServerEnv, server_address()));
    return true;
  }

  /// One pliant_container per <container> with members on this host: its command line carries
  /// each member's own (the one its executable would get) after `--component TYPE COUNT`.
  bool setup_containers(const std::vector<std::string>& dirs, const std::string& qos_file) {
    for (auto& inst : local) {
      if (inst.spec->container.empty()) continue;
      auto it = std::find_if(containers.begin(), containers.end(),
                             [&](const Container& k) { return k.spec->name == inst.spec->container; });
      if (it == containers.end()) {
        Container k;
        k.spec = d->find_container(inst.spec->container);
        containers.push_back(std::move(k));
        it = std::prev(containers.end());
      }
      inst.container = static_cast<int>(it - containers.begin());
      it->members.push_back(&inst);
    }
    if (containers.empty()) return true;
    const auto exe = find_executable("pliant_container", dirs);
    if (!exe) {
      print_err(fmt::format("error: {}: container '{}': no executable 'pliant_container' in {}",
                            containers.front().spec->location.str(), containers.front().spec->name, dep::join(dirs)));
      return false;
    }
    for (auto& k : containers) {
      Instance& leader = *k.members.front();
      leader.leader = true;
      leader.label = k.spec->name;
      name_width = std::max(name_width, k.spec->name.size());
      auto& a = k.request.args;
      k.request.executable = *exe;
      k.request.wait_for_exec = false;
      a = {"--container", k.spec->name, "--domain", std::to_string(d->domain)};
      if (!qos_file.empty()) a.insert(a.end(), {"--qos-file", qos_file});
      for (const auto& m : dep::container_module_dirs(dirs)) a.insert(a.end(), {"--module-dir", m});
      for (Instance* m : k.members) {
        a.insert(a.end(), {"--component", m->spec->type, std::to_string(m->request.args.size())});
        a.insert(a.end(), m->request.args.begin(), m->request.args.end());
        // One environment (pliant check refused conflicting values).
        for (const auto& e : m->request.env) {
          if (std::none_of(k.request.env.begin(), k.request.env.end(), [&](const auto& x) { return x.first == e.first; }))
            k.request.env.push_back(e);
        }
      }
    }
    return true;
  }

  /// Same-host exclusion, exact (host_launch_lock.hpp): false, with the refusal printed, when
  /// another launcher of this deployment on this domain runs on this host.
  bool lock_this_host() {
    try {
      LaunchLockHolder me;
      me.pid = static_cast<std::int32_t>(::getpid());
      me.run_id = run_id;
      me.file = opt.file;
      me.started_wall_ns = start_wall_ns;
      auto attempt = HostLaunchLock::try_acquire(d->domain, d->name, me);
      if (attempt.lock) {
        host_lock = std::move(*attempt.lock);
        return true;
      }
      refuse_concurrent(attempt.holder->pid, host_name, attempt.holder->file, attempt.holder->run_id,
                        attempt.holder->started_wall_ns);
    } catch (const std::exception& e) {
      print_err(fmt::format("error: {}; nothing was started", e.what()));
    }
    return false;
  }

  void refuse_concurrent(std::int32_t pid, const std::string& host, const std::string& file,
                         const std::string& other_run, std::int64_t other_started_wall_ns) {
    exit_code = kExitConcurrent;
    final_line = fmt::format(
        "error: deployment '{}' is already running on domain {}: launched by pid {} on host {} ({}, run {}, "
        "started {:.1f} s ago); stop it with 'pliant stop {}', use another domain (domain:=N), or start this "
        "one with --allow-concurrent",
        d->name, d->domain, pid, host, file, other_run,
        static_cast<double>(start_wall_ns - other_started_wall_ns) * 1e-9, d->name);
    print_err(final_line);
    outcome = "refused";
  }

  /// Waits for the announcements of other launches of this deployment on the domain: at least
  /// kDiscoveryWindow from joining, then until every launcher of this deployment that
  /// discovery found (LaunchPeers) has announced, at most kAnnouncementWait from joining.
  /// Of two launches that see each other the older one (start time, then run id) runs on:
  /// both announce before they wait, so two launches started together cannot both start.
  bool alone() {
    // Hosting the discovery server (--discovery-server), this launcher can discover only that
    // server's clients, and none exists before it starts them: another launch of this deployment
    // is invisible to it however long it waits (on this host the lock above settles it exactly).
    // Waiting kDiscoveryWindow would only delay the start (a quarter of a 40-process launch's
    // 3 s budget).
    if (!opt.discovery_server.empty()) return true;
    const TimePoint deadline = joined + from_seconds(kAnnouncementWait);
    const TimePoint window_end = joined + from_seconds(kDiscoveryWindow);
    std::set<eprosima::fastrtps::rtps::GuidPrefix_t> announced;
    for (;;) {
      for (const auto& m : launch_mail->take()) {
        const LaunchAnnouncement& a = m.sample;
        announced.insert(m.writer);
        if (a.deployment() != d->name || a.run_id() == run_id) continue;
        if (a.host() == host_name) {
          // A launcher killed with SIGKILL leaves its latched announcement until its lease ends.
          if (::kill(a.pid(), 0) != 0 && errno == ESRCH) continue;
          // This host's exclusive launches are settled by the lock this launcher holds.
          if (!a.concurrent() && host_lock.held() && same_user(a.pid())) continue;
        }
        const bool older = a.started_wall_ns() != start_wall_ns ? a.started_wall_ns() < start_wall_ns
                                                                : a.run_id() < run_id;
        if (!older) continue;
        refuse_concurrent(a.pid(), a.host(), a.file(), a.run_id(), a.started_wall_ns());
        return false;
      }
      const TimePoint now = SteadyClock::now();
      if (now >= window_end) {
        const auto peers = launch_peers->peers();
        if (std::includes(announced.begin(), announced.end(), peers.begin(), peers.end())) return true;
      }
      const TimePoint until = now < window_end ? window_end : deadline;
      const auto left = std::chrono::ceil<std::chrono::milliseconds>(until - now).count();
      if (now >= deadline) return true;
      // Signals wait in the signalfd for the main loop (at most kAnnouncementWait later); it
      // holds SIGCHLDs of the describe runs anyway, so it cannot end this wait early.
      pollfd fd{wake_fd, POLLIN, 0};
      if (::poll(&fd, 1, static_cast<int>(left)) > 0) {
        std::uint64_t n;
        (void)!::read(wake_fd, &n, sizeof n);
      }
    }
  }

  // -------------------------------------------------------------------------- status lookups

  /// A wall-clock deployment waits for its outputs' readers before activation only when
  /// readers outside it count (LaunchOptions::extra_readers: the recorder of --record).
  bool wall_output_gate() const { return d->clock.kind != dep::ClockKind::sim && opt.extra_readers > 0; }

  /// Before sim time starts (with wall_output_gate(): before anyone is activated): every local
  /// output has matched the readers the deployment wires to it and the extra readers (a
  /// reliable writer drops what it wrote before its reader matched: under load the writer's
  /// side of a match can come 100s of ms after the reader's), or kOutputMatchWait
  /// has passed since everything else was ready (a reader with incompatible QoS never
  /// matches; it is reported, not waited for forever).
  bool outputs_matched_or_waited(TimePoint now) {
    std::vector<std::string> waiting;
    for (const auto& i : local) {
      if (i.phase != Phase::kRunning) continue;
      const auto w = waiting_outputs(i);
      waiting.insert(waiting.end(), w.begin(), w.end());
    }
    if (waiting.empty()) {
      // On a wall clock the gate is asked again for a respawned component: its new writers
      // get their own bounded wait (and warning) for the recorder.
      if (wall_output_gate()) outputs_wait_since.reset(), outputs_wait_reported = false;
      return true;
    }
    if (!outputs_wait_since) outputs_wait_since = now;
    if (now - *outputs_wait_since < from_seconds(kOutputMatchWait)) {
      wake_at(*outputs_wait_since + from_seconds(kOutputMatchWait));
      return false;
    }
    if (!outputs_wait_reported) {
      outputs_wait_reported = true;
      print_err(fmt::format("warning: {} although {} output{} still miss{} readers after {:g} s: {}",
                            wall_output_gate() ? "activating the components" : "starting sim time", waiting.size(),
                            waiting.size() == 1 ? "" : "s", waiting.size() == 1 ? "es" : "", kOutputMatchWait,
                            dep::join(waiting)));
    }
    return true;
  }

  Instance* find_local(const std::string& name) {
    for (auto& i : local)
      if (i.name() == name) return &i;
    return nullptr;
  }

  /// The newest lifecycle state of any instance of the deployment (local: of its current process).
  std::optional<LifecycleState> state_of(const std::string& name) {
    if (Instance* i = find_local(name)) {
      if (i->phase == Phase::kRunning && i->status) return i->status->state();
      return std::nullopt;
    }
    const auto it = remote.find(name);
    if (it == remote.end()) return std::nullopt;
    return it->second.state();
  }

  /// Names the `after` dependencies that are not configured yet; empty when the gate is open.
  /// Fellow members of a container are `inside` gates: they hold the member's configure
  /// step, not the container's start (the container starts them all); the others are
  /// `outside` gates (for a process of its own, all of them).
  enum class Gates { kOutside, kInside };
  std::vector<std::string> closed_gates(const Instance& inst, Gates which) {
    std::vector<std::string> waiting;
    for (const auto& a : inst.spec->after) {
      const auto* dep = d->find_component(a);
      const bool fellow = !inst.spec->container.empty() && dep && dep->container == inst.spec->container;
      if (fellow != (which == Gates::kInside)) continue;
      const auto s = state_of(a);
      if (s == LifecycleState::INACTIVE || s == LifecycleState::ACTIVE) continue;
      std::string where;
      if (!find_local(a)) {
        where = dep && !dep->host.empty() ? fmt::format("on host {}, ", dep->host) : std::string("elsewhere, ");
      }
      waiting.push_back(fmt::format("'{}' ({}{})", a, where, s ? pliant::runtime::to_string(*s) : "no status yet"));
    }
    return waiting;
  }

  /// Why `inst` is not active, for the ready-timeout report.
  std::string explain(Instance& inst) {
    switch (inst.phase) {
      case Phase::kWaiting:
        if (inst.container >= 0 && closed_gates(inst, Gates::kOutside).empty()) {
          const Container& k = containers[static_cast<std::size_t>(inst.container)];
          std::vector<std::string> held;
          for (const Instance* m : k.members) {
            if (const auto g = closed_gates(*m, Gates::kOutside); !g.empty())
              held.push_back(fmt::format("{} waits for {}", m->name(), dep::join(g)));
          }
          return fmt::format("not started: its container '{}' has not started ({})", k.spec->name,
                             held.empty() ? std::string("members restarting") : dep::join(held));
        }
        return "not started: waiting for " + dep::join(closed_gates(inst, Gates::kOutside)) + " to be configured";
      case Phase::kRespawnWait:
        return fmt::format("restarting (respawn {}/{})", inst.respawns, inst.spec->respawn.retries_text());
      case Phase::kDone: return "exited";
      case Phase::kRunning: break;
    }
    if (!inst.status) {
      return fmt::format("started (pid {}) but published no status on {} yet", inst.pid, runtime::topics::kStatus);
    }
    const auto& s = *inst.status;
    std::string why = pliant::runtime::to_string(s.state());
    if (s.state() == LifecycleState::UNCONFIGURED) why = "not configured (unconfigured)";
    if (s.state() == LifecycleState::INACTIVE) why = "configured (inactive), not active";
    if (const auto waiting = waiting_inputs(inst); !waiting.empty()) {
      why += fmt::format("; no writer matched for input{} {}", waiting.size() == 1 ? "" : "s", dep::join(waiting));
    }
    if (!s.message().empty()) why += ": " + s.message();
    return why;
  }

  // ----------------------------------------------------------------------------- processes

  void spawn(Instance& inst, TimePoint now) {
    if (inst.container >= 0) return spawn_container(containers[static_cast<std::size_t>(inst.container)], now);
    std::string error;
    const auto p = spawn_process(inst.request, &error);
    if (!p) {
      fail(inst, error);
      return;
    }
    const bool respawn = inst.start_index >= 0;
    if (!respawn) inst.start_index = next_start_index++;
    inst.phase = Phase::kRunning;
    inst.pid = p->pid;
    inst.out_fd = p->stdout_fd;
    inst.err_fd = p->stderr_fd;
    inst.exec_fd = p->exec_fd;
    inst.spawned_at = now;
    inst.status.reset();
    inst.participant.reset();
    inst.last_message.clear();
    inst.configured_reported = false;
    inst.hung = false;
    inst.was_active = false;
    inst.last_command.reset();
    print(respawn ? fmt::format("started {} (pid {}, respawn {}/{}) {:.2f} s after it exited", inst.name(), inst.pid,
                                inst.respawns, inst.spec->respawn.retries_text(), seconds(now - inst.down_since))
                  : fmt::format("started {} (pid {})", inst.name(), inst.pid));
  }

  /// Starts a container once every member may start (its `after` gates are open); the
  /// members share its pid and their lifecycles start over together.
  void spawn_container(Container& k, TimePoint now) {
    Instance& leader = *k.members.front();
    for (Instance* m : k.members) {
      if (m->phase != Phase::kWaiting && m->phase != Phase::kRespawnWait) return;
      if (!closed_gates(*m, Gates::kOutside).empty()) return;
    }
    std::string error;
    const auto p = spawn_process(k.request, &error);
    if (!p) {
      begin_stop(kExitError, fmt::format("error: container '{}' failed: {}", k.spec->name, error), true,
                 fmt::format("container '{}' failed", k.spec->name));
      outcome = "error";
      return;
    }
    const bool respawn = leader.start_index >= 0;
    leader.out_fd = p->stdout_fd;
    leader.err_fd = p->stderr_fd;
    leader.exec_fd = p->exec_fd;
    std::string names;
    for (Instance* m : k.members) names += (names.empty() ? "" : ", ") + m->name();
    print(respawn ? fmt::format("started container {} (pid {}, respawn {}/{}) {:.2f} s after it exited: {}",
                                k.spec->name, p->pid, leader.respawns, k.spec->respawn.retries_text(),
                                seconds(now - leader.down_since), names)
                  : fmt::format("started container {} (pid {}): {}", k.spec->name, p->pid, names));
    for (Instance* m : k.members) {
      if (m->start_index < 0) m->start_index = next_start_index++;
      m->phase = Phase::kRunning;
      m->pid = p->pid;
      m->spawned_at = now;
      m->status.reset();
      m->participant.reset();
      m->last_message.clear();
      m->configured_reported = false;
      m->hung = false;
      m->was_active = false;
      m->last_command.reset();
      m->respawns = leader.respawns;
      print(fmt::format("started {} (pid {}, in container {})", m->name(), p->pid, k.spec->name));
    }
  }

  /// Reports a failed exec of `inst`'s process (of its container for a leader) as the spawn
  /// failure it is; `block` after the process has exited.
  void check_exec(Instance& inst, bool block) {
    if (inst.exec_fd < 0) return;
    const bool in_container = inst.container >= 0;
    const auto& exe = in_container ? containers[static_cast<std::size_t>(inst.container)].request.executable
                                   : inst.request.executable;
    const auto failure = exec_outcome(inst.exec_fd, exe, block);
    if (!failure || failure->empty()) return;
    if (!in_container) return fail(inst, *failure);
    const std::string& name = containers[static_cast<std::size_t>(inst.container)].spec->name;
    begin_stop(kExitError, fmt::format("error: container '{}' failed: {}", name, *failure), true,
               fmt::format("container '{}' failed", name));
    outcome = "error";
  }

  void close_output(Instance& inst) {
    for (auto [fd, lines] : {std::pair{&inst.out_fd, &inst.out_lines}, std::pair{&inst.err_fd, &inst.err_lines}}) {
      if (*fd < 0) continue;
      drain_fd(*fd, *lines, [&](std::string_view l) { print_component_line(inst, l); });
      lines->flush([&](std::string_view l) { print_component_line(inst, l); });
      ::close(*fd);
      *fd = -1;
    }
  }

  void read_output(Instance& inst, int fd) {
    const bool is_out = fd == inst.out_fd;
    LineSplitter& lines = is_out ? inst.out_lines : inst.err_lines;
    if (!drain_fd(fd, lines, [&](std::string_view l) { print_component_line(inst, l); })) {
      lines.flush([&](std::string_view l) { print_component_line(inst, l); });
      ::close(fd);
      (is_out ? inst.out_fd : inst.err_fd) = -1;
    }
  }

  void reap(TimePoint now) {
    for (auto& inst : local) {
      if (inst.pid <= 0 || !inst.owns_process()) continue;
      int status = 0;
      const pid_t r = ::waitpid(inst.pid, &status, WNOHANG);
      if (r != inst.pid) {
        check_exec(inst, false);  // closes the pipe once the exec has happened
        continue;
      }
      check_exec(inst, true);  // a failed exec is a spawn failure, not a crash to respawn
      // The last status (e.g. FAILED with its reason) was acknowledged before the process
      // exited, but may still sit in the mailbox: take it first, for the error message.
      handle_mail();
      on_exit(inst, status, now);
    }
    reap_lingering(now);
  }

  void reap_lingering(TimePoint now) {
    for (auto it = lingering.begin(); it != lingering.end();) {
      siginfo_t info;
      for (;;) {
        info.si_pid = 0;
        if (::waitid(P_PGID, static_cast<id_t>(it->pgid), &info, WEXITED | WNOHANG) != 0 || info.si_pid == 0) break;
      }
      if (::kill(-it->pgid, 0) != 0 && errno == ESRCH) {
        it = lingering.erase(it);
      } else if (now - it->since >= from_seconds(kGroupReapBound)) {
        print_err(fmt::format("warning: processes started by {} (process group {}) survived SIGKILL for {:g} s; "
                              "no longer waiting for them",
                              it->name, it->pgid, kGroupReapBound));
        it = lingering.erase(it);
      } else {
        // Their exit normally wakes the loop (SIGCHLD, they are our children now); this
        // re-check covers members that are not.
        wake_at(now + kGroupRecheck);
        ++it;
      }
    }
  }

  void on_exit(Instance& inst, int wait_status, TimePoint now) {
    if (inst.container >= 0) return on_container_exit(containers[static_cast<std::size_t>(inst.container)], wait_status, now);
    close_output(inst);
    // Helpers the component started live in its process group; none may outlive it. The
    // group id cannot have been reused: the kernel does not hand out an id still in use as
    // a group, and a group with members left keeps it in use.
    if (::kill(-inst.pid, SIGKILL) == 0) lingering.push_back({inst.pid, inst.name(), now});
    const pid_t pid = inst.pid;
    if (auto shm = shm_janitor.after_death(pid).summary(fmt::format("{} (pid {})", inst.name(), pid)); !shm.empty()) print(shm);
    inst.pid = -1;
    inst.phase = Phase::kDone;
    inst.down_since = now;
    if (stopping) return;

    std::string what = describe_wait_status(wait_status);
    if (inst.hung) what += fmt::format(" (killed: no status for {:g} s)", inst.spec->heartbeat_timeout_s);
    const std::string message = inst.last_message;
    const bool finalized = inst.status && inst.status->state() == LifecycleState::FINALIZED;
    inst.status.reset();
    const bool clean_exit = WIFEXITED(wait_status) && WEXITSTATUS(wait_status) == 0;
    if (finalized && clean_exit) {
      // Shut down on purpose (`pliant lifecycle <name> shutdown`): not a crash to repair.
      print(fmt::format("{} (pid {}) finalized and {}; not restarting it", inst.name(), pid, what));
      inst.finalized_exit = now;
      return;
    }
    const auto& policy = inst.spec->respawn;
    if (policy.enabled && (policy.unlimited() || inst.respawns < policy.max_retries)) {
      ++inst.respawns;
      // A process that stayed up long enough starts the backoff again.
      if (now - inst.spawned_at >= from_seconds(dep::RespawnPolicy::kBackoffReset)) inst.consecutive_respawns = 0;
      ++inst.consecutive_respawns;
      const double delay = policy.delay_for(inst.consecutive_respawns);
      inst.phase = Phase::kRespawnWait;
      inst.respawn_at = now + from_seconds(delay);
      print(fmt::format("respawn {} ({}/{}): {}; next start in {:g} s", inst.name(), inst.respawns,
                        policy.retries_text(), what, delay));
      return;
    }
    if (!message.empty() && !inst.hung) what += ": " + message;
    if (policy.enabled) {
      fail(inst, fmt::format("{} (pid {}; gave up after {} respawn{})", what, pid, policy.max_retries,
                             policy.max_retries == 1 ? "" : "s"));
    } else if (WIFEXITED(wait_status) && WEXITSTATUS(wait_status) == 0) {
      print(fmt::format("{} (pid {}) {}", inst.name(), pid, what));
    } else {
      fail(inst, fmt::format("{} (pid {})", what, pid));
    }
  }

  /// The container's process ended: every member is down with it; the container's respawn
  /// policy restarts them all, or the run fails naming the container and why.
  void on_container_exit(Container& k, int wait_status, TimePoint now) {
    Instance& leader = *k.members.front();
    close_output(leader);
    const pid_t pid = leader.pid;
    if (::kill(-pid, SIGKILL) == 0) lingering.push_back({pid, k.spec->name, now});
    if (auto shm = shm_janitor.after_death(pid).summary(fmt::format("container {} (pid {})", k.spec->name, pid)); !shm.empty())
      print(shm);
    bool hung = false, finalized = true;
    std::string message;  // of a failed member first, else any member's newest
    for (Instance* m : k.members) {
      hung = hung || m->hung;
      finalized = finalized && m->status && m->status->state() == LifecycleState::FINALIZED;
      const bool failed = m->status && m->status->state() == LifecycleState::FAILED;
      if (!m->last_message.empty() && (message.empty() || failed))
        message = fmt::format("{}: {}", m->name(), m->last_message);
      m->pid = -1;
      m->phase = Phase::kDone;
      m->down_since = now;
    }
    if (stopping) return;
    std::string what = describe_wait_status(wait_status);
    if (hung) what += " (killed: a component published no status within its heartbeat timeout)";
    for (Instance* m : k.members) m->status.reset();
    const bool clean_exit = WIFEXITED(wait_status) && WEXITSTATUS(wait_status) == 0;
    if (finalized && clean_exit) {
      print(fmt::format("container {} (pid {}) finalized and {}; not restarting it", k.spec->name, pid, what));
      for (Instance* m : k.members) m->finalized_exit = now;
      return;
    }
    const auto& policy = k.spec->respawn;
    if (policy.enabled && (policy.unlimited() || leader.respawns < policy.max_retries)) {
      ++leader.respawns;
      if (now - leader.spawned_at >= from_seconds(dep::RespawnPolicy::kBackoffReset)) leader.consecutive_respawns = 0;
      ++leader.consecutive_respawns;
      const double delay = policy.delay_for(leader.consecutive_respawns);
      for (Instance* m : k.members) {
        m->phase = Phase::kRespawnWait;
        m->respawn_at = now + from_seconds(delay);
        m->respawns = leader.respawns;
      }
      print(fmt::format("respawn container {} ({}/{}): {}; next start in {:g} s", k.spec->name, leader.respawns,
                        policy.retries_text(), what, delay));
      return;
    }
    if (!message.empty() && !hung) what += ": " + message;
    if (clean_exit && !policy.enabled) {
      print(fmt::format("container {} (pid {}) {}", k.spec->name, pid, what));
      return;
    }
    outcome = "error";
    begin_stop(kExitError,
               policy.enabled ? fmt::format("error: container '{}' failed: {} (pid {}; gave up after {} respawn{})",
                                            k.spec->name, what, pid, policy.max_retries,
                                            policy.max_retries == 1 ? "" : "s")
                              : fmt::format("error: container '{}' failed: {} (pid {})", k.spec->name, what, pid),
               true, fmt::format("container '{}' failed", k.spec->name));
  }

  void signal_group(Instance& inst, int sig, TimePoint now) {
    if (inst.pid <= 0) return;
    ::kill(-inst.pid, sig);
    inst.stop_signal = sig;
    inst.signalled_at = now;
  }

  // ------------------------------------------------------------------------------- DDS input

  void send(Instance& inst, LifecycleTransition t, TimePoint now) {
    if (inst.last_command == t && now < inst.next_command) {
      wake_at(inst.next_command);
      return;
    }
    LifecycleCommand cmd;
    cmd.deployment(d->name);
    cmd.target(inst.name());
    cmd.transition(t);
    cmd.seq(++command_seq);
    cmd.run_id(run_id);  // a concurrent run's components of the same names must not obey
    cmd.source("launcher");
    if (!lifecycle_writer->write(&cmd) && !lifecycle_write_failed) {
      // Volatile and resent while the state does not move: one failure is not fatal, but say it.
      lifecycle_write_failed = true;
      print_err(fmt::format("warning: a lifecycle command to {} could not be written; resending", inst.name()));
    }
    inst.last_command = t;
    inst.next_command = now + from_seconds(opt.resend_period_s);
    wake_at(inst.next_command);
  }

  void on_status(const ComponentStatus& s, TimePoint received, const eprosima::fastrtps::rtps::GuidPrefix_t& writer) {
    if (s.deployment() != d->name || !all_names.count(s.name())) return;
    // Another run of the same deployment (--allow-concurrent, or an earlier launch's
    // latched sample); "" is a component started by hand.
    if (!s.run_id().empty() && s.run_id() != run_id) return;
    Instance* inst = find_local(s.name());
    if (!inst) {
      remote[s.name()] = s;
      return;
    }
    // Status is latched and keyed by name: samples of an earlier process of this instance
    // (or of the same deployment launched elsewhere) must not count for the current one.
    if (inst->phase != Phase::kRunning || s.pid() != inst->pid) return;
    const std::optional<LifecycleState> before = inst->status ? std::optional(inst->status->state()) : std::nullopt;
    inst->status = s;
    inst->participant = writer;
    inst->last_heard = received;
    if (!s.message().empty() && s.message() != inst->last_message) {
      inst->last_message = s.message();
      // The component could not deliver its task result: nobody would ever receive one.
      if (!stopping && s.message().rfind("result lost", 0) == 0) {
        outcome = "error";
        begin_stop(kExitError,
                   fmt::format("error: result lost: component '{}' could not publish its task result: {}",
                               inst->name(), s.message()),
                   true, fmt::format("component '{}' lost its task result", inst->name()));
        return;
      }
    }
    if (s.state() == LifecycleState::ACTIVE) inst->was_active = true;
    if (before == s.state()) return;
    if (before == LifecycleState::ACTIVE) inst->down_since = received;
    if (stopping) return;
    switch (s.state()) {
      case LifecycleState::INACTIVE:
        if (!inst->configured_reported) print(fmt::format("configured {}", inst->name()));
        inst->configured_reported = true;
        break;
      case LifecycleState::ACTIVE: print(fmt::format("active {}", inst->name())); break;
      case LifecycleState::FAILED: print(fmt::format("failed {}: {}", inst->name(), s.message())); break;
      default: break;
    }
  }

  void on_result(const TaskResult& r) {
    if (!all_names.count(r.source())) return;
    if (r.run_id() != run_id) {
      if (ignored_runs.insert(r.run_id()).second) {
        print(fmt::format("ignored task result from {} of run {}", r.source(),
                          r.run_id().empty() ? "\"\" (no run id)" : r.run_id()));
      }
      return;
    }
    if (stopping) return;
    std::vector<FigureValue> figures;
    for (const auto& f : r.figures()) {
      figures.push_back({f.name(), f.value()});
      result_figures.push_back({f.name(), f.value(), f.unit()});
    }
    outcome = r.success() ? "success" : "failure";
    result_success = r.success();
    result_message = r.message();
    result_source = r.source();
    print(fmt::format("task result from {}: {}{}", r.source(), r.success() ? "success" : "failure",
                      r.message().empty() ? "" : " (" + r.message() + ")"));
    begin_stop(r.success() ? kExitSuccess : kExitTaskFailure, format_result_line(r.success(), figures), false,
               "task result from " + r.source());
  }

  /// Stop{shutdown=true} for this deployment and run ends the run; components finalise by
  /// themselves (they read the same sample). A latched Stop written before this launch
  /// started is history, not a request to this run.
  void on_stop(const Stop& st, std::int64_t source_ns) {
    if (!st.shutdown() || stopping) return;
    if (!st.deployment().empty() && st.deployment() != d->name) return;
    if (!st.run_id().empty() && st.run_id() != run_id) return;
    if (source_ns < start_wall_ns) return;
    const std::string who = st.source().empty() ? std::string() : " from " + st.source();
    const std::string why = st.reason().empty() ? std::string() : ": " + st.reason();
    print(fmt::format("received shutdown stop{}{}", who, why));
    outcome = "stopped";
    begin_stop(kExitStopped, fmt::format("stopped by pliant stop{}{}", who, why), false, "shutdown stop" + who);
    // Components got the same Stop and finalise: give them the grace before the ladder.
    ladder_at = stop_started + from_seconds(kShutdownGrace);
  }

  void handle_mail() {
    for (const auto& m : status_mail->take()) on_status(m.sample, m.received, m.writer);
    // A component whose lifecycle reader has just matched gets its pending command now.
    for (const auto& prefix : lifecycle_matches->take()) {
      for (auto& inst : local) {
        if (inst.phase == Phase::kRunning && inst.participant == prefix) inst.next_command = TimePoint::min();
      }
    }
    for (const auto& m : result_mail->take()) on_result(m.sample);
    for (const auto& m : stop_mail->take()) on_stop(m.sample, m.source_ns);
    launch_mail->take();  // announcements matter only before the start (alone())
  }

  void handle_signals(TimePoint now) {
    signalfd_siginfo si;
    while (::read(signal_fd, &si, sizeof si) == static_cast<ssize_t>(sizeof si)) {
      const int sig = static_cast<int>(si.ssi_signo);
      if (sig == SIGCHLD) continue;  // reap() looks at every child
      ++signals_received;
      if (!stopping) {
        print(fmt::format("received {}", signal_name(sig)));
        outcome = "signal";
        begin_stop(128 + sig, fmt::format("stopped by {}", signal_name(sig)), false, signal_name(sig));
      } else if (signals_received > 1) {
        // Asked again while stopping: the user will not wait for the ladder.
        print(fmt::format("received {} again: killing every component now", signal_name(sig)));
        for (auto& inst : local) signal_group(inst, SIGKILL, now);
        stop_next = stop_order.size();
      }
    }
  }

  // ------------------------------------------------------------------------------ supervision

  void fail(Instance& inst, const std::string& why) {
    if (!stopping) outcome = "error";
    begin_stop(kExitError, fmt::format("error: component '{}' failed: {}", inst.name(), why), true,
               fmt::format("component '{}' failed", inst.name()));
  }

  void begin_stop(int code, std::string line, bool to_err, const std::string& reason) {
    if (stopping) return;
    stopping = true;
    stop_started = SteadyClock::now();
    ladder_at = stop_started;
    exit_code = code;
    final_line = std::move(line);
    final_to_err = to_err;
    for (auto& inst : local) {
      if (inst.phase == Phase::kWaiting || inst.phase == Phase::kRespawnWait) inst.phase = Phase::kDone;
      if (inst.phase == Phase::kRunning && inst.owns_process()) stop_order.push_back(&inst);
    }
    std::sort(stop_order.begin(), stop_order.end(),
              [](const Instance* a, const Instance* b) { return a->start_index > b->start_index; });
    print(fmt::format("stopping ({}): {} running component{}", reason, stop_order.size(),
                      stop_order.size() == 1 ? "" : "s"));
  }

  void supervise(TimePoint now) {
    // Start what may start: first starts in deployment order, restarts after their delay.
    for (auto& inst : local) {
      if (stopping) return;
      if (inst.phase == Phase::kRespawnWait && now < inst.respawn_at) {
        wake_at(inst.respawn_at);
        continue;
      }
      if ((inst.phase == Phase::kWaiting || inst.phase == Phase::kRespawnWait) &&
          closed_gates(inst, Gates::kOutside).empty()) {
        spawn(inst, now);
      }
    }
    if (stopping) return;

    // A live process whose heartbeat stopped is hung: kill it; on_exit applies the policy.
    for (auto& inst : local) {
      if (inst.phase != Phase::kRunning || !inst.status || inst.hung) continue;
      if (inst.status->state() == LifecycleState::FINALIZED) continue;  // on its way out
      const TimePoint deadline = inst.last_heard + from_seconds(inst.spec->heartbeat_timeout_s);
      if (now < deadline) {
        wake_at(deadline);
        continue;
      }
      print(fmt::format("hung {} (pid {}): no status for {:.1f} s; killing it with SIGKILL", inst.name(), inst.pid,
                        seconds(now - inst.last_heard)));
      ::kill(-inst.pid, SIGKILL);
      inst.hung = true;
    }

    // Level-triggered lifecycle: every pass compares each state with the goal and resends
    // the command that moves it on (commands are volatile; a component may have matched the
    // lifecycle writer only after the last one was sent). Only up to the first activation of
    // each process: after that its state is the user's (`pliant lifecycle` deactivate or
    // shutdown), and driving it back would fight them.
    auto ready_or_done = [](const Instance& i, bool need_active) {
      if (i.phase == Phase::kDone) return true;  // exited with status 0 by itself
      if (i.phase != Phase::kRunning || !i.status) return false;
      const auto s = i.status->state();
      if (need_active) return s == LifecycleState::ACTIVE;
      return (s == LifecycleState::INACTIVE || s == LifecycleState::ACTIVE) && waiting_inputs(i).empty();
    };
    if (!activating) {
      activating = std::all_of(local.begin(), local.end(), [&](const Instance& i) { return ready_or_done(i, false); });
    }
    const bool others_active = std::all_of(local.begin(), local.end(), [&](const Instance& i) {
      return i.clock_master || ready_or_done(i, true);
    });
    std::vector<Instance*> by_start;
    for (auto& inst : local) {
      if (inst.phase == Phase::kRunning && inst.status) by_start.push_back(&inst);
    }
    std::sort(by_start.begin(), by_start.end(),
              [](const Instance* a, const Instance* b) { return a->start_index < b->start_index; });
    for (Instance* inst : by_start) {
      if (inst->was_active) continue;
      const auto& s = *inst->status;
      if (s.state() == LifecycleState::UNCONFIGURED) {
        // A member configures after the fellow members it names in `after`, as a process starts.
        if (inst->container >= 0 && !closed_gates(*inst, Gates::kInside).empty()) continue;
        send(*inst, LifecycleTransition::CONFIGURE, now);
      } else if (s.state() == LifecycleState::INACTIVE && activating && waiting_inputs(*inst).empty() &&
                 (!inst->clock_master || (others_active && outputs_matched_or_waited(now))) &&
                 (!wall_output_gate() || outputs_matched_or_waited(now))) {
        // Sim time starts when the master is active: everyone else must be running by then.
        // On a wall clock with outside readers (--record) nobody is activated before every
        // output matched them: a wall-clock component writes as soon as it is active.
        send(*inst, LifecycleTransition::ACTIVATE, now);
      }
    }

    if (!all_active && std::all_of(local.begin(), local.end(), [&](const Instance& i) { return ready_or_done(i, true); })) {
      all_active = true;
      if (local.empty()) {
        print(opt.host.empty() ? fmt::format("deployment '{}' has no components; waiting for a task result", d->name)
                               : fmt::format("no component of '{}' runs on host {}; waiting for a task result",
                                             d->name, opt.host));
      } else {
        print(fmt::format("all {} component{} active {:.2f} s after launch", local.size(), local.size() == 1 ? "" : "s",
                          since_start(now)));
      }
    }

    if (!all_active) {
      const TimePoint deadline = ready_from + from_seconds(opt.ready_timeout_s);
      if (now >= deadline) return not_ready();
      wake_at(deadline);
    } else {
      // A restarted component gets as long to come back as the deployment had to start,
      // counted from its new start: the backoff wait before it is the launcher's, not its own.
      for (auto& inst : local) {
        if (inst.phase != Phase::kRunning) continue;
        if (inst.has_state(LifecycleState::ACTIVE) || inst.was_active) continue;
        const TimePoint deadline = std::max(inst.down_since, inst.spawned_at) + from_seconds(opt.ready_timeout_s);
        if (now >= deadline) {
          return fail(inst, fmt::format("not active again {:g} s after it was restarted: {}", opt.ready_timeout_s,
                                        explain(inst)));
        }
        wake_at(deadline);
      }
    }

    if (opt.duration_s > 0) {
      const TimePoint deadline = start + from_seconds(opt.duration_s);
      if (now >= deadline) {
        return begin_stop(kExitTimeout, fmt::format("result: timeout after {:g} s", opt.duration_s), false,
                          fmt::format("--duration {:g} s expired without a task result", opt.duration_s));
      }
      wake_at(deadline);
    }

    if (!local.empty() &&
        std::all_of(local.begin(), local.end(), [](const Instance& i) { return i.phase == Phase::kDone; })) {
      // Components that finalised by themselves most likely obeyed a Stop{shutdown} that
      // reached them before it reached this launcher: give it kStopLinger to arrive, so the
      // run ends as stopped (kExitStopped) and not as "all components exited".
      for (const auto& i : local) {
        if (!i.finalized_exit) continue;
        const TimePoint until = *i.finalized_exit + from_seconds(kStopLinger);
        if (now < until) return wake_at(until);
      }
      outcome = "exited";
      begin_stop(kExitSuccess, "all components exited", false, "every component exited with status 0");
    }
  }

  void not_ready() {
    std::vector<std::string> names;
    print_err(fmt::format("not ready: deployment '{}' is not active {:g} s after launch (--ready-timeout):", d->name,
                          opt.ready_timeout_s));
    for (auto& inst : local) {
      if (inst.phase == Phase::kDone || inst.has_state(LifecycleState::ACTIVE)) continue;
      names.push_back(inst.name());
      print_err(fmt::format("  {}: {}", inst.name(), explain(inst)));
    }
    begin_stop(kExitError,
               fmt::format("error: deployment '{}' not active within {:g} s; not ready: {}", d->name,
                           opt.ready_timeout_s, dep::join(names)),
               true, "not ready in time");
  }

  // ------------------------------------------------------------------------------- stopping

  void step_stop(TimePoint now) {
    if (now < ladder_at) {
      wake_at(ladder_at);
      return;
    }
    const TimePoint window_end = ladder_at + from_seconds(kOrderedWindow);
    while (stop_next < stop_order.size()) {
      const Instance* prev = stop_next > 0 ? stop_order[stop_next - 1] : nullptr;
      const TimePoint prev_deadline = prev ? prev->signalled_at + from_seconds(kOrderedStep) : now;
      if (prev && prev->pid > 0 && now < prev_deadline && now < window_end) {
        wake_at(std::min(prev_deadline, window_end));
        break;
      }
      signal_group(*stop_order[stop_next], SIGINT, now);
      ++stop_next;
    }
    for (Instance* inst : stop_order) {
      if (inst->pid <= 0 || inst->stop_signal == 0) continue;
      if (inst->stop_signal == SIGINT) {
        const TimePoint t = inst->signalled_at + from_seconds(opt.sigint_grace_s);
        if (now >= t) signal_group(*inst, SIGTERM, now);
        else wake_at(t);
      }
      if (inst->stop_signal == SIGTERM) {
        const TimePoint t = inst->signalled_at + from_seconds(opt.sigterm_grace_s);
        if (now >= t) signal_group(*inst, SIGKILL, now);
        else wake_at(t);
      }
    }
  }

  bool everything_reaped() const {
    return lingering.empty() && std::none_of(local.begin(), local.end(), [](const Instance& i) { return i.pid > 0; });
  }

  void finish(TimePoint now) {
    for (const Instance* inst : stop_order) {
      if (inst->stop_signal == SIGTERM || inst->stop_signal == SIGKILL) {
        print(fmt::format("{} needed {} to stop", inst->label, signal_name(inst->stop_signal)));
      }
    }
    std::string respawned;
    for (const auto& inst : local) {
      if (inst.respawns > 0) respawned += fmt::format("{}{} {}", respawned.empty() ? "" : ", ", inst.name(), inst.respawns);
    }
    print(fmt::format("stopped {} component{} in {:.1f} s{}", stop_order.size(), stop_order.size() == 1 ? "" : "s",
                      seconds(now - stop_started), respawned.empty() ? "" : "; respawns: " + respawned));
    if (final_to_err) print_err(final_line);
    else print(final_line);
    print_json_result();
  }

  void print_json_result() {
    if (!opt.json_result) return;
    if (outcome.empty()) outcome = exit_code == kExitTimeout ? "timeout" : exit_code == kExitSuccess ? "success" : "error";
    print(result_json(outcome, exit_code, result_success, result_figures,
                      result_message.empty() ? final_line : result_message, result_source, run_id, final_line));
  }

  // ------------------------------------------------------------------------------- main loop

  int run() {
    start = SteadyClock::now();
    start_wall_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                        std::chrono::system_clock::now().time_since_epoch())
                        .count();
    char host[256] = {};
    host_name = ::gethostname(host, sizeof host - 1) == 0 ? host : "unknown";
    run_id = !opt.run_id.empty() ? opt.run_id : fmt::format("{}-{}-{}", host_name, ::getpid(), start_wall_ns);
    std::string why;
    if (!opt.IsValid(&why)) {
      print_err("error: " + why);
      return kExitError;
    }
    // Before any thread exists (DDS creates its threads from here): they inherit the mask, so
    // these signals reach only the signalfd.
    block_launcher_signals();
    // Helpers of a component that dies are re-parented to the launcher instead of init, so
    // the launcher can reap them too (see LingeringGroup).
    ::prctl(PR_SET_CHILD_SUBREAPER, 1);
    sigset_t set;
    sigemptyset(&set);
    for (int s : {SIGINT, SIGTERM, SIGHUP, SIGCHLD}) sigaddset(&set, s);
    signal_fd = ::signalfd(-1, &set, SFD_NONBLOCK | SFD_CLOEXEC);
    wake_fd = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
    if (signal_fd < 0 || wake_fd < 0) {
      print_err(fmt::format("error: cannot create a signalfd/eventfd: {}", std::strerror(errno)));
      return kExitError;
    }
    if (!setup()) {
      if (exit_code != kExitConcurrent) exit_code = kExitError;
      if (final_line.empty()) final_line = "error: nothing was started";
      dds_ctx.reset();
      print_json_result();
      return exit_code;
    }
    ready_from = SteadyClock::now();

    std::vector<pollfd> fds;
    std::vector<std::pair<Instance*, int>> owners;
    for (;;) {
      const TimePoint now = SteadyClock::now();
      next_wake = now + std::chrono::seconds(1);
      handle_signals(now);
      reap(now);
      handle_mail();
      if (!stopping) supervise(now);
      if (stopping) {
        step_stop(now);
        if (everything_reaped()) break;
      }

      fds.clear();
      owners.clear();
      fds.push_back({signal_fd, POLLIN, 0});
      fds.push_back({wake_fd, POLLIN, 0});
      for (auto& inst : local) {
        for (int fd : {inst.out_fd, inst.err_fd}) {
          if (fd < 0) continue;
          fds.push_back({fd, POLLIN, 0});
          owners.emplace_back(&inst, fd);
        }
      }
      const auto wait = std::chrono::ceil<std::chrono::milliseconds>(next_wake - SteadyClock::now());
      const int timeout_ms = static_cast<int>(std::clamp<std::int64_t>(wait.count(), 0, 1000));
      if (::poll(fds.data(), fds.size(), timeout_ms) < 0 && errno != EINTR) {
        print_err(fmt::format("poll failed: {}", std::strerror(errno)));
      }
      if (fds[1].revents & POLLIN) {
        std::uint64_t n;
        (void)!::read(wake_fd, &n, sizeof n);
      }
      for (std::size_t i = 2; i < fds.size(); ++i) {
        if (fds[i].revents & (POLLIN | POLLHUP | POLLERR)) read_output(*owners[i - 2].first, owners[i - 2].second);
      }
    }
    const TimePoint stopped = SteadyClock::now();
    // Leave the domain before the last lines, so that nothing DDS might print on the way out
    // can follow the final line.
    dds_ctx.reset();
    finish(stopped);
    return exit_code;
  }

  ~Impl() {
    // Normally everything is reaped by run(); this covers an exception escaping it.
    for (auto& inst : local) {
      if (inst.pid > 0) {
        ::kill(-inst.pid, SIGKILL);
        int st;
        ::waitpid(inst.pid, &st, 0);
      }
      for (int fd : {inst.out_fd, inst.err_fd, inst.exec_fd})
        if (fd >= 0) ::close(fd);
    }
    for (const auto& g : lingering) ::kill(-g.pgid, SIGKILL);
    dds_ctx.reset();
    if (signal_fd >= 0) ::close(signal_fd);
    if (wake_fd >= 0) ::close(wake_fd);
  }
};

std::string result_json(const std::string& outcome, int exit_code, bool success, const std::vector<ResultFigure>& figures,
                        const std::string& message, const std::string& source, const std::string& run_id,
                        const std::string& line) {
  nlohmann::json f = nlohmann::json::object();
  for (const auto& fig : figures) {
    f[fig.name] = {{"value", std::isfinite(fig.value) ? nlohmann::json(fig.value) : nlohmann::json(nullptr)},
                   {"unit", fig.unit}};
  }
  const nlohmann::json j{{"outcome", outcome}, {"success", success}, {"exit_code", exit_code}, {"figures", f},
                         {"message", message},  {"source", source},   {"run_id", run_id},       {"line", line}};
  // One line: a reader takes the last line of stdout and parses it. Invalid UTF-8 from a
  // component's message is replaced rather than thrown on.
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

Launcher::Launcher(LaunchOptions options, std::FILE* out, std::FILE* err)
    : impl_(std::make_unique<Impl>(std::move(options), out, err)) {}
Launcher::~Launcher() = default;
int Launcher::run() { return impl_->run(); }

}  // namespace pliant::launch
