// `pliant launch` end to end: real launcher and component processes on real DDS domains.
//
// Every test writes its deployment into a temp dir, runs the launcher as a child process with
// stdout and stderr merged into one pipe (so the order of lines is the order of writes),
// and asserts on exit status, timing, output order and which processes are still alive.
// Each test gets its own DDS domain, so tests (and two concurrent runs of the suite, mostly)
// do not see each other.

#include <fcntl.h>
#include <gtest/gtest.h>

#include <cmath>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <mutex>
#include <optional>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include "pliant/idl/system_traits.hpp"
#include "pliant/runtime/dds.hpp"
#include "pliant/runtime/system_topics.hpp"
#include "tools/pliant/launch/launcher.hpp"
#include "tools/pliant/launch/process.hpp"
#include "tools/pliant/launch/result_line.hpp"

extern char** environ;

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

// Domain per test: a per-run base (from the pid, so that two concurrent runs of this suite
// rarely share domains) plus the test's index. Overridable for CI machines that reserve a range.
int domain_base() {
  if (const char* env = std::getenv("PLIANT_TEST_DOMAIN_BASE")) return std::atoi(env);
  // 100 + 16 + 15 = 131 at most (indices 0..15): below the needle bundle's 140..149 and the fixed
  // domains of other tests (tests/README.md, "DDS domains").
  return 100 + static_cast<int>(::getpid() % 2) * 16;
}
int domain_for(int index) { return domain_base() + index; }

class SuiteEnvironment : public ::testing::Environment {
 public:
  void TearDown() override {
    // Killed components (kill -9, SIGKILL rung) cannot remove their shared-memory segments.
    if (std::system("fastdds shm clean > /dev/null 2>&1") != 0) std::fprintf(stderr, "note: 'fastdds shm clean' failed\n");
  }
};
const auto* const g_env = ::testing::AddGlobalTestEnvironment(new SuiteEnvironment);

bool alive(pid_t pid) { return ::kill(pid, 0) == 0 || errno != ESRCH; }

/// One `pliant launch` process with its merged output collected line by line.
class LaunchProcess {
 public:
  LaunchProcess(const std::vector<std::string>& args, const std::vector<std::string>& extra_env = {}) {
    std::vector<std::string> argv_s{PLIANT_LAUNCHER_PATH};
    if (std::string(PLIANT_LAUNCHER_SUBCOMMAND) != "") argv_s.push_back(PLIANT_LAUNCHER_SUBCOMMAND);
    argv_s.insert(argv_s.end(), args.begin(), args.end());
    std::vector<std::string> env_s;
    for (char** e = environ; *e; ++e) env_s.push_back(*e);
    env_s.insert(env_s.end(), extra_env.begin(), extra_env.end());
    std::vector<char*> argv, envp;
    for (auto& s : argv_s) argv.push_back(s.data());
    argv.push_back(nullptr);
    for (auto& s : env_s) envp.push_back(s.data());
    envp.push_back(nullptr);
    int fds[2];
    if (::pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error("pipe");
    const pid_t parent = ::getpid();
    started_ = Clock::now();
    pid_ = ::fork();
    if (pid_ == 0) {
      ::prctl(PR_SET_PDEATHSIG, SIGKILL);  // a crashed test must not leave launches behind
      if (::getppid() != parent) ::_exit(127);
      ::dup2(fds[1], 1);
      ::dup2(fds[1], 2);
      ::execve(argv[0], argv.data(), envp.data());
      ::_exit(127);
    }
    ::close(fds[1]);
    fd_ = fds[0];
    reader_ = std::thread([this] { read_loop(); });
    waiter_ = std::thread([this] { wait_loop(); });
  }

  ~LaunchProcess() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!exit_code_) ::kill(pid_, SIGKILL);
    }
    waiter_.join();
    reader_.join();
    ::close(fd_);
    if (::testing::Test::HasFailure()) {
      std::fprintf(stderr, "---- launcher output (s since start) ----\n");
      std::lock_guard<std::mutex> lock(mutex_);
      for (std::size_t i = 0; i < lines_.size(); ++i) std::fprintf(stderr, "%7.3f %s\n", times_[i], lines_[i].c_str());
      std::fprintf(stderr, "-------------------------\n");
    }
  }

  pid_t pid() const { return pid_; }

  /// Waits for a line containing `text`; returns it, or nullopt at the deadline or when the
  /// output ended without one.
  std::optional<std::string> wait_for(const std::string& text, std::chrono::duration<double> timeout = 30s) {
    return wait_for_match([&](const std::string& l) { return l.find(text) != std::string::npos; }, timeout);
  }
  std::optional<std::string> wait_for_match(const std::function<bool(const std::string&)>& pred,
                                            std::chrono::duration<double> timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    std::size_t checked = 0;
    const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(timeout);
    for (;;) {
      for (; checked < lines_.size(); ++checked)
        if (pred(lines_[checked])) return lines_[checked];
      if (eof_) return std::nullopt;
      if (cv_.wait_until(lock, deadline) == std::cv_status::timeout && checked == lines_.size()) return std::nullopt;
    }
  }

  /// Exit status (or 128 + signal) once the launcher has exited and its output is complete,
  /// or nullopt if it is still running at the deadline.
  std::optional<int> wait_exit(std::chrono::duration<double> timeout = 60s) {
    std::unique_lock<std::mutex> lock(mutex_);
    const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(timeout);
    if (!cv_.wait_until(lock, deadline, [&] { return exit_code_.has_value(); })) return std::nullopt;
    // The reader thread may still be taking the last lines out of the pipe.
    cv_.wait_for(lock, 5s, [&] { return eof_; });
    return exit_code_;
  }
  double seconds_to_exit() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return std::chrono::duration<double>(exited_ - started_).count();
  }

  std::vector<std::string> lines() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return lines_;
  }
  std::string last_line() const {
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto it = lines_.rbegin(); it != lines_.rend(); ++it)
      if (!it->empty()) return *it;
    return {};
  }
  /// Index of the first line containing `text` at or after `from`, or -1.
  int index_from(const std::string& text, int from) const {
    std::lock_guard<std::mutex> lock(mutex_);
    for (std::size_t i = static_cast<std::size_t>(from); i < lines_.size(); ++i)
      if (lines_[i].find(text) != std::string::npos) return static_cast<int>(i);
    return -1;
  }
  /// Index of the first line containing `text`, or -1.
  int index_of(const std::string& text) const {
    std::lock_guard<std::mutex> lock(mutex_);
    for (std::size_t i = 0; i < lines_.size(); ++i)
      if (lines_[i].find(text) != std::string::npos) return static_cast<int>(i);
    return -1;
  }
  int count_starting(const std::string& prefix) const {
    std::lock_guard<std::mutex> lock(mutex_);
    int n = 0;
    for (const auto& l : lines_) n += l.rfind(prefix, 0) == 0;
    return n;
  }
  int count_of(const std::string& text) const {
    std::lock_guard<std::mutex> lock(mutex_);
    int n = 0;
    for (const auto& l : lines_) n += l.find(text) != std::string::npos;
    return n;
  }
  /// pid of every "started <name> (pid N...)" line, in order.
  std::vector<pid_t> started_pids(const std::string& name) const {
    std::string text;
    for (const auto& l : lines()) text += l + '\n';
    std::vector<pid_t> pids;
    for (long pid : pliant::launch::started_pids(text, name)) pids.push_back(static_cast<pid_t>(pid));
    return pids;
  }

 private:
  void read_loop() {
    pliant::launch::LineSplitter splitter;
    char buf[4096];
    auto sink = [&](std::string_view l) {
      std::lock_guard<std::mutex> lock(mutex_);
      lines_.emplace_back(l);
      times_.push_back(std::chrono::duration<double>(Clock::now() - started_).count());
      cv_.notify_all();
    };
    for (;;) {
      const ssize_t n = ::read(fd_, buf, sizeof buf);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) break;
      splitter.feed(std::string_view(buf, static_cast<std::size_t>(n)), sink);
    }
    splitter.flush(sink);
    std::lock_guard<std::mutex> lock(mutex_);
    eof_ = true;
    cv_.notify_all();
  }

  void wait_loop() {
    int st = 0;
    while (::waitpid(pid_, &st, 0) < 0 && errno == EINTR) {
    }
    std::lock_guard<std::mutex> lock(mutex_);
    exited_ = Clock::now();
    exit_code_ = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    cv_.notify_all();
  }

  pid_t pid_ = -1;
  int fd_ = -1;
  std::thread reader_, waiter_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<std::string> lines_;
  std::vector<double> times_;  ///< arrival of each line, s since the launcher was started
  bool eof_ = false;
  std::optional<int> exit_code_;
  Clock::time_point started_, exited_;
};

class LaunchTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(fs::exists(PLIANT_LAUNCHER_PATH)) << PLIANT_LAUNCHER_PATH << " is not built";
    for (const char* c : {"test_talker", "test_listener", "test_hanger"}) {
      ASSERT_TRUE(fs::exists(fs::path(PLIANT_BIN_DIR) / c)) << c << " is not built (in " << PLIANT_BIN_DIR << ")";
    }
    char tmpl[] = "/tmp/pliant_launch_test_XXXXXX";
    ASSERT_NE(::mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  /// Writes `body` (the children of <deployment>) as a deployment file and returns its path.
  std::string write_deployment(const std::string& file, int domain, const std::string& body) {
    return write_deployment_with(file, domain, "", body);
  }
  /// Same, with more attributes for <deployment>. The name carries the pid so that a
  /// concurrent run of this suite on the same domain would not take our status samples.
  std::string write_deployment_with(const std::string& file, int domain, const std::string& attributes,
                                    const std::string& body) {
    const std::string name = fs::path(file).stem().string() + "_" + std::to_string(::getpid());
    return write_file(file, "<deployment name=\"" + name + "\" domain=\"" + std::to_string(domain) + "\"" +
                                attributes + ">\n" + body + "</deployment>\n");
  }
  std::string write_file(const std::string& file, const std::string& text) {
    const fs::path p = dir_ / file;
    std::ofstream(p) << text;
    return p.string();
  }

  fs::path dir_;
};

/// Parses "all N components active T s after launch".
std::optional<double> time_to_active(LaunchProcess& launch) {
  const std::regex re("^all [0-9]+ components? active ([0-9.]+) s after launch");
  for (const auto& l : launch.lines()) {
    std::smatch m;
    if (std::regex_search(l, m, re)) return std::stod(m[1]);
  }
  return std::nullopt;
}

TEST_F(LaunchTest, DataFlowsEndToEndAndTheResultIsTheLastLine) {
  const auto file = write_deployment("flow.xml", domain_for(0), R"(
  <component name="talker" type="test_talker"><param name="rate" value="50"/></component>
  <component name="listener" type="test_listener"><param name="expect" value="20"/></component>
)");
  LaunchProcess launch({file, "--duration", "40"});
  ASSERT_EQ(launch.wait_exit(), 0);
  EXPECT_EQ(launch.last_line().rfind("result: success ", 0), 0u) << launch.last_line();
  EXPECT_NE(launch.last_line().find("received=20"), std::string::npos) << launch.last_line();
  // Component output arrives prefixed with the padded instance name.
  EXPECT_GE(launch.index_of("listener | "), 0);
  EXPECT_GE(launch.index_of("started talker (pid "), 0);
  EXPECT_GE(launch.index_of("configured listener"), 0);
  EXPECT_GE(launch.index_of("active talker"), 0);
  const auto t = time_to_active(launch);
  ASSERT_TRUE(t.has_value());
  std::fprintf(stderr, "time from launch to all active: %.2f s\n", *t);
  EXPECT_EQ(launch.count_starting("result: "), 1);
}

