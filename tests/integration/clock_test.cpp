// The sim clock's protocols (components/runtime/include/pliant/runtime/clock.hpp), end to end:
// real launcher, real processes (tests/integration/clock_test.xml: a feedback loop a -> b -> c
// -> a of clock_test_node, a the clock master). DDS domains 2-8 (tests/README.md).
//  - lockstep: two runs give bit-identical traces (every input's stamp, value and arrival
//    instant) and identical digests;
//  - lockstep grants land only on instants at which an activity is due (idle time skipped);
//  - free: the achieved rate matches the rtf, and the clock costs ~5 samples per wall second;
//  - a clock master killed mid-run (SIGKILL, respawned by the launcher) resumes from the
//    followers' time, in lockstep and in free mode: the run completes and no stamp goes back;
//  - lockstep with b and c in one container (domains 42-43): the master sees one participant
//    (the container's clock hub), and the traces equal those of b and c as processes;
//  - a lockstep master alone at an rtf it cannot reach stops on SIGINT at once (domain 44);
//  - a container member activated while the container's round is open runs it (domain 84);
//  - a declared long-running activity holds the lockstep clock, bit for bit; a stopped
//    process is still excluded (domain 85);
//  - a follower killed mid-run and respawned handles nothing before its first grant: no stamp
//    goes back (domain 9).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <fastdds/dds/publisher/DataWriter.hpp>

#include "tests/support/deployment_run.hpp"
#include "tests/support/topic_probe.hpp"
#include "pliant/idl/system_traits.hpp"
#include "pliant/runtime/clock.hpp"
#include "pliant/runtime/system_topics.hpp"

