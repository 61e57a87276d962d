// Component containers launched for real (deployments/README.md, "<container>"): several
// components in one pliant_container process on one participant, the same component code as
// their executables. Domains 36-37 (tests/README.md, "DDS domains").
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <stdlib.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "pliant/runtime/lifecycle.hpp"
#include "pliant/runtime/system_topics.hpp"
#include "tests/support/deployment_run.hpp"
#include "tests/support/topic_probe.hpp"

namespace {

namespace fs = std::filesystem;
using eprosima::fastrtps::rtps::GuidPrefix_t;
using pliant::system::ComponentStatus;
using pliant::system::LifecycleState;

std::string write_file(const std::string& name, const std::string& text) {
  std::string dir = (fs::temp_directory_path() / "pliant_container_XXXXXX").string();
  if (!::mkdtemp(dir.data())) throw std::runtime_error("mkdtemp failed");
  const std::string path = dir + "/" + name;
  std::ofstream(path) << text;
  return path;
}

std::string run_command(const std::string& cmd) {
  std::string out;
  std::unique_ptr<FILE, int (*)(FILE*)> p(::popen(cmd.c_str(), "r"), ::pclose);
  if (!p) return out;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p.get())) out += buf;
  return out;
}

// The pinger (its own process) sends to relay_a in the container, which hands each sample
// to relay_b in the same container, which answers the pinger: one task result proves
// delivery into, inside and out of the container. A talker and a listener inside and a
// talker and a listener outside cross the container's edge in both directions too. relay_b
// starts after relay_a, a fellow member: ordered inside the container, it must not hold the
// container's start (it waited for itself until the ready timeout).
constexpr const char* kFlow = R"~(<deployment name="container_flow" domain="$(arg domain)">
  <arg name="domain" default="36"/>
  <container name="box">
    <component name="relay_a" type="test_relay">
      <port name="in" topic="c/ping"/>
      <port name="out" topic="c/mid"/>
    </component>
    <component name="relay_b" type="test_relay" after="relay_a">
      <port name="in" topic="c/mid"/>
      <port name="out" topic="c/pong"/>
    </component>
    <component name="talker_in" type="test_talker">
      <param name="rate" value="50"/>
      <port name="out" topic="c/in2out"/>
    </component>
    <component name="listener_in" type="test_listener">
      <param name="expect" value="1000000"/>
      <param name="timeout" value="1000"/>
      <port name="in" topic="c/out2in"/>
    </component>
  </container>
  <component name="talker_out" type="test_talker">
    <param name="rate" value="50"/>
    <port name="out" topic="c/out2in"/>
  </component>
  <component name="listener_joined" type="test_listener" process="box">
    <param name="expect" value="1000000"/>
    <param name="timeout" value="1000"/>
    <port name="in" topic="c/in2out"/>
  </component>
  <component name="listener_far" type="test_listener">
    <param name="expect" value="1000000"/>
    <param name="timeout" value="1000"/>
    <port name="in" topic="c/in2out"/>
  </component>
  <component name="pinger" type="test_pinger" after="relay_a relay_b">
    <param name="count" value="30000"/>
    <param name="warmup" value="50"/>
    <port name="out" topic="c/ping"/>
    <port name="in" topic="c/pong"/>
  </component>
</deployment>
)~";