// PLIANT_TRANSPORT (runtime::DdsOptions::transport) reaches the launcher and every component
// it starts: the same deployment runs with shared memory only and with UDP only.
TEST_F(LaunchTest, DataFlowsOverEachSingleTransport) {
  int index = 13;
  for (const char* transport : {"shm", "udp"}) {
    const auto file = write_deployment(std::string("flow_") + transport + ".xml", domain_for(index++), R"(
  <component name="talker" type="test_talker"><param name="rate" value="50"/></component>
  <component name="listener" type="test_listener"><param name="expect" value="20"/></component>
)");
    ::setenv("PLIANT_TRANSPORT", transport, 1);
    LaunchProcess launch({file, "--duration", "40"});
    ::unsetenv("PLIANT_TRANSPORT");
    ASSERT_EQ(launch.wait_exit(), 0) << transport;
    EXPECT_NE(launch.last_line().find("received=20"), std::string::npos) << transport << ": " << launch.last_line();
  }
  ::setenv("PLIANT_TRANSPORT", "tcp", 1);
  LaunchProcess bad({write_deployment("flow_bad.xml", domain_for(index), R"(
  <component name="talker" type="test_talker"/>
)"), "--duration", "20"});
  ::unsetenv("PLIANT_TRANSPORT");
  EXPECT_NE(bad.wait_exit(), 0);
  EXPECT_GE(bad.index_of("PLIANT_TRANSPORT='tcp'"), 0) << bad.last_line();
}

TEST_F(LaunchTest, AfterGateStartsTheDependentOnlyOnceItsDependencyIsConfigured) {
  // The listener comes first in the file; without the gate it would be started first.
  const auto file = write_deployment("gate.xml", domain_for(1), R"(
  <component name="listener" type="test_listener" after="talker"><param name="expect" value="10"/></component>
  <component name="talker" type="test_talker"><param name="rate" value="50"/></component>
)");
  LaunchProcess launch({file, "--duration", "40"});
  ASSERT_EQ(launch.wait_exit(), 0);
  const int talker_configured = launch.index_of("configured talker");
  const int listener_started = launch.index_of("started listener (pid ");
  ASSERT_GE(talker_configured, 0);
  ASSERT_GE(listener_started, 0);
  EXPECT_LT(talker_configured, listener_started);
  EXPECT_LT(launch.index_of("started talker (pid "), listener_started);
  // Activation waits for everyone: no component is active before the last one is configured.
  EXPECT_LT(launch.index_of("configured listener"), launch.index_of("active talker"));
}

TEST_F(LaunchTest, RespawnsAComponentKilledWithSigkillAndTheRestKeepsRunning) {
  // Best-effort data: nothing flows back into the talker's shared-memory port, which Fast DDS
  // 2.9 may otherwise regenerate when the replacement process reopens it, leaving the other
  // participants writing into the old one (a transport limitation, not the launcher's).
  const auto file = write_deployment("respawn.xml", domain_for(2), R"(
  <component name="talker" type="test_talker" respawn="true" respawn_delay="0.2" max_retries="2">
    <param name="rate" value="50"/>
    <port name="out" qos="sensor"/>
  </component>
  <component name="listener" type="test_listener">
    <param name="expect" value="100"/>
    <port name="in" qos="sensor"/>
  </component>
)");
  LaunchProcess launch({file, "--duration", "45"});
  ASSERT_TRUE(launch.wait_for("all 2 components active"));
  const auto first = launch.started_pids("talker");
  ASSERT_EQ(first.size(), 1u);
  ASSERT_EQ(::kill(first[0], SIGKILL), 0);
  ASSERT_TRUE(launch.wait_for("respawn talker (1/2): exited with signal 9"));
  ASSERT_TRUE(launch.wait_for(", respawn 1/2)"));
  ASSERT_EQ(launch.wait_exit(), 0);
  EXPECT_EQ(launch.last_line().rfind("result: success ", 0), 0u) << launch.last_line();
  const auto pids = launch.started_pids("talker");
  ASSERT_EQ(pids.size(), 2u);
  EXPECT_NE(pids[0], pids[1]);
  // The restarted talker went through the lifecycle again.
  EXPECT_EQ(launch.count_of("configured talker"), 2);
  EXPECT_EQ(launch.count_of("active talker"), 2);
  EXPECT_EQ(launch.started_pids("listener").size(), 1u);
  EXPECT_GE(launch.index_of("respawns: talker 1"), 0);
}

TEST_F(LaunchTest, HungComponentIsKilledAndRespawned) {
  // The first hanger blocks its executor once active (its heartbeat stops, its process and
  // DDS live on); the respawned one finds the marker, runs and ends the task.
  const std::string marker = (dir_ / "hung.marker").string();
  // The hanger's own heartbeat_timeout wins over the deployment's (and the 5 s default).
  const auto file = write_deployment_with("hung.xml", domain_for(3), R"( heartbeat_timeout="4")", R"(
  <component name="talker" type="test_talker"/>
  <component name="hanger" type="test_hanger" respawn="true" respawn_delay="0.2" max_retries="1"
             heartbeat_timeout="2">
    <param name="marker" value=")" + marker + R"("/>
  </component>
)");
  // Over UDP: a process frozen and then killed leaves its shared-memory ports in a state the
  // respawned process may not be reached through (README, Known issues; the respawn stress
  // test covers that). Hang detection is what this test is about.
  LaunchProcess launch({file, "--duration", "45"}, {"PLIANT_TRANSPORT=udp"});
  ASSERT_TRUE(launch.wait_for("all 2 components active"));
  const auto first = launch.started_pids("hanger");
  ASSERT_EQ(first.size(), 1u);
  const auto hung_at = Clock::now();
  const auto hung = launch.wait_for("hung hanger (pid " + std::to_string(first[0]) + "): no status for ");
  ASSERT_TRUE(hung);
  const double reported = std::stod(hung->substr(hung->find("no status for ") + 14));
  EXPECT_GE(reported, 2.0) << *hung;
  EXPECT_LT(reported, 4.0) << *hung;  // not the deployment's 4 s
  // Judged on the heartbeat: not before ~2 s of silence (the last status may predate the
  // "all active" line by up to one 0.5 s heartbeat period), well before the deployment's 4 s.
  const double silent = std::chrono::duration<double>(Clock::now() - hung_at).count();
  EXPECT_GE(silent, 1.4);
  EXPECT_LT(silent, 3.9);
  ASSERT_TRUE(launch.wait_for("respawn hanger (1/1): exited with signal 9 (killed: no status for 2 s)"));
  ASSERT_EQ(launch.wait_exit(), 0);
  EXPECT_EQ(launch.last_line().rfind("result: success active_s=", 0), 0u) << launch.last_line();
  EXPECT_FALSE(alive(first[0]));
  EXPECT_EQ(launch.started_pids("talker").size(), 1u);  // the rest kept running
}

TEST_F(LaunchTest, ComponentFailingConfigureStopsEverythingAndIsNamed) {
  const auto file = write_deployment("failcfg.xml", domain_for(4), R"(
  <component name="talker" type="test_talker"><param name="fail_on_configure" value="true"/></component>
  <component name="listener" type="test_listener"/>
)");
  LaunchProcess launch({file, "--duration", "40"});
  ASSERT_EQ(launch.wait_exit(), 1);
  const std::string last = launch.last_line();
  EXPECT_EQ(last.rfind("error: component 'talker' failed: exited with status 1", 0), 0u) << last;
  EXPECT_NE(last.find("fail_on_configure"), std::string::npos) << last;
  for (pid_t pid : launch.started_pids("listener")) EXPECT_FALSE(alive(pid));
  EXPECT_EQ(launch.count_starting("result: "), 0);
}

TEST_F(LaunchTest, SigintStopsEverythingWithinTheLadderBoundAndLeavesNoProcessBehind) {
  // `stubborn` ignores SIGINT and SIGTERM, as does the helper it starts: only the SIGKILL rung
  // (sent to its process group) ends them. The talker hangs in on_finalize: it needs SIGTERM.
  const fs::path comp_dir = dir_ / "components";
  fs::create_directories(comp_dir);
  const std::string script = write_file("components/stubborn", R"sh(#!/bin/sh
if [ "$1" = "--describe" ]; then
  echo '{"type":"stubborn","description":"ignores SIGINT and SIGTERM (launch test)","ports":[],"parameters":[]}'
  exit 0
fi
trap '' INT TERM
sleep 600 &
echo "helper pid $!"
wait
)sh");
  ::chmod(script.c_str(), 0755);
  const auto file = write_deployment("ladder.xml", domain_for(5), R"(
  <component name="talker" type="test_talker"><param name="hang_on_shutdown" value="true"/></component>
  <component name="listener" type="test_listener"><param name="expect" value="1000000"/></component>
  <component name="stubborn" type="stubborn"/>
)");
  LaunchProcess launch({file, "--ready-timeout", "60"}, {"PLIANT_COMPONENT_PATH=" + comp_dir.string()});
  const auto helper_line = launch.wait_for("helper pid ");
  ASSERT_TRUE(helper_line);
  const pid_t helper = static_cast<pid_t>(std::stol(helper_line->substr(helper_line->rfind(' ') + 1)));
  ASSERT_TRUE(launch.wait_for("configured talker"));
  ASSERT_TRUE(launch.wait_for("configured listener"));

  const auto signalled = Clock::now();
  ASSERT_EQ(::kill(launch.pid(), SIGINT), 0);
  const auto code = launch.wait_exit(15s);
  ASSERT_TRUE(code.has_value()) << "the launcher did not exit within 15 s of SIGINT";
  const double took = std::chrono::duration<double>(Clock::now() - signalled).count();
  EXPECT_EQ(*code, 130);
  EXPECT_LT(took, 8.0);
  EXPECT_GE(launch.index_of("talker needed SIGTERM to stop"), 0);
  EXPECT_GE(launch.index_of("stubborn needed SIGKILL to stop"), 0);
  EXPECT_EQ(launch.index_of("listener needed"), -1);
  EXPECT_EQ(launch.last_line(), "stopped by SIGINT");

  std::vector<pid_t> children{helper};
  for (const char* name : {"talker", "listener", "stubborn"}) {
    const auto pids = launch.started_pids(name);
    ASSERT_EQ(pids.size(), 1u) << name;
    children.push_back(pids[0]);
  }
  for (pid_t pid : children) EXPECT_FALSE(alive(pid)) << "pid " << pid << " outlived the launcher";
}

TEST_F(LaunchTest, MalformedDeploymentIsRejectedWithFileAndLine) {
  const auto bad_value = write_file("bad_value.xml", R"(<deployment name="bad" domain="7">
  <component name="talker" type="test_talker"/>

  <component name="listener" type="test_listener" respawn="perhaps"/>
</deployment>
)");
  LaunchProcess launch({bad_value});
  ASSERT_EQ(launch.wait_exit(), 1);
  EXPECT_GE(launch.index_of("bad_value.xml:4"), 0);
  EXPECT_EQ(launch.index_of("started "), -1);

  const auto broken = write_file("broken.xml", "<deployment name=\"broken\">\n  <component name=\"x\" type=\"test_talker\">\n</deployment>\n");
  LaunchProcess launch2({broken});
  ASSERT_EQ(launch2.wait_exit(), 1);
  const std::regex file_line("broken\\.xml:[1-9][0-9]*");
  bool found = false;
  for (const auto& l : launch2.lines()) found |= std::regex_search(l, file_line);
  EXPECT_TRUE(found);
  EXPECT_EQ(launch2.index_of("started "), -1);
}

TEST_F(LaunchTest, TwoLaunchesOnDifferentDomainsRunSideBySide) {
  const auto a = write_deployment("side_a.xml", domain_for(6), R"(
  <component name="talker" type="test_talker"><param name="rate" value="50"/></component>
  <component name="listener" type="test_listener"><param name="expect" value="20"/></component>
)");
  const auto b = write_deployment("side_b.xml", domain_for(7), R"(
  <component name="talker" type="test_talker"><param name="rate" value="50"/></component>
  <component name="listener" type="test_listener"><param name="expect" value="30"/></component>
)");
  LaunchProcess la({a, "--duration", "40"});
  LaunchProcess lb({b, "--duration", "40"});
  ASSERT_EQ(la.wait_exit(), 0);
  ASSERT_EQ(lb.wait_exit(), 0);
  EXPECT_NE(la.last_line().find("received=20"), std::string::npos) << la.last_line();
  EXPECT_NE(lb.last_line().find("received=30"), std::string::npos) << lb.last_line();
}

TEST_F(LaunchTest, DurationExpiryExitsThreeAndOnlyThisHostsComponentsStart) {
  // The listener belongs to another host: this launch starts the talker only, so no result
  // can come and --duration ends the run.
  const auto file = write_deployment("duration.xml", domain_for(8), R"(
  <component name="talker" type="test_talker"/>
  <component name="listener" type="test_listener" host="elsewhere"><param name="expect" value="10"/></component>
)");
  LaunchProcess launch({file, "--duration", "3", "--host", "here"});
  ASSERT_EQ(launch.wait_exit(), 3);
  EXPECT_EQ(launch.last_line(), "result: timeout after 3 s");
  EXPECT_GE(launch.seconds_to_exit(), 3.0);
  EXPECT_EQ(launch.started_pids("talker").size(), 1u);
  EXPECT_TRUE(launch.started_pids("listener").empty());
  EXPECT_GE(launch.index_of("started elsewhere: listener (host elsewhere)"), 0);
}

TEST_F(LaunchTest, FailedTaskResultExitsTwo) {
  // Five samples, ten expected: the listener reports a failure when its timeout expires.
  const auto file = write_deployment("taskfail.xml", domain_for(10), R"(
  <component name="talker" type="test_talker"><param name="count" value="5"/><param name="rate" value="50"/></component>
  <component name="listener" type="test_listener">
    <param name="expect" value="10"/><param name="timeout" value="1"/>
  </component>
)");
  LaunchProcess launch({file, "--duration", "40"});
  ASSERT_EQ(launch.wait_exit(), 2);
  EXPECT_EQ(launch.last_line().rfind("result: failure received=", 0), 0u) << launch.last_line();
}

TEST_F(LaunchTest, SimClockMasterIsActivatedLast) {
  // The talker starts first but publishes the sim clock: everyone else must be active before
  // sim time starts moving.
  const auto file = write_deployment_with("simclock.xml", domain_for(11),
                                          R"( clock="sim" clock_master="talker" real_time_factor="2")", R"(
  <component name="talker" type="test_talker"><param name="rate" value="50"/></component>
  <component name="listener" type="test_listener"><param name="expect" value="20"/></component>
)");
  LaunchProcess launch({file, "--duration", "40"});
  ASSERT_EQ(launch.wait_exit(), 0);
  EXPECT_LT(launch.index_of("started talker (pid "), launch.index_of("started listener (pid "));
  const int listener_active = launch.index_of("active listener");
  const int talker_active = launch.index_of("active talker");
  ASSERT_GE(listener_active, 0);
  ASSERT_GE(talker_active, 0);
  EXPECT_LT(listener_active, talker_active);
  EXPECT_EQ(launch.last_line().rfind("result: success received=20", 0), 0u) << launch.last_line();
}

TEST_F(LaunchTest, ReadyTimeoutNamesTheInputWithoutAWriter) {
  // The writer is assigned to another host whose launcher never runs.
  const auto file = write_deployment("lonely.xml", domain_for(9), R"(
  <component name="talker" type="test_talker" host="hostb">
    <port name="out" topic="lonely_chatter"/>
  </component>
  <component name="listener" type="test_listener" host="hosta">
    <port name="in" topic="lonely_chatter"/>
  </component>
)");
  LaunchProcess launch({file, "--host", "hosta", "--ready-timeout", "3"});
  ASSERT_EQ(launch.wait_exit(), 1);
  const int detail = launch.index_of("listener: configured (inactive), not active; no writer matched for input in (lonely_chatter)");
  EXPECT_GE(detail, 0);
  EXPECT_NE(launch.last_line().find("not ready: listener"), std::string::npos) << launch.last_line();
}

TEST_F(LaunchTest, ExternalInputsAreNotWaitedFor) {
  // external="true": the writer is outside the deployment (a tool, another system) or absent
  // in this variant; the component must still become active.
  const auto file = write_deployment("external.xml", domain_for(12), R"(
  <component name="listener" type="test_listener">
    <param name="timeout" value="0.5"/>
    <port name="in" topic="nobody_writes_this" external="true"/>
  </component>
)");
  LaunchProcess launch({file, "--duration", "30"});
  EXPECT_EQ(launch.wait_exit(), 2);  // activated, then its own timeout: a failure result
  EXPECT_GE(launch.index_of("active listener"), 0);
  EXPECT_EQ(launch.last_line().rfind("result: failure", 0), 0u) << launch.last_line();
}

// ---- issue 12: run isolation, shutdown stop, backoff, lost results ---------------------
// Fixed domains 170..179 (this group's range), one per test.

/// A raw participant of the test on `domain`, for the samples a tool or another run would send.
class TestPeer {
 public:
  explicit TestPeer(int domain) {
    pliant::runtime::DdsOptions o;
    o.domain = domain;
    o.participant_name = "launch_test peer";
    ctx_ = std::make_unique<pliant::runtime::DdsContext>(o);
  }
  template <class T>
  void publish(const char* topic, const char* profile, const T& sample) {
    auto* w = ctx_->create_writer(ctx_->template topic<T>(topic), profile);
    ASSERT_NE(w, nullptr);
    // Latched writers keep the sample for readers that match later; the writer stays alive
    // with the peer.
    ASSERT_TRUE(w->write(const_cast<T*>(&sample)));  // Fast DDS 2.9: bool
  }
  /// A volatile command reaches only readers matched when it is written: wait for `readers`.
  template <class T>
  eprosima::fastdds::dds::DataWriter* matched_writer(const char* topic, const char* profile, int readers) {
    auto* w = ctx_->create_writer(ctx_->template topic<T>(topic), profile);
    const auto deadline = Clock::now() + 20s;
    eprosima::fastdds::dds::PublicationMatchedStatus st;
    while (w->get_publication_matched_status(st) == ReturnCode_t::RETCODE_OK && st.current_count < readers &&
           Clock::now() < deadline) {
      std::this_thread::sleep_for(10ms);  // discovery has no wait-for-match call in Fast DDS 2.9's API
    }
    return st.current_count >= readers ? w : nullptr;
  }

  /// Collects every pliant/status sample of instance `name`.
  class StatusWatch : public eprosima::fastdds::dds::DataReaderListener {
   public:
    explicit StatusWatch(std::string name) : name_(std::move(name)) {}
    void on_data_available(eprosima::fastdds::dds::DataReader* reader) override {
      pliant::system::ComponentStatus s;
      eprosima::fastdds::dds::SampleInfo info;
      while (reader->take_next_sample(&s, &info) == ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data || s.name() != name_) continue;
        std::lock_guard<std::mutex> lock(mutex_);
        samples_.push_back(s);
        cv_.notify_all();
      }
    }
    /// Waits until `pred` holds for the samples so far; false at the deadline.
    bool wait(const std::function<bool(const std::vector<pliant::system::ComponentStatus>&)>& pred,
              std::chrono::duration<double> timeout) {
      std::unique_lock<std::mutex> lock(mutex_);
      return cv_.wait_for(lock, timeout, [&] { return pred(samples_); });
    }

   private:
    std::string name_;
    std::mutex mutex_;
    std::condition_variable cv_;
    std::vector<pliant::system::ComponentStatus> samples_;
  };
  void watch(StatusWatch& w) {
    ctx_->create_reader(ctx_->topic<pliant::system::ComponentStatus>(pliant::runtime::topics::kStatus), "latched", &w,
                        eprosima::fastdds::dds::StatusMask::data_available());
  }

 private:
  std::unique_ptr<pliant::runtime::DdsContext> ctx_;
};

/// "run <id>" from the launcher's "launch ..." line.
std::string run_id_of(LaunchProcess& launch) {
  const auto line = launch.wait_for("launch ");
  if (!line) return {};
  const auto at = line->rfind("; run ");
  return at == std::string::npos ? std::string() : line->substr(at + 6);
}

std::string host_name() {
  char host[256] = {};
  ::gethostname(host, sizeof host - 1);
  return host;
}

TEST_F(LaunchTest, ATaskResultOfAnotherRunIsIgnoredAndJsonResultCarriesUnits) {
  const auto file = write_deployment("runid.xml", 170, R"(
  <component name="talker" type="test_talker"><param name="rate" value="50"/></component>
  <component name="listener" type="test_listener"><param name="expect" value="200"/></component>
)");
  LaunchProcess launch({file, "--duration", "60", "--json-result"});
  const std::string run_id = run_id_of(launch);
  ASSERT_FALSE(run_id.empty());
  EXPECT_NE(run_id.find(host_name() + "-" + std::to_string(launch.pid()) + "-"), std::string::npos) << run_id;
  ASSERT_TRUE(launch.wait_for("all 2 components active"));
  // A failure from "another run" of the same instance name: must not end this run.
  TestPeer peer(170);
  pliant::system::TaskResult foreign;
  foreign.source("listener");
  foreign.success(false);
  foreign.message("not yours");
  foreign.run_id("another-run");
  peer.publish(pliant::runtime::topics::kTaskResult, "latched", foreign);
  ASSERT_TRUE(launch.wait_for("ignored task result from listener of run another-run"));
  ASSERT_EQ(launch.wait_exit(), 0);
  // The text result line, then the JSON object as the last line.
  const auto lines = launch.lines();
  ASSERT_GE(lines.size(), 2u);
  EXPECT_EQ(lines[lines.size() - 2].rfind("result: success received=200", 0), 0u) << lines[lines.size() - 2];
  const auto j = nlohmann::json::parse(launch.last_line());
  EXPECT_EQ(j["outcome"], "success");
  EXPECT_EQ(j["success"], true);
  EXPECT_EQ(j["exit_code"], 0);
  EXPECT_EQ(j["run_id"], run_id);
  EXPECT_EQ(j["source"], "listener");
  ASSERT_TRUE(j["figures"].contains("received")) << j.dump();
  EXPECT_EQ(j["figures"]["received"]["value"], 200);
  EXPECT_TRUE(j["figures"]["received"].contains("unit")) << j.dump();
}

TEST_F(LaunchTest, ASecondLaunchOfTheSameDeploymentOnTheDomainIsRefused) {
  const auto file = write_deployment("twice.xml", 171, R"(
  <component name="talker" type="test_talker"><param name="rate" value="50"/></component>
  <component name="listener" type="test_listener"><param name="expect" value="1000000"/></component>
)");
  LaunchProcess first({file, "--duration", "60"});
  ASSERT_TRUE(first.wait_for("all 2 components active"));
  LaunchProcess second({file, "--duration", "60"});
  ASSERT_EQ(second.wait_exit(30s), pliant::launch::kExitConcurrent);
  EXPECT_TRUE(second.started_pids("talker").empty());
  const std::string last = second.last_line();
  EXPECT_NE(last.find("is already running on domain 171: launched by pid " + std::to_string(first.pid()) +
                      " on host " + host_name()),
            std::string::npos)
      << last;
  EXPECT_NE(last.find("--allow-concurrent"), std::string::npos) << last;
  // The first run is untouched.
  ASSERT_EQ(::kill(first.pid(), SIGINT), 0);
  EXPECT_EQ(first.wait_exit(), 130);
}

TEST_F(LaunchTest, ConcurrentLaunchesOnOneDomainEachGetTheirOwnResult) {
  const auto file = write_deployment("concurrent.xml", 172, R"~(
  <arg name="expect" default="20"/>
  <component name="talker" type="test_talker"><param name="rate" value="50"/></component>
  <component name="listener" type="test_listener"><param name="expect" value="$(arg expect)"/></component>
)~");
  LaunchProcess a({file, "expect:=40", "--duration", "60", "--allow-concurrent"});
  ASSERT_TRUE(a.wait_for("launch "));
  LaunchProcess b({file, "expect:=400", "--duration", "60", "--allow-concurrent"});
  ASSERT_EQ(a.wait_exit(), 0);
  ASSERT_EQ(b.wait_exit(), 0);
  EXPECT_EQ(a.last_line().rfind("result: success received=40", 0), 0u) << a.last_line();
  EXPECT_EQ(b.last_line().rfind("result: success received=400", 0), 0u) << b.last_line();
  // b saw a's result (same instance name, same topic) and left it alone.
  EXPECT_GE(b.index_of("ignored task result from listener of run " + run_id_of(a)), 0);
}

TEST_F(LaunchTest, AShutdownStopEndsTheRunWithTheStopCode) {
  const auto file = write_deployment("shutdown.xml", 173, R"(
  <component name="talker" type="test_talker"><param name="rate" value="50"/></component>
  <component name="listener" type="test_listener"><param name="expect" value="1000000"/></component>
)");
  LaunchProcess launch({file, "--duration", "60", "--json-result"});
  ASSERT_TRUE(launch.wait_for("all 2 components active"));
  TestPeer peer(173);
  pliant::system::Stop stop;
  stop.shutdown(true);
  stop.engaged(true);
  stop.source("launch_test");
  stop.reason("end of test");
  stop.deployment("shutdown_" + std::to_string(::getpid()));
  const auto sent = Clock::now();
  peer.publish(pliant::runtime::topics::kStop, "latched", stop);
  ASSERT_EQ(launch.wait_exit(), pliant::launch::kExitStopped);
  // Bounded: the components' own finalisation, at worst the grace and the ladder.
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - sent).count(),
            pliant::launch::kShutdownGrace + 3 + 2 + 2);
  EXPECT_GE(launch.index_of("received shutdown stop from launch_test: end of test"), 0);
  const auto lines = launch.lines();
  ASSERT_GE(lines.size(), 2u);
  EXPECT_EQ(lines[lines.size() - 2], "stopped by pliant stop from launch_test: end of test");
  EXPECT_EQ(nlohmann::json::parse(launch.last_line())["outcome"], "stopped");
  EXPECT_EQ(launch.index_of("needed SIGKILL"), -1);
  for (const char* name : {"talker", "listener"})
    for (pid_t pid : launch.started_pids(name)) EXPECT_FALSE(alive(pid)) << name;
}