namespace {

using pliant::testing::read_text_file;
using pliant::testing::started_pid;

using Outcome = pliant::testing::DeploymentOutcome;
using SampleInfo = eprosima::fastdds::dds::SampleInfo;
const std::string kDeployment = "../tests/integration/clock_test.xml";

std::string temp_path(const std::string& what) {
  return "/tmp/pliant_clock_test_" + what + "_" + std::to_string(::getpid()) + ".txt";
}

// Trace lines are "<kind> <ns> ...": those stamped at or before ns.
std::string lines_up_to(const std::string& trace, std::int64_t ns) {
  std::istringstream in(trace);
  std::string line, kept;
  while (std::getline(in, line)) {
    char kind = 0;
    long long t = 0;
    if (std::sscanf(line.c_str(), "%c %lld", &kind, &t) == 2 && t <= ns) kept += line + "\n";
  }
  return kept;
}

// The stamp of the nth input ("R" line) of c's trace; 0 if there are fewer.
std::int64_t nth_input_ns(const std::string& trace, int n) {
  std::istringstream in(trace);
  std::string line;
  int k = 0;
  while (std::getline(in, line)) {
    long long t = 0;
    if (std::sscanf(line.c_str(), "R %lld", &t) == 1 && ++k == n) return t;
  }
  return 0;
}

std::size_t count_lines(const std::string& text) { return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')); }

TEST(ClockLockstep, TwoRunsAreBitIdentical) {
  // 200 inputs at c (a at 50 Hz, relayed by b): 4 s sim, with a's value depending on c's
  // feedback and c's on a's. At rtf 20 a process that saw a sample one step late would write
  // a different value from then on.
  // One transport: with shm+udp every same-host sample is sent over both and taken by
  // whichever receive thread gets there first, so a sample can still be in the other thread
  // while the grant round behind it is delivered (clock.hpp, "Not covered").
  ::setenv("PLIANT_TRANSPORT", "shm", 1);
  struct Run {
    std::string a, c;
    Outcome o;
  };
  std::vector<Run> runs;
  for (int i = 0; i < 2; ++i) {
    Run r;
    const std::string ta = temp_path("lockstep_a" + std::to_string(i)), tc = temp_path("lockstep_c" + std::to_string(i));
    r.o = pliant::testing::run_deployment(
        kDeployment, {"domain:=" + std::to_string(2 + i), "mode:=lockstep", "rtf:=20", "expect:=200",
                      "trace_a:=" + ta, "trace_c:=" + tc},
        "lockstep" + std::to_string(i), 60.0);
    r.a = read_text_file(ta);
    r.c = read_text_file(tc);
    std::remove(ta.c_str());
    std::remove(tc.c_str());
    ASSERT_TRUE(r.o.have_result && r.o.success) << r.o.tail();
    runs.push_back(std::move(r));
  }
  // The traces go on until the launcher stops the processes, which is not an instant of the
  // protocol (measured: 280 and 283 lines of c): compare what both runs wrote before the
  // instant c reported (its 200th input; rounds of that instant may still be running when
  // the launcher stops the processes).
  const std::int64_t report_ns = nth_input_ns(runs[0].c, 200);
  ASSERT_GT(report_ns, 0) << "c's trace has fewer than 200 inputs";
  EXPECT_EQ(nth_input_ns(runs[1].c, 200), report_ns);
  const std::string c0 = lines_up_to(runs[0].c, report_ns - 1), c1 = lines_up_to(runs[1].c, report_ns - 1);
  const std::string a0 = lines_up_to(runs[0].a, report_ns - 1), a1 = lines_up_to(runs[1].a, report_ns - 1);
  // c: 199 inputs and its own ~80 timer writes; a: its ~200 writes and c's feedback.
  EXPECT_GE(count_lines(c0), 199u + 60u);
  EXPECT_GE(count_lines(a0), 199u + 60u);
  EXPECT_EQ(runs[0].o.at("digest"), runs[1].o.at("digest"));
  EXPECT_TRUE(c0 == c1) << "c's traces differ:\n--- run 1\n" << c0.substr(0, 2000) << "\n--- run 2\n" << c1.substr(0, 2000);
  EXPECT_TRUE(a0 == a1) << "a's traces differ";
  EXPECT_EQ(runs[0].o.at("backwards"), 0.0);
  // The start gate (runner.cpp): the first grant waited for b's and c's joining replies (a
  // follower first seen after grant 1 took a's 20 ms sample in the 40 ms grant: 2 of ~12 runs
  // under load differed before the gate).
  for (const auto& r : runs)
    EXPECT_NE(r.o.log.find("every participant joined (b, c)"), std::string::npos) << r.o.tail();
  ::unsetenv("PLIANT_TRANSPORT");
}

TEST(ClockLockstep, ContainerAnswersOnceForItsMembersWithTheSameResults) {
  // b and c in one container (clock_test.xml container:=true): its clock hub follows the clock
  // for both, so the master waits for one reply per round from it (not one from b and one
  // from c), and the run is the process run's bit for bit: the hub answers a round only once
  // both members have, so every sample of a round is queued before the next one (clock.hpp).
  ::setenv("PLIANT_TRANSPORT", "shm", 1);
  struct Run {
    std::string a, c;
    Outcome o;
  };
  std::vector<Run> runs;
  for (const bool container : {true, false}) {
    const int domain = container ? 42 : 43;
    Run r;
    const std::string tag = container ? "container" : "processes";
    const std::string ta = temp_path("hub_a_" + tag), tc = temp_path("hub_c_" + tag);
    r.o = pliant::testing::run_deployment(
        kDeployment, {"domain:=" + std::to_string(domain), "mode:=lockstep", "rtf:=20", "expect:=200",
                      "container:=" + std::string(container ? "true" : "false"), "trace_a:=" + ta, "trace_c:=" + tc},
        "hub_" + tag, 60.0);
    r.a = read_text_file(ta);
    r.c = read_text_file(tc);
    std::remove(ta.c_str());
    std::remove(tc.c_str());
    ASSERT_TRUE(r.o.have_result && r.o.success) << r.o.tail();
    runs.push_back(std::move(r));
  }
  // Who answers the master, from the master itself: its start gate names the participants it
  // waited for (the launcher's --lockstep-followers, each seen replying before grant 1) and its
  // shutdown line counts them. (A probe on pliant/clock_done missed c in 3 of 3 runs on an idle
  // machine: at rtf 20 the run lasts 0.2 s wall and c is gone before a new participant matches.)
  EXPECT_NE(runs[1].o.log.find("every participant joined (b, c)"), std::string::npos) << runs[1].o.tail();
  // The master's own count (its shutdown line).
  EXPECT_NE(runs[0].o.log.find("lockstep participants: 1"), std::string::npos) << runs[0].o.tail();
  EXPECT_NE(runs[1].o.log.find("lockstep participants: 2"), std::string::npos) << runs[1].o.tail();
  // The launcher names the container (its hub answers for b and c) to the master's start gate.
  EXPECT_NE(runs[0].o.log.find("every participant joined (bc)"), std::string::npos) << runs[0].o.tail();
  EXPECT_NE(runs[0].o.log.find("clock hub: received"), std::string::npos) << runs[0].o.tail();
  // The same comparison as TwoRunsAreBitIdentical, the container run against the process run.
  const std::int64_t report_ns = nth_input_ns(runs[1].c, 200);
  ASSERT_GT(report_ns, 0) << "c's trace has fewer than 200 inputs";
  EXPECT_EQ(nth_input_ns(runs[0].c, 200), report_ns);
  const std::string c0 = lines_up_to(runs[0].c, report_ns - 1), c1 = lines_up_to(runs[1].c, report_ns - 1);
  const std::string a0 = lines_up_to(runs[0].a, report_ns - 1), a1 = lines_up_to(runs[1].a, report_ns - 1);
  EXPECT_GE(count_lines(c0), 199u + 60u);
  EXPECT_EQ(runs[0].o.at("digest"), runs[1].o.at("digest"));
  EXPECT_TRUE(c0 == c1) << "c's traces differ:\n--- container\n" << c0.substr(0, 2000) << "\n--- processes\n"
                        << c1.substr(0, 2000);
  EXPECT_TRUE(a0 == a1) << "a's traces differ";
  EXPECT_EQ(runs[0].o.at("backwards"), 0.0);
  ::unsetenv("PLIANT_TRANSPORT");
}

// Sends lifecycle commands as `pliant lifecycle` does, from a participant matched beforehand.
class LifecycleSender {
 public:
  explicit LifecycleSender(int domain) {
    pliant::runtime::DdsOptions o;
    o.domain = domain;
    o.participant_name = "clock_test lifecycle";
    dds_ = std::make_unique<pliant::runtime::DdsContext>(o);
    writer_ = dds_->create_writer(
        dds_->topic<pliant::system::LifecycleCommand>(pliant::runtime::topics::kLifecycle), "reliable");
  }
  /// Readers matched (each component has one).
  int matched() const {
    eprosima::fastdds::dds::PublicationMatchedStatus st;
    writer_->get_publication_matched_status(st);
    return st.current_count;
  }
  bool send(const std::string& target, pliant::system::LifecycleTransition t) {
    pliant::system::LifecycleCommand c;
    c.deployment("clock_test");
    c.target(target);
    c.transition(t);
    c.seq(++seq_);
    c.source("clock_test");
    return writer_->write(&c);
  }

 private:
  std::unique_ptr<pliant::runtime::DdsContext> dds_;
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
  std::uint64_t seq_ = 0;
};

bool wait_until(const std::function<bool()>& condition, double timeout_s) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < deadline) {
    if (condition()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return condition();
}

TEST(ClockLockstep, ContainerMemberActivatedDuringAnOpenRoundRunsIt) {
  // b and c in one container; b's timer at t = 2 s waits 4 s wall (below the master's 5 s), so
  // the container's round of t = 2 s stays open; meanwhile c is deactivated and activated
  // again (pliant lifecycle), so it joins the lockstep set inside that open round. The hub
  // hands a joining member the open round from inside its report (clock_hub.hpp done()); the
  // member held its own grant lock across that call, deadlocked against itself and kept the
  // hub's lock for good: the container never answered again, the master went on without it
  // after 5 s, and c never reported (the dough runs' "received 1 clock samples" and "'services'
  // did not answer grant 1", docs/dough.md). Now c runs the open round and the run completes
  // with the container waited for throughout. Domain 84.
  using pliant::system::LifecycleTransition;
  const std::string marker = temp_path("join_busy_marker");
  std::remove(marker.c_str());
  LifecycleSender lifecycle(84);
  // Members' rounds on their own executors (the hub wakes them, as before 2026-12-21 06:00): run
  // on the hub's DDS thread, b's 4 s would hold the container's receive thread and c would not
  // even get its commands. The join is the same code in every mode.
  ::setenv("PLIANT_LOCKSTEP_COMPAT", "1", 1);
  const pliant::testing::LaunchedDeployment l = pliant::testing::start_deployment(
      kDeployment, {"domain:=84", "mode:=lockstep", "rtf:=20", "expect:=150", "container:=true", "b_busy_at:=2",
                    "b_busy_wall_s:=4", "b_busy_marker:=" + marker},
      30.0, "join_open_round");
  ::unsetenv("PLIANT_LOCKSTEP_COMPAT");
  const bool busy = wait_until([&] { return std::filesystem::exists(marker); }, 40.0);
  if (busy) {
    // At rtf 20 b is busy 0.1 s wall after activation, sooner than discovery may have matched
    // this writer with the container's readers (a, b and c each have one).
    EXPECT_TRUE(wait_until([&] { return lifecycle.matched() >= 3; }, 2.5)) << "matched " << lifecycle.matched();
    EXPECT_TRUE(lifecycle.send("c", LifecycleTransition::DEACTIVATE));
    EXPECT_TRUE(lifecycle.send("c", LifecycleTransition::ACTIVATE));
  }
  const Outcome o = pliant::testing::wait_deployment(l, 45.0);
  std::remove(marker.c_str());
  ASSERT_TRUE(busy) << "b never began its wall-time wait:\n" << o.tail();
  EXPECT_NE(o.log.find("lifecycle activate requested by clock_test"), std::string::npos) << o.tail();
  ASSERT_TRUE(o.have_result && o.success) << "c never reported: the container stopped answering\n" << o.tail();
  EXPECT_NE(o.log.find("0 participants not waited for"), std::string::npos) << o.tail();
  EXPECT_EQ(o.at("backwards"), 0.0);
}

TEST(ClockLockstep, DeclaredLongActivityHoldsTheClockAStoppedProcessIsExcluded) {
  // b's timer at t = 1 s computes for 6 s wall, past the master's 5 s per round. Declared
  // long-running (busy_declared_s, Component::declare_long_running), b's heartbeat thread sends
  // busy notes and the master waits: the run is the undisturbed run's bit for bit. Then the
  // same with b stopped (SIGSTOP) inside its computation: the notes stop and the master goes on
  // without b 5 s after the last one.
  // Processes, one transport (as TwoRunsAreBitIdentical). Domain 85.
  ::setenv("PLIANT_TRANSPORT", "shm", 1);
  const std::vector<std::string> common = {"domain:=85", "mode:=lockstep", "rtf:=20", "expect:=200"};
  auto with = [&](std::vector<std::string> extra) {
    std::vector<std::string> args = common;
    args.insert(args.end(), extra.begin(), extra.end());
    return args;
  };
  const std::string tc0 = temp_path("busy_c_plain"), tc1 = temp_path("busy_c_held");
  const Outcome plain = pliant::testing::run_deployment(kDeployment, with({"trace_c:=" + tc0}), "busy_plain", 60.0);
  const Outcome held = pliant::testing::run_deployment(
      kDeployment, with({"trace_c:=" + tc1, "b_busy_at:=1", "b_busy_wall_s:=6", "b_busy_declared_s:=30"}), "busy_held",
      60.0);
  const std::string c0 = read_text_file(tc0), c1 = read_text_file(tc1);
  std::remove(tc0.c_str());
  std::remove(tc1.c_str());
  ASSERT_TRUE(plain.have_result && plain.success) << plain.tail();
  ASSERT_TRUE(held.have_result && held.success) << held.tail();
  EXPECT_GE(held.wall_s, 6.0) << "b's computation did not run";
  EXPECT_NE(held.log.find("activity 'tick' runs long"), std::string::npos) << held.tail();
  EXPECT_NE(held.log.find("waiting for 'b' past 5 s"), std::string::npos) << held.tail();
  EXPECT_NE(held.log.find("'b' answered grant"), std::string::npos) << held.tail();
  EXPECT_NE(held.log.find("0 participants not waited for"), std::string::npos) << held.tail();
  EXPECT_EQ(held.at("digest"), plain.at("digest"));
  const std::int64_t report_ns = nth_input_ns(c0, 200);
  ASSERT_GT(report_ns, 0) << "c's trace has fewer than 200 inputs";
  EXPECT_TRUE(lines_up_to(c0, report_ns) == lines_up_to(c1, report_ns)) << "c's traces differ";

  // b stopped inside its declared computation: a process whose heartbeat stops is excluded
  // (the launcher, which sees no status from it either, kills it then: no result here).
  const std::string marker = temp_path("busy_stop_marker");
  std::remove(marker.c_str());
  const pliant::testing::LaunchedDeployment l = pliant::testing::start_deployment(
      kDeployment, with({"b_busy_at:=1", "b_busy_wall_s:=8", "b_busy_declared_s:=30", "b_busy_marker:=" + marker}), 40.0,
      "busy_stopped");
  std::optional<pid_t> b;
  const bool busy = wait_until([&] { return std::filesystem::exists(marker); }, 40.0);
  bool excluded = false;
  if (busy) {
    b = started_pid(read_text_file(l.log_path), "b", 0);
    std::this_thread::sleep_for(std::chrono::milliseconds(1000));  // a note or two first
    if (b) ::kill(*b, SIGSTOP);
    excluded = wait_until([&] { return read_text_file(l.log_path).find("of its last busy note") != std::string::npos; },
                          15.0);
    if (b) ::kill(*b, SIGCONT);
  }
  const Outcome o = pliant::testing::wait_deployment(l, 50.0);
  std::remove(marker.c_str());
  ::unsetenv("PLIANT_TRANSPORT");
  ASSERT_TRUE(busy && b) << o.tail();
  EXPECT_TRUE(excluded) << "the master kept waiting for a stopped process:\n" << o.tail();
  EXPECT_NE(o.log.find("'b' did not answer grant"), std::string::npos) << o.tail();
}

TEST(ClockLockstep, MasterAtAnUnreachableRtfStopsOnSigint) {
  // A lockstep master with nobody to wait for releases each grant as soon as the previous one
  // is done when its rtf is out of reach; it used to stay in that loop and miss SIGINT (the
  // runtime's 5 s bound then ended it with 124, a launcher had to send SIGTERM). It must
  // finalize (its shutdown line) and exit 0 well within the bound.
  const char* build = std::getenv("PLIANT_BUILD_DIR");
  ASSERT_NE(build, nullptr) << "PLIANT_BUILD_DIR (set by ctest)";
  const std::string exe = std::string(build) + "/bin/clock_test_node";
  const std::string qos = pliant::testing::source_dir() + "/deployments/profiles/pliant_qos.xml";
  const std::string log_path = temp_path("solo_master");
  std::vector<std::string> args = {exe, "--name", "solo", "--domain", "44", "--clock", "sim", "--clock-master",
                                   "--clock-mode", "lockstep", "--real-time-factor", "1000", "--param", "rate=200",
                                   "--qos-file", qos, "--autostart"};
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const int fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(exe.c_str(), argv.data());
    ::_exit(127);
  }
  // Active and granting: 1.5 s is ample for start-up on a loaded machine.
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, WNOHANG), 0) << "the master exited early:\n" << read_text_file(log_path);
  ASSERT_EQ(::kill(pid, SIGINT), 0);
  const auto t0 = std::chrono::steady_clock::now();
  pid_t done = 0;
  while ((done = ::waitpid(pid, &status, WNOHANG)) == 0 && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(8))
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  const double took_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (done == 0) {
    ::kill(pid, SIGKILL);
    ::waitpid(pid, &status, 0);
  }
  const std::string log = read_text_file(log_path);
  std::remove(log_path.c_str());
  std::printf("[solo_master] exit after SIGINT in %.3f s\n", took_s);
  ASSERT_EQ(done, pid) << "still running 8 s after SIGINT:\n" << log;
  ASSERT_TRUE(WIFEXITED(status)) << log;
  EXPECT_EQ(WEXITSTATUS(status), 0) << "124: the runtime's 5 s bound ended it, the stop was not taken\n" << log;
  // Measured 0.0x s; the executor takes the stop within one 20 ms pass, finalize waits up to
  // 0.6 s for acknowledgments of its latched status and result.
  EXPECT_LT(took_s, 2.0) << log;
  // The master did run behind its rtf (else this test does not exercise the unreachable case).
  std::smatch m;
  ASSERT_TRUE(std::regex_search(log, m, std::regex(R"(achieved rtf ([0-9.]+))"))) << log;
  EXPECT_LT(std::stod(m[1].str()), 1000.0) << log;
}

