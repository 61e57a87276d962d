// respawn_stress: kills (SIGKILL) and respawns a reliable-QoS component N times under
// `pliant launch` and checks that every incarnation is reached by its peers, both ways:
//   - the launcher drives it to `active` (lifecycle commands in, status out), and
//   - this program's own participant gets its echo of a ping sent after the kill
//     (ping: this program -> component, pong: component -> this program).
// Not part of the ctest suite (tests/README.md): it takes ~2 s per cycle and is the evidence
// for README "Known issues" / issue 12, run by hand:
//   build/tests/respawn_stress [--cycles 50] [--domain 190] [--transport shm+udp|shm|udp]
//                              [--timeout 15] [--keep-log]
// Exit 0 when every incarnation was reached, 1 when some were not (each one is named), 64 on
// a usage error. Domains 190..199 are this program's (tests/README.md).
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>

// Both registries, linked in and run at static initialisation: a participant that discovers
// endpoints whose types it has not registered builds them from the wire's type objects, and
// Fast DDS 2.9's TypeObjectFactory crashes doing so concurrently on its receive threads.
#include "pliant/idl/system_traits.hpp"
#include "pliant/idl/pliant_test_idl_traits.hpp"
#include "pliant/runtime/dds.hpp"
#include "tools/pliant/launch/deployment_process.hpp"

namespace {

namespace fs = std::filesystem;
namespace dds = eprosima::fastdds::dds;
using Clock = std::chrono::steady_clock;

// SIGINT/SIGTERM: stop the launcher (and with it the relay) before exiting.
volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

struct Options {
  int cycles = 50;
  int domain = 190;
  std::string transport = "shm+udp";
  double timeout_s = 15.0;  // below the launcher's 20 s ready timeout: the kill comes first
  bool keep_log = false;
};

[[noreturn]] void usage(const std::string& why) {
  std::fprintf(stderr,
               "respawn_stress: %s\n"
               "usage: respawn_stress [--cycles N (50)] [--domain D (190)] [--transport shm+udp|shm|udp]\n"
               "                      [--timeout S (15, per incarnation)] [--keep-log]\n",
               why.c_str());
  std::exit(64);
}

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usage(a + " needs a value");
      return argv[++i];
    };
    if (a == "--cycles") {
      o.cycles = std::atoi(value().c_str());
    } else if (a == "--domain") {
      o.domain = std::atoi(value().c_str());
    } else if (a == "--transport") {
      o.transport = value();
    } else if (a == "--timeout") {
      o.timeout_s = std::atof(value().c_str());
    } else if (a == "--keep-log") {
      o.keep_log = true;
    } else {
      usage("unknown argument '" + a + "'");
    }
  }
  if (o.cycles < 1 || o.cycles > 1000) usage("--cycles must be 1..1000");
  if (o.domain < 0 || o.domain > 232) usage("--domain must be 0..232");
  if (o.transport != "shm+udp" && o.transport != "shm" && o.transport != "udp")
    usage("--transport must be shm+udp, shm or udp, not '" + o.transport + "'");
  if (!(o.timeout_s > 0)) usage("--timeout must be > 0");
  return o;
}