TEST_F(LaunchTest, RespawnBacksOffExponentially) {
  // Fails in configure every time: restarts at 0.2, 0.4, 0.8 s, then the launcher gives up.
  const auto file = write_deployment("backoff.xml", 174, R"(
  <component name="talker" type="test_talker" respawn="true" respawn_delay="0.2" max_retries="3">
    <param name="fail_on_configure" value="true"/>
  </component>
)");
  LaunchProcess launch({file, "--duration", "60"});
  ASSERT_EQ(launch.wait_exit(), 1);
  EXPECT_NE(launch.last_line().find("gave up after 3 respawns"), std::string::npos) << launch.last_line();
  int at = 0;
  for (int n = 1; n <= 3; ++n) {
    const double delay = 0.2 * (1 << (n - 1));
    const std::string respawn = fmt::format("respawn talker ({}/3): exited with status 1; next start in {:g} s", n, delay);
    const int r = launch.index_from(respawn, at);
    ASSERT_GE(r, 0) << respawn;
    const int started = launch.index_from(fmt::format("started talker (pid "), r);
    ASSERT_GE(started, 0);
    // The launcher's own measure of the downtime (the test's line arrival times carry the
    // pipe's jitter): "started talker (pid N, respawn n/3) 0.20 s after it exited".
    const std::string line = launch.lines()[static_cast<std::size_t>(started)];
    const std::string tag = fmt::format("respawn {}/3) ", n);
    const auto at_respawn = line.find(tag);
    ASSERT_NE(at_respawn, std::string::npos) << line;
    const double down = std::stod(line.substr(at_respawn + tag.size()));
    EXPECT_GE(down, delay) << line;
    EXPECT_LT(down, delay + 0.5) << line;
    at = started;
  }
}