TEST(ClockLockstep, GrantsSkipIdleTime) {
  // a at 1 Hz, b and c at 2 Hz: the only instants with anything due are multiples of 0.5 s,
  // so every grant is one of them, and in 8 s of sim time there are 16 of them (plus t = 0).
  // Every grant and round the master sent is read from its own record (PLIANT_LOCKSTEP_TRACE,
  // runtime/src/lockstep_trace.hpp): a probe of the test's matched the master after its first
  // 3-4 grants at load 16 (a grant lasts ~25 ms wall at rtf 20).
  const int domain = 4;
  const std::string dir = "/tmp/pliant_clock_test_grants_" + std::to_string(::getpid());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  ::setenv("PLIANT_LOCKSTEP_TRACE", dir.c_str(), 1);
  const Outcome o = pliant::testing::run_deployment(
      kDeployment,
      {"domain:=" + std::to_string(domain), "mode:=lockstep", "rtf:=20", "a_rate:=1", "b_rate:=2", "c_rate:=2",
       "expect:=12"},
      "grants_skip", 60.0);
  ::unsetenv("PLIANT_LOCKSTEP_TRACE");
  ASSERT_TRUE(o.have_result && o.success) << o.tail();
  std::map<std::uint64_t, std::int64_t> grants;        // grant -> ns
  std::map<std::uint64_t, std::uint32_t> max_round;    // grant -> its last round
  std::uint64_t samples = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().filename().string().rfind("a.", 0) != 0) continue;  // the master's own file
    std::istringstream in(read_text_file(entry.path().string()));
    std::string line;
    while (std::getline(in, line)) {
      long long t = 0, before = 0, ns = 0;
      unsigned long long g = 0;
      unsigned r = 0;
      char event[16] = {0};
      if (std::sscanf(line.c_str(), "%lld %15s %llu %u %lld %lld", &t, event, &g, &r, &before, &ns) != 6) continue;
      if (std::string(event) != "pub") continue;
      ++samples;
      grants[g] = ns;
      max_round[g] = std::max(max_round[g], static_cast<std::uint32_t>(r));
    }
  }
  std::filesystem::remove_all(dir);
  std::set<std::int64_t> instants;
  for (const auto& [g, ns] : grants) {
    EXPECT_EQ(ns % 500'000'000, 0) << "grant " << g << " at " << ns << " ns: no activity is due then";
    instants.insert(ns);
  }
  // Every instant once, each of 0, 0.5, ..., 4 s among them (after c's 12th input the launcher
  // stops b and c first, and the master alone then grants its own 1 Hz instants only).
  EXPECT_EQ(instants.size(), grants.size()) << "an instant granted twice";
  for (std::int64_t ns = 0; ns <= 4'000'000'000; ns += 500'000'000)
    EXPECT_EQ(instants.count(ns), 1u) << "instant " << ns << " ns not granted";
  // The chain a -> b -> c takes a round per hop and no quiet round after it (clock.hpp: an
  // instant settles at the first round in which nobody published): rounds 0, 1 and 2 at most.
  std::uint32_t deepest = 0;
  for (const auto& [g, r] : max_round) {
    EXPECT_LE(r, 2u) << "grant " << g;
    deepest = std::max(deepest, r);
  }
  EXPECT_EQ(deepest, 2u) << "no instant went through the whole chain a -> b -> c";
  std::printf("[grants_skip] %zu grants over %.1f s sim in %llu clock samples (ticks: 1600 at sim_step 5 ms)\n",
              instants.size(), static_cast<double>(*instants.rbegin()) * 1e-9, static_cast<unsigned long long>(samples));
}