std::string read_file(const std::string& path) {
  std::ifstream f(path);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

/// Pids of `started relay (pid N...` lines, in order.
std::vector<long> started_pids(const std::string& log) { return pliant::launch::started_pids(log, "relay"); }

int count_of(const std::string& log, const std::string& text) {
  int n = 0;
  for (std::size_t p = log.find(text); p != std::string::npos; p = log.find(text, p + text.size())) ++n;
  return n;
}

/// The deployment under test: one relay (reliable in and out) that the launcher respawns.
std::string write_deployment(const fs::path& dir, const Options& o) {
  const fs::path file = dir / "respawn_stress.xml";
  std::ofstream f(file);
  f << "<deployment name=\"respawn_stress_" << ::getpid() << "\" domain=\"" << o.domain << "\">\n"
    << "  <component name=\"relay\" type=\"test_relay\" respawn=\"true\" respawn_delay=\"0.2\" respawn_max_delay=\"0.2\" max_retries=\""
    << o.cycles + 5 << "\">\n"
    << "    <port name=\"in\" topic=\"stress/ping\" qos=\"reliable\" external=\"true\"/>\n"
    << "    <port name=\"out\" topic=\"stress/pong\" qos=\"reliable\"/>\n"
    << "  </component>\n"
    << "</deployment>\n";
  return file.string();
}

/// This program's side of the exchange: pings out, pongs in, over the same transports.
class Peer {
 public:
  explicit Peer(const Options& o) {
    pliant::runtime::DdsOptions d;
    d.domain = o.domain;
    d.transport = o.transport;
    d.participant_name = "respawn_stress";
    dds_ = std::make_unique<pliant::runtime::DdsContext>(d);
    writer_ = dds_->create_writer(dds_->topic<pliant::test::Payload>("stress/ping"), "reliable");
    reader_ = dds_->create_reader(dds_->topic<pliant::test::Payload>("stress/pong"), "reliable");
  }
  ~Peer() {
    dds_->delete_reader(reader_);
    dds_->delete_writer(writer_);
  }
  /// Sends the next ping; returns its id.
  std::uint64_t ping() {
    sample_.id(++last_sent_);
    sample_.sent_ns(std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count());
    if (!writer_->write(&sample_)) ++failed_writes_;
    return last_sent_;
  }
  /// Takes every pong that arrived; returns the highest id echoed so far.
  std::uint64_t drain() {
    pliant::test::Payload p;
    dds::SampleInfo info;
    while (reader_->take_next_sample(&p, &info) == ReturnCode_t::RETCODE_OK) {
      if (info.valid_data && p.id() > best_echo_) best_echo_ = p.id();
    }
    return best_echo_;
  }
  std::uint64_t last_sent() const { return last_sent_; }
  std::uint64_t failed_writes() const { return failed_writes_; }

 private:
  std::unique_ptr<pliant::runtime::DdsContext> dds_;
  dds::DataWriter* writer_ = nullptr;
  dds::DataReader* reader_ = nullptr;
  pliant::test::Payload sample_;
  std::uint64_t last_sent_ = 0, best_echo_ = 0, failed_writes_ = 0;
};

struct Incarnation {
  pid_t pid = -1;
  bool active = false;   ///< the launcher reported it active
  bool echoed = false;   ///< a ping sent after the previous kill came back
  double reached_s = 0;  ///< from the kill (or launch) to both of the above
};

}  // namespace