TEST_F(LaunchTest, ABackoffLongerThanTheReadyTimeoutDoesNotCountAgainstTheRestart) {
  // Killed once; the respawn waits 3 s, longer than the 2 s --ready-timeout: the restarted
  // talker has the ready timeout from its new start, not from its death.
  const auto file = write_deployment("late_respawn.xml", 177, R"(
  <component name="talker" type="test_talker" respawn="true" respawn_delay="3" max_retries="1">
    <param name="rate" value="50"/>
    <port name="out" qos="sensor"/>
  </component>
  <component name="listener" type="test_listener">
    <param name="expect" value="300"/>
    <port name="in" qos="sensor"/>
  </component>
)");
  LaunchProcess launch({file, "--duration", "45", "--ready-timeout", "2"});
  ASSERT_TRUE(launch.wait_for("all 2 components active"));
  const auto first = launch.started_pids("talker");
  ASSERT_EQ(first.size(), 1u);
  ASSERT_EQ(::kill(first[0], SIGKILL), 0);
  ASSERT_TRUE(launch.wait_for("respawn talker (1/1): exited with signal 9; next start in 3 s"));
  ASSERT_EQ(launch.wait_exit(), 0) << launch.last_line();
  EXPECT_EQ(launch.last_line().rfind("result: success ", 0), 0u) << launch.last_line();
  EXPECT_EQ(launch.count_of("active talker"), 2);
}