TEST(ClockFree, PacesAtTheRealTimeFactorWithAFewSamplesPerSecond) {
  // rtf 4, 400 inputs at 50 Hz: 8 s sim, 2 s wall. Followers extrapolate the master's
  // reference: no per-step traffic, and the rate is the requested one.
  // The clock traffic is counted by the followers themselves (their shutdown line: "clock
  // follower (free): received N clock samples over W s wall (R/s)"); a probe of the test's own
  // that matched the master late counted 7 of its 12 samples once (CI, 2026-12-21).
  const int domain = 5;
  const Outcome o = pliant::testing::run_deployment(
      kDeployment, {"domain:=" + std::to_string(domain), "mode:=free", "rtf:=4", "expect:=400"}, "free_pacing", 60.0);
  ASSERT_TRUE(o.have_result && o.success) << o.tail();
  const std::regex line(R"(\n(b|c) +\| [^\n]*clock follower \(free\): received ([0-9]+) clock samples over ([0-9.]+) s wall)");
  int followers = 0;
  for (auto it = std::sregex_iterator(o.log.begin(), o.log.end(), line); it != std::sregex_iterator(); ++it) {
    const double n = std::stod((*it)[2].str()), wall_s = std::stod((*it)[3].str());
    ASSERT_GT(wall_s, 1.0) << (*it)[0].str();
    const double per_s = n / wall_s;
    std::printf("[free_pacing] %s: %.0f clock samples over %.2f s wall, %.1f per second\n", (*it)[1].str().c_str(), n,
                wall_s, per_s);
    EXPECT_GT(per_s, 3.0) << (*it)[0].str();
    EXPECT_LT(per_s, 7.0) << (*it)[0].str();  // 5 per second, whatever the step or the rtf
    ++followers;
  }
  EXPECT_EQ(followers, 2) << o.tail();
  std::printf("[free_pacing] achieved rtf %.3f (requested 4)\n", o.at("rtf"));
  // Both ends of the measure are c's callbacks on a loaded 2-core machine: 10 %.
  EXPECT_NEAR(o.at("rtf"), 4.0, 0.4) << o.tail();
  EXPECT_EQ(o.at("backwards"), 0.0);
}