int main(int argc, char** argv) {
  using namespace pliant;
  const Options o = parse(argc, argv);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  // The launcher's children inherit the transport choice (runtime::DdsOptions::transport).
  ::setenv("PLIANT_TRANSPORT", o.transport.c_str(), 1);
  const fs::path dir = fs::temp_directory_path() / ("pliant-respawn-stress-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string deployment = write_deployment(dir, o);
  std::printf("respawn_stress: %d kills of a reliable relay on domain %d over %s\n", o.cycles, o.domain,
              o.transport.c_str());
  std::fflush(stdout);

  Peer peer(o);
  std::vector<Incarnation> runs;
  int launches = 0;
  std::unique_ptr<launch::DeploymentProcess> launcher;
  std::string log_path;
  int seen_started = 0, seen_active = 0;  // in the current launcher's log
  auto start_launcher = [&] {
    log_path = (dir / ("launch_" + std::to_string(++launches) + ".log")).string();
    // This program is build/tests/respawn_stress; the launcher of the same build is build/bin/pliant.
    const fs::path build = fs::read_symlink("/proc/self/exe").parent_path().parent_path();
    std::vector<std::string> argv_l{(build / "bin" / "pliant").string(), "launch"};
    argv_l.insert(argv_l.end(), {deployment, "--duration", std::to_string(o.cycles * 60)});
    launcher = std::make_unique<launch::DeploymentProcess>(argv_l, log_path);
    seen_started = seen_active = 0;
  };
  start_launcher();

  std::uint64_t id_at_kill = 0;
  for (int k = 0; k <= o.cycles; ++k) {
    // Incarnation k: the first start (k = 0) and one per kill.
    Incarnation inc;
    const auto t0 = Clock::now();
    const auto deadline = t0 + std::chrono::duration<double>(o.timeout_s);
    auto next_ping = t0;
    while (Clock::now() < deadline && !g_stop) {
      if (Clock::now() >= next_ping) {
        peer.ping();
        next_ping += std::chrono::milliseconds(20);
      }
      const std::string log = read_file(log_path);
      const auto pids = started_pids(log);
      if (inc.pid < 0 && static_cast<int>(pids.size()) > seen_started) inc.pid = static_cast<pid_t>(pids.back());
      if (inc.pid > 0 && count_of(log, "active relay") > seen_active) inc.active = true;
      if (peer.drain() > id_at_kill) inc.echoed = true;
      if (inc.active && inc.echoed) break;
      if (launcher->poll()) break;  // it gave up (the relay not active 20 s after its restart)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    inc.reached_s = std::chrono::duration<double>(Clock::now() - t0).count();
    const bool ok = inc.active && inc.echoed;
    if (!ok) {
      std::printf("  incarnation %d (pid %d): NOT reached after %.1f s:%s%s%s\n", k, static_cast<int>(inc.pid),
                  inc.reached_s, inc.pid < 0 ? " never started" : "", inc.active ? "" : " not active at the launcher",
                  inc.echoed ? "" : " no echo of a ping sent after the kill");
    } else {
      std::printf("  incarnation %d (pid %d): reached in %.2f s\n", k, static_cast<int>(inc.pid), inc.reached_s);
    }
    std::fflush(stdout);
    runs.push_back(inc);
    if (k == o.cycles || g_stop) break;
    {
      const std::string log = read_file(log_path);
      seen_started = static_cast<int>(started_pids(log).size());
      seen_active = count_of(log, "active relay");
    }
    if (launcher->poll()) {
      if (launches == 1 && !(runs[0].active && runs[0].echoed)) {
        // Not the fault under test: the deployment does not start at all.
        std::printf("respawn_stress: the launcher exited %d before the first start was reached:\n%s", *launcher->poll(),
                    read_file(log_path).c_str());
        return 2;
      }
      // It gave up on an unreachable incarnation: the next start of the relay (by a new
      // launcher, beside the same long-lived peer) counts as the next respawn.
      std::printf("  launcher exited (%d); log %s; starting it again\n", *launcher->poll(), log_path.c_str());
      start_launcher();
    } else if (inc.pid > 0) {
      ::kill(inc.pid, SIGKILL);
    }
    id_at_kill = peer.last_sent();
  }
  launcher->stop();

  int failed = 0;
  for (const auto& r : runs) failed += (r.active && r.echoed) ? 0 : 1;
  // Incarnation 0 is the first start, not a respawn: the figure counts the respawns.
  const int failed_respawns = failed - ((runs[0].active && runs[0].echoed) ? 0 : 1);
  std::printf("respawn_stress: %d/%d respawned incarnations not reached (%s, domain %d)%s\n", failed_respawns,
              o.cycles, o.transport.c_str(), o.domain, runs[0].active && runs[0].echoed ? "" : "; first start not reached");
  if (peer.failed_writes()) std::printf("respawn_stress: %llu ping writes failed\n",
                                        static_cast<unsigned long long>(peer.failed_writes()));
  if (failed == 0 && !o.keep_log) {
    fs::remove_all(dir);
  } else {
    std::printf("respawn_stress: logs in %s\n", dir.c_str());
  }
  return failed == 0 ? 0 : 1;
}