TEST_F(LaunchTest, AComponentDeactivatedByTheUserStaysInactive) {
  // After a component has been active once its state is the user's: the launcher must not
  // activate it again, nor fail it as "not active again" (the ready timeout is 4 s here).
  const auto file = write_deployment("deactivate.xml", 176, R"(
  <component name="talker" type="test_talker"><param name="rate" value="50"/></component>
  <component name="listener" type="test_listener"><param name="expect" value="1000000"/></component>
)");
  LaunchProcess launch({file, "--duration", "60", "--ready-timeout", "4"});
  ASSERT_TRUE(launch.wait_for("all 2 components active"));
  const auto talker = launch.started_pids("talker");
  ASSERT_EQ(talker.size(), 1u);
  TestPeer peer(176);
  TestPeer::StatusWatch status("talker");
  peer.watch(status);
  auto* w = peer.matched_writer<pliant::system::LifecycleCommand>(pliant::runtime::topics::kLifecycle, "reliable", 2);
  ASSERT_NE(w, nullptr) << "the components' lifecycle readers did not match";
  pliant::system::LifecycleCommand cmd;
  cmd.deployment("deactivate_" + std::to_string(::getpid()));
  cmd.target("talker");
  cmd.transition(pliant::system::LifecycleTransition::DEACTIVATE);
  cmd.seq(1);
  cmd.source("pliant lifecycle");
  ASSERT_TRUE(w->write(&cmd));
  using pliant::system::LifecycleState;
  using Samples = std::vector<pliant::system::ComponentStatus>;
  std::size_t inactive_at = 0;
  ASSERT_TRUE(status.wait(
      [&](const Samples& v) {
        for (std::size_t i = 0; i < v.size(); ++i) {
          if (v[i].pid() == talker[0] && v[i].state() == LifecycleState::INACTIVE) {
            inactive_at = i;
            return true;
          }
        }
        return false;
      },
      20s));
  // Ten heartbeats later (0.5 s each, past the 4 s ready timeout) it is still inactive.
  ASSERT_TRUE(status.wait([&](const Samples& v) { return v.size() >= inactive_at + 11; }, 20s));
  ASSERT_TRUE(status.wait(
      [&](const Samples& v) {
        for (std::size_t i = inactive_at; i < v.size(); ++i)
          EXPECT_EQ(v[i].state(), LifecycleState::INACTIVE) << "heartbeat " << i - inactive_at;
        return true;
      },
      1s));
  EXPECT_EQ(launch.count_of("active talker"), 1);
  EXPECT_EQ(launch.index_of("not active again"), -1);
  ASSERT_EQ(::kill(launch.pid(), SIGINT), 0);
  EXPECT_EQ(launch.wait_exit(), 130);
}