// Launches clock_test.xml on `domain` with `args`, kills `instance` (SIGKILL) once c has seen
// 4 s of sim time, and waits for the end of the run (*out).
void kill_when_c_reaches_4_s(const std::string& instance, int domain, std::vector<std::string> args,
                             const std::string& tag, Outcome* out) {
  pliant::testing::TopicProbe<pliant::common::VectorStamped> c_in(domain, "clock_test/b_to_c", "reliable");
  args.insert(args.begin(), "domain:=" + std::to_string(domain));
  const auto l = pliant::testing::start_deployment(kDeployment, args, 90.0, tag);
  const auto mid = c_in.wait_for(
      [](const pliant::common::VectorStamped& s, const SampleInfo&) { return s.header().stamp_ns() >= 4'000'000'000; },
      40.0);
  ASSERT_TRUE(mid.has_value()) << read_text_file(l.log_path);
  const std::optional<pid_t> pid = started_pid(read_text_file(l.log_path), instance, 0);
  ASSERT_TRUE(pid.has_value()) << read_text_file(l.log_path);
  ASSERT_EQ(::kill(*pid, SIGKILL), 0) << instance << "'s pid " << *pid;
  *out = pliant::testing::wait_deployment(l, 90.0);
}

// The master is killed (SIGKILL) once c has seen 4 s of sim time; the launcher respawns it.
// The followers hold the deployment's time; the new master resumes there (a master that
// restarted at t = 0 would make every stamp after it go back, and in lockstep freeze b and c
// at their time). The run completes: c's 2000 inputs (40 s sim) arrive.
void kill_master_mid_run(const std::string& mode, int domain, double max_gap_s) {
  Outcome o;
  kill_when_c_reaches_4_s("a", domain, {"mode:=" + mode, "rtf:=10", "expect:=2000"}, "master_kill_" + mode, &o);
  if (::testing::Test::HasFatalFailure()) return;
  std::printf("[master_kill %s] exit %d, %.1f s wall; max gap %.3f s sim, %g stamps back\n", mode.c_str(), o.exit_code,
              o.wall_s, o.at("max_gap_s"), o.at("backwards"));
  ASSERT_TRUE(o.have_result && o.success) << o.tail();
  EXPECT_TRUE(started_pid(o.log, "a", 1).has_value()) << "a was not respawned:\n" << o.tail();
  EXPECT_EQ(o.at("backwards"), 0.0) << o.tail();
  EXPECT_LE(o.at("max_gap_s"), max_gap_s) << o.tail();
  EXPECT_NE(o.log.find("sim time resumes at"), std::string::npos) << o.tail();
  if (mode == "lockstep") {
    // The respawned master's start gate opens on the followers' latched replies (both
    // incarnations log it), never on its 5 s bound.
    std::size_t gates = 0;
    for (std::size_t at = o.log.find("every participant joined (b, c)"); at != std::string::npos;
         at = o.log.find("every participant joined (b, c)", at + 1))
      ++gates;
    EXPECT_EQ(gates, 2u) << o.tail();
    EXPECT_EQ(o.log.find("did not join within"), std::string::npos) << o.tail();
  }
}

TEST(ClockLockstep, KilledMasterResumesFromTheFollowersTime) {
  // Lockstep: nobody moves while the master is down, so a's next sample follows its last one
  // by one period (20 ms); 0.1 s leaves room for the grant that was under way.
  kill_master_mid_run("lockstep", 6, 0.1);
}

TEST(ClockFree, KilledMasterResumesFromTheFollowersTime) {
  // Free: the followers' clocks run on the old reference while a is down (0.2 s respawn delay
  // plus start-up, ~1-3 s wall at rtf 10): the gap in a's stamps is that downtime in sim
  // time, bounded here by 6 s wall of downtime.
  kill_master_mid_run("free", 7, 60.0);
}

// A follower (b, the relay) is killed (SIGKILL) once c has seen 4 s of sim time and respawned
// after 6 s: the master waits for its answer up to runtime::lockstep::kTimeoutNs (5 s), then goes
// on without it, so the new b joins a run under way. Its clock stands at 0 until its first grant,
// while a's samples (stamped with the run's time) already reach it: it takes 1 s wall to
// configure (clock_test_bc.xml), so its input has matched a's writer before it is active. Each
// input it handles, it relays stamped with its own clock, so an input handled before its first
// grant would reach c stamped 0 s: a stamp that goes back. The run completes (c's 2000 inputs) with no stamp back.
TEST(ClockLockstep, KilledFollowerRejoinsAtTheRunsTime) {
  Outcome o;
  kill_when_c_reaches_4_s("b", 9, {"rtf:=10", "expect:=2000", "b_respawn:=true", "b_respawn_delay:=6"}, "follower_kill",
                          &o);
  if (HasFatalFailure()) return;
  std::printf("[follower_kill] exit %d, %.1f s wall; %g stamps back, max gap %.3f s sim\n", o.exit_code, o.wall_s,
              o.at("backwards"), o.at("max_gap_s"));
  ASSERT_TRUE(o.have_result && o.success) << o.tail();
  EXPECT_TRUE(started_pid(o.log, "b", 1).has_value()) << "b was not respawned:\n" << o.tail();
  EXPECT_EQ(o.at("backwards"), 0.0) << o.tail();
}

TEST(ClockTicks, LegacyProtocolStillRuns) {
  // Kept for benchmarks only; it must still carry a run.
  const Outcome o = pliant::testing::run_deployment(
      kDeployment, {"domain:=8", "mode:=ticks", "rtf:=10", "expect:=100"}, "ticks", 60.0);
  ASSERT_TRUE(o.have_result && o.success) << o.tail();
  EXPECT_EQ(o.at("backwards"), 0.0);
}

}  // namespace