TEST(ContainerLaunch, OneProcessOneParticipantSamplesFlowInsideAndAcross) {
  constexpr int kDomain = 36;
  const std::string file = write_file("flow.xml", kFlow);
  pliant::testing::TopicProbe<ComponentStatus> status(kDomain, pliant::runtime::topics::kStatus, "latched");
  std::vector<std::string> argv = pliant::testing::launcher_command();
  argv.insert(argv.end(), {file, "domain:=" + std::to_string(kDomain), "--duration", "25"});
  const std::string log = "/tmp/pliant_test_container_flow_" + std::to_string(::getpid()) + ".log";
  pliant::launch::DeploymentProcess launch(argv, log);

  const std::set<std::string> boxed = {"relay_a", "relay_b", "talker_in", "listener_in", "listener_joined"};
  const std::set<std::string> own = {"talker_out", "listener_far", "pinger"};
  // Each component's ACTIVE status. Status is latched with depth 1: a component's ACTIVE is
  // replaced by its shutdown status once the pinger's result ends the run, so the run must last
  // longer than the probe takes to discover every status writer. 5000 round trips lasted 0.4 s
  // at a 64 us hop and the probe missed some in 1 of 8 runs; 30000 last 2-4 s.
  std::map<std::string, ComponentStatus> latest;
  std::map<std::string, GuidPrefix_t> participant;
  const auto got = status.wait_for(
      [&](const ComponentStatus& s, const eprosima::fastdds::dds::SampleInfo& info) {
        if (s.deployment() != "container_flow" || s.state() != LifecycleState::ACTIVE) return false;
        latest[s.name()] = s;
        participant[s.name()] = info.sample_identity.writer_guid().guidPrefix;
        return latest.size() == boxed.size() + own.size();
      },
      20.0);
  ASSERT_TRUE(got) << "not every component became active; launcher log:\n" << launch.log();
  // Status per component, as for processes; the container's share one pid and participant.
  std::set<GuidPrefix_t> box_participants, own_participants;
  std::set<int> box_pids;
  for (const auto& n : boxed) {
    box_participants.insert(participant.at(n));
    box_pids.insert(latest.at(n).pid());
  }
  for (const auto& n : own) own_participants.insert(participant.at(n));
  EXPECT_EQ(box_participants.size(), 1u) << "the container's components share one participant";
  EXPECT_EQ(box_pids.size(), 1u) << "the container's components share one process";
  EXPECT_EQ(own_participants.size(), own.size()) << "the others are processes of their own";
  EXPECT_EQ(own_participants.count(*box_participants.begin()), 0u);
  for (const auto& [n, st] : latest) EXPECT_TRUE(st.unmatched_inputs().empty()) << n;

  // The pinger's round trips go in, through both relays and out: its result ends the run.
  const int code = launch.wait(30.0);
  const std::string text = launch.log();
  EXPECT_EQ(code, 0) << text;
  const auto result = launch.result();
  ASSERT_TRUE(result.found) << text;
  EXPECT_TRUE(result.success) << text;
  EXPECT_NE(text.find("task result from pinger: success"), std::string::npos) << text;
  EXPECT_NE(text.find("started container box (pid "), std::string::npos) << text;
  EXPECT_NE(text.find("started listener_joined (pid "), std::string::npos) << text;
  // Its lines carry the container's prefix and each component's name.
  EXPECT_NE(text.find("| [relay_b] "), std::string::npos) << text;
  std::error_code ec;
  fs::remove_all(fs::path(file).parent_path(), ec);
  if (!::testing::Test::HasFailure()) std::remove(log.c_str());
}

// A killed container is restarted as a whole (its respawn policy), its components are
// driven to active again, and the run completes: the listener outside counts samples the
// container's talker writes before and after the restart.
constexpr const char* kRespawn = R"~(<deployment name="container_respawn" domain="$(arg domain)">
  <arg name="domain" default="37"/>
  <container name="box" respawn="true" respawn_delay="0.2" max_retries="2">
    <component name="talker" type="test_talker">
      <param name="rate" value="40"/>
      <port name="out" topic="r/chat"/>
    </component>
    <component name="listener_in" type="test_listener">
      <param name="expect" value="1000000"/>
      <param name="timeout" value="1000"/>
      <port name="in" topic="r/chat"/>
    </component>
  </container>
  <component name="listener_out" type="test_listener">
    <param name="expect" value="240"/>
    <param name="timeout" value="60"/>
    <port name="in" topic="r/chat"/>
  </component>
</deployment>
)~";