TEST_F(LaunchTest, AResultLostStatusIsReportedInsteadOfATimeout) {
  const std::string name = "lost_" + std::to_string(::getpid());
  const auto file = write_deployment("lost.xml", 175, R"(
  <component name="talker" type="test_talker"><param name="rate" value="50"/></component>
  <component name="listener" type="test_listener"><param name="expect" value="1000000"/></component>
)");
  LaunchProcess launch({file, "--duration", "60"});
  const std::string run_id = run_id_of(launch);
  ASSERT_TRUE(launch.wait_for("all 2 components active"));
  const auto pids = launch.started_pids("listener");
  ASSERT_EQ(pids.size(), 1u);
  // What the runtime publishes when a result write failed for good (issue 12, section 3),
  // sent here for the listener's own process and run.
  TestPeer peer(175);
  pliant::system::ComponentStatus s;
  s.name("listener");
  s.type("test_listener");
  s.deployment(name);
  s.pid(pids[0]);
  s.run_id(run_id);
  s.state(pliant::system::LifecycleState::ACTIVE);
  s.message("result lost: write returned RETCODE_TIMEOUT 3 times");
  peer.publish(pliant::runtime::topics::kStatus, "latched", s);
  ASSERT_EQ(launch.wait_exit(), 1);
  EXPECT_EQ(launch.last_line(),
            "error: result lost: component 'listener' could not publish its task result: result lost: write returned "
            "RETCODE_TIMEOUT 3 times");
  EXPECT_EQ(launch.index_of("result: timeout"), -1);
}

