// `pliant launch --discovery-server` end to end (README "Discovery server"): the launcher hosts
// the Fast DDS discovery server, every process it starts is a client. On the sim-clock loop of
// clock_test.xml in lockstep, with b and c in one container (a container is a client too):
//  - every component becomes active and the task completes;
//  - the tools, pointed at the server with ROS_DISCOVERY_SERVER, are super clients: `pliant
//    topic list` lists the loop's topics, `topic echo` decodes a sample, `pliant ps` lists a, b, c;
//  - the same `pliant topic list` with simple discovery sees none of them (the mode's trade);
//  - the clock master, killed mid-run, is respawned, rediscovers through the server and resumes
//    the followers' time (before the tools run, so that they see the respawned one).
// DDS domain 88, server port 11988 (tests/README.md).
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "tests/support/child_process.hpp"
#include "tests/support/deployment_run.hpp"

namespace {

using pliant::testing::ChildProcess;
using pliant::testing::read_text_file;
using pliant::testing::started_pid;

constexpr int kDomain = 88;
const std::string kServer = "127.0.0.1:11988";

std::string pliant_tool() { return std::string(PLIANT_TOOL_PATH); }

bool wait_for_log(const std::string& path, const std::string& text, double seconds) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < until) {
    if (read_text_file(path).find(text) != std::string::npos) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

// A `pliant` tool run to its end: its stdout (stderr appended after a marker).
std::string run_tool(const std::string& name, std::vector<std::string> env, const std::vector<std::string>& args) {
  std::vector<std::string> argv{"/usr/bin/env", "-u", "ROS_DISCOVERY_SERVER"};
  argv.insert(argv.end(), env.begin(), env.end());
  argv.push_back(pliant_tool());
  argv.insert(argv.end(), args.begin(), args.end());
  const auto dir = std::filesystem::temp_directory_path();
  const std::string file = "pliant_discovery_test_" + name + "_" + std::to_string(::getpid());
  std::string text;
  {
    ChildProcess p(dir, file, argv);
    const int rc = p.wait(std::chrono::seconds(20));
    text = p.out() + "\n[exit " + std::to_string(rc) + "] " + p.err();
  }
  std::error_code ec;
  std::filesystem::remove(dir / (file + ".out"), ec);
  std::filesystem::remove(dir / (file + ".err"), ec);
  return text;
}

class SuiteEnvironment : public ::testing::Environment {
 public:
  // The killed master cannot remove its shared-memory files (the launcher frees what it can).
  void TearDown() override {
    if (std::system("fastdds shm clean > /dev/null 2>&1") != 0) std::fprintf(stderr, "note: 'fastdds shm clean' failed\n");
  }
};
const auto* const g_env = ::testing::AddGlobalTestEnvironment(new SuiteEnvironment);

TEST(DiscoveryServerLaunch, LockstepLoopWithAContainerCompletesToolsSeeItSimplePeersDoNotRespawnRejoins) {
  const std::string domain = std::to_string(kDomain);
  const auto l = pliant::testing::start_deployment(
      "../tests/integration/clock_test.xml",
      {"domain:=" + domain, "mode:=lockstep", "rtf:=10", "expect:=4000", "container:=true",
       "--discovery-server=" + kServer},
      90.0, "discovery_server");
  ASSERT_TRUE(wait_for_log(l.log_path, "all 3 components active", 30.0)) << read_text_file(l.log_path);
  EXPECT_NE(read_text_file(l.log_path).find("discovery server " + kServer), std::string::npos);
  // The master first: the tools below then see the respawned one, which found its peers
  // again through the server (its start gate opens on b's and c's latched replies).
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const std::optional<pid_t> master = started_pid(read_text_file(l.log_path), "a", 0);
  ASSERT_TRUE(master.has_value()) << read_text_file(l.log_path);
  ASSERT_EQ(::kill(*master, SIGKILL), 0);
  ASSERT_TRUE(wait_for_log(l.log_path, "sim time resumes at", 30.0)) << read_text_file(l.log_path);

  const std::vector<std::string> server_env{"ROS_DISCOVERY_SERVER=" + kServer};
  const std::string listed = run_tool("list", server_env, {"topic", "list", "--domain", domain});
  EXPECT_NE(listed.find("clock_test/b_to_c"), std::string::npos) << listed;
  EXPECT_NE(listed.find("clock_test/a_to_b"), std::string::npos) << listed;
  const std::string echoed =
      run_tool("echo", server_env, {"topic", "echo", "clock_test/b_to_c", "--once", "--timeout", "10", "--domain", domain});
  EXPECT_NE(echoed.find("\"stamp_ns\""), std::string::npos) << echoed;
  const std::string ps = run_tool("ps", server_env, {"ps", "--domain", domain});
  for (const char* name : {"a", "b", "c"})
    EXPECT_NE(ps.find(std::string("\n") + name + " "), std::string::npos) << "pliant ps lacks " << name << ":\n" << ps;
  // Simple discovery, the same tool and wait: the clients announce themselves to the server
  // only, so nothing of the deployment shows.
  const std::string simple = run_tool("simple", {}, {"topic", "list", "--domain", domain, "--wait", "2"});
  EXPECT_EQ(simple.find("clock_test/"), std::string::npos) << simple;

  const pliant::testing::DeploymentOutcome o = pliant::testing::wait_deployment(l, 90.0);
  std::printf("[discovery_server] exit %d, %.1f s wall; max gap %.3f s sim, %g stamps back\n", o.exit_code, o.wall_s,
              o.at("max_gap_s"), o.at("backwards"));
  ASSERT_TRUE(o.have_result && o.success) << o.tail();
  EXPECT_TRUE(started_pid(o.log, "a", 1).has_value()) << "a was not respawned:\n" << o.tail();
  EXPECT_NE(o.log.find("sim time resumes at"), std::string::npos) << o.tail();
  EXPECT_EQ(o.at("backwards"), 0.0) << o.tail();
  if (!::testing::Test::HasFailure()) std::remove(l.log_path.c_str());
}

}  // namespace