TEST(ContainerLaunch, AKilledContainerRespawnsAsAWholeAndTheRunCompletes) {
  constexpr int kDomain = 37;
  const std::string file = write_file("respawn.xml", kRespawn);
  std::vector<std::string> argv = pliant::testing::launcher_command();
  argv.insert(argv.end(), {file, "domain:=" + std::to_string(kDomain), "--duration", "25"});
  const std::string log = "/tmp/pliant_test_container_respawn_" + std::to_string(::getpid()) + ".log";
  pliant::launch::DeploymentProcess launch(argv, log);

  auto wait_line = [&](const std::string& needle, double seconds) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < deadline && !launch.poll()) {
      if (launch.log().find(needle) != std::string::npos) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return launch.log().find(needle) != std::string::npos;
  };
  ASSERT_TRUE(wait_line("all 3 components active", 15.0)) << launch.log();
  const auto pid = pliant::testing::started_pid(launch.log(), "talker", 0);
  ASSERT_TRUE(pid) << launch.log();
  EXPECT_EQ(pid, pliant::testing::started_pid(launch.log(), "listener_in", 0));

  // `pliant ps` lists each component of the container like a process of its own.
  const char* build = std::getenv("PLIANT_BUILD_DIR");
  const std::string ps = run_command(fmt::format("{}/bin/pliant ps --domain {} --json --wait 1 2>/dev/null",
                                                 build ? build : "build", kDomain));
  const auto rows = nlohmann::json::parse(ps, nullptr, false);
  ASSERT_TRUE(rows.is_array()) << ps;
  std::map<std::string, std::pair<std::string, long>> listed;  // name -> state, pid
  for (const auto& r : rows) {
    if (r.value("deployment", "") == "container_respawn")
      listed[r.value("name", "")] = {r.value("state", ""), r.value("pid", -1L)};
  }
  EXPECT_EQ(listed["talker"], std::make_pair(std::string("active"), static_cast<long>(*pid))) << ps;
  EXPECT_EQ(listed["listener_in"], std::make_pair(std::string("active"), static_cast<long>(*pid))) << ps;
  EXPECT_EQ(listed["listener_out"].first, "active") << ps;
  EXPECT_NE(listed["listener_out"].second, static_cast<long>(*pid)) << ps;

  // What the container writes reaches another process (this probe), from its participant.
  pliant::testing::TopicProbe<pliant::common::VectorStamped> chat(kDomain, "r/chat");
  std::set<GuidPrefix_t> writers;
  int n = 0;
  ASSERT_TRUE(chat.wait_for(
      [&](const pliant::common::VectorStamped&, const eprosima::fastdds::dds::SampleInfo& info) {
        writers.insert(info.sample_identity.writer_guid().guidPrefix);
        return ++n >= 5;
      },
      10.0));
  EXPECT_EQ(writers.size(), 1u);
  // listener_out needs 6 s of samples: the talker's before the kill and after the restart.
  ASSERT_EQ(::kill(*pid, SIGKILL), 0);

  const int code = launch.wait(30.0);
  const std::string text = launch.log();
  EXPECT_EQ(code, 0) << text;
  EXPECT_NE(text.find("respawn container box (1/2): exited with signal 9"), std::string::npos) << text;
  const auto again = pliant::testing::started_pid(text, "talker", 1);
  ASSERT_TRUE(again) << text;
  EXPECT_NE(*again, *pid);
  EXPECT_EQ(again, pliant::testing::started_pid(text, "listener_in", 1)) << "restarted together";
  EXPECT_NE(text.find("started container box (pid " + std::to_string(*again) + ", respawn 1/2)"), std::string::npos)
      << text;
  const auto result = launch.result();
  ASSERT_TRUE(result.found) << text;
  EXPECT_TRUE(result.success) << text;
  EXPECT_NE(text.find("task result from listener_out: success"), std::string::npos) << text;
  std::error_code ec;
  fs::remove_all(fs::path(file).parent_path(), ec);
  if (!::testing::Test::HasFailure()) std::remove(log.c_str());
}

}  // namespace