// ---- small pure pieces of the launcher ---------------------------------------------------

TEST(LaunchText, ResultLineKeepsFigureNamesAndFormatsValuesLikePercentG) {
  EXPECT_EQ(pliant::launch::format_result_line(true, {{"tip_error_mm", 0.81}, {"received", 20}}),
            "result: success tip_error_mm=0.81 received=20");
  EXPECT_EQ(pliant::launch::format_result_line(false, {{"elapsed s", 1.0 / 3}}), "result: failure elapsed_s=0.333333");
  EXPECT_EQ(pliant::launch::format_result_line(true, {}), "result: success");
}

TEST(LaunchText, ResultLineParsesBackWhatTheLauncherWrites) {
  using pliant::launch::parse_result_line;
  const std::string line = pliant::launch::format_result_line(false, {{"tip error mm", 1.25}, {"n", 3}});
  const auto r = parse_result_line("launching\nmetrics  | t=1s INFO result: success x=9\n" + line + "\n");
  EXPECT_TRUE(r.found);
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.line, line);
  EXPECT_EQ(r.figures.size(), 2u);
  EXPECT_EQ(r.figures.at("tip_error_mm"), 1.25);
  EXPECT_EQ(r.figures.at("n"), 3.0);
  // A component's log line quoting a result is not the launcher's; the last launcher line wins.
  EXPECT_FALSE(parse_result_line("a | result: success x=1\n").found);
  const auto last = parse_result_line("result: failure a=1\nresult: success a=2 b=nan c=-inf d=oops\n");
  EXPECT_TRUE(last.success);
  EXPECT_EQ(last.figures.at("a"), 2.0);
  EXPECT_TRUE(std::isnan(last.figures.at("b")));
  EXPECT_TRUE(std::isinf(last.figures.at("c")));
  EXPECT_EQ(last.figures.count("d"), 0u);  // not a number: left out
  EXPECT_FALSE(parse_result_line("result: timeout after 5 s\n").found);
  EXPECT_FALSE(parse_result_line("").found);
}

TEST(LaunchText, WaitStatusText) {
  EXPECT_EQ(pliant::launch::describe_wait_status(9), "exited with signal 9");      // WTERMSIG 9
  EXPECT_EQ(pliant::launch::describe_wait_status(1 << 8), "exited with status 1");  // WEXITSTATUS 1
}

TEST(LaunchText, LineSplitterHoldsPartialLinesAndBoundsLongOnes) {
  pliant::launch::LineSplitter s(8);
  std::vector<std::string> got;
  auto sink = [&](std::string_view l) { got.emplace_back(l); };
  s.feed("ab", sink);
  EXPECT_TRUE(got.empty());
  s.feed("c\r\nde\nf", sink);
  EXPECT_EQ(got, (std::vector<std::string>{"abc", "de"}));
  s.feed("0123456789", sink);
  EXPECT_EQ(got.back(), "f0123456");
  s.flush(sink);
  EXPECT_EQ(got.back(), "789");
}

}  // namespace
