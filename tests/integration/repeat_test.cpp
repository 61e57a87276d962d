// A deployment with <repeat> (deployments/README.md, "<repeat>") launched for real: every
// expanded instance runs as its own process, becomes active, and writes the topic its index
// names, and only that one. Domain 22 (tests/README.md, "DDS domains").
#include <gtest/gtest.h>
#include <stdlib.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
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

constexpr int kDomain = 22;

// Talker i writes rep/arm<i>/out; listener i reads it inside group arm<i>, from the default
// topic of its port resolved in the group, so both the remap and the group prefix carry the
// index.
constexpr const char* kDeployment = R"~(<deployment name="repeat_it" domain="$(arg domain)">
  <arg name="domain" default="22"/>
  <arg name="arms" default="2"/>
  <repeat count="$(arg arms)" index="i">
    <component name="talker_$(index i)" type="test_talker">
      <param name="rate" value="20"/>
      <port name="out" topic="/rep/arm$(index i)/out"/>
    </component>
    <group ns="rep/arm$(index i)">
      <component name="listener" type="test_listener" after="/talker_$(index i)">
        <param name="expect" value="1000000"/>
        <param name="timeout" value="100000"/>
        <port name="in" topic="out"/>
      </component>
    </group>
  </repeat>
</deployment>
)~";

std::string write_deployment() {
  std::string dir = (fs::temp_directory_path() / "pliant_repeat_XXXXXX").string();
  if (!::mkdtemp(dir.data())) throw std::runtime_error("mkdtemp failed");
  const std::string path = dir + "/repeat.xml";
  std::ofstream(path) << kDeployment;
  return path;
}

TEST(RepeatLaunch, EveryInstanceIsActiveAndWritesItsOwnTopic) {
  constexpr int kArms = 4;
  const std::string file = write_deployment();
  // Created before the launch: the status topic is latched, but the probe must not miss
  // the ACTIVE samples of a fast start either.
  pliant::testing::TopicProbe<ComponentStatus> status(kDomain, pliant::runtime::topics::kStatus, "latched");

  std::vector<std::string> argv = pliant::testing::launcher_command();
  argv.insert(argv.end(), {file, "arms:=" + std::to_string(kArms), "domain:=" + std::to_string(kDomain), "--duration",
                           "90"});
  const std::string log = "/tmp/pliant_test_repeat_" + std::to_string(::getpid()) + ".log";
  pliant::launch::DeploymentProcess launch(argv, log);

  std::set<std::string> expected;
  for (int i = 0; i < kArms; ++i) {
    expected.insert("talker_" + std::to_string(i));
    expected.insert("rep/arm" + std::to_string(i) + "/listener");
  }
  // The newest status of each instance of this deployment, and its writer's participant.
  std::map<std::string, ComponentStatus> latest;
  std::map<std::string, GuidPrefix_t> participant;
  auto all_active = [&] {
    if (latest.size() != expected.size()) return false;
    for (const auto& [name, s] : latest) {
      if (s.state() != LifecycleState::ACTIVE) return false;
    }
    return true;
  };
  const auto got = status.wait_for(
      [&](const ComponentStatus& s, const eprosima::fastdds::dds::SampleInfo& info) {
        if (s.deployment() != "repeat_it") return false;
        EXPECT_TRUE(expected.count(s.name())) << "unexpected instance '" << s.name() << "'";
        latest[s.name()] = s;
        participant[s.name()] = info.sample_identity.writer_guid().guidPrefix;
        return all_active();
      },
      60.0);
  ASSERT_TRUE(got) << "not every instance became active; launcher log:\n" << launch.log();
  for (const auto& [name, s] : latest) {
    EXPECT_TRUE(s.unmatched_inputs().empty()) << name << " has unmatched inputs";
  }
  std::set<GuidPrefix_t> processes;
  for (const auto& [name, p] : participant) processes.insert(p);
  EXPECT_EQ(processes.size(), expected.size()) << "every instance is its own process (participant)";
  // The launcher's own verdict (its interface line) follows the statuses it reads.
  const std::string all_line = "all " + std::to_string(2 * kArms) + " components active";
  const auto line_deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (launch.log().find(all_line) == std::string::npos && std::chrono::steady_clock::now() < line_deadline &&
         !launch.poll()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_NE(launch.log().find(all_line), std::string::npos) << launch.log();

  // Each arm's topic carries samples of its own talker and of no other.
  for (int i = 0; i < kArms; ++i) {
    const std::string topic = "rep/arm" + std::to_string(i) + "/out";
    const std::string talker = "talker_" + std::to_string(i);
    pliant::testing::TopicProbe<pliant::common::VectorStamped> probe(kDomain, topic);
    std::set<GuidPrefix_t> writers;
    int samples = 0;
    const auto s = probe.wait_for(
        [&](const pliant::common::VectorStamped&, const eprosima::fastdds::dds::SampleInfo& info) {
          writers.insert(info.sample_identity.writer_guid().guidPrefix);
          return ++samples >= 5;
        },
        20.0);
    ASSERT_TRUE(s) << topic << ": " << samples << " samples in 20 s";
    EXPECT_EQ(writers, std::set<GuidPrefix_t>{participant.at(talker)}) << topic << " must be written by " << talker
                                                                         << " alone";
  }

  EXPECT_EQ(launch.stop(), 130) << launch.log();  // SIGINT: the launcher's own ladder
  std::error_code ec;
  fs::remove_all(fs::path(file).parent_path(), ec);
  if (!::testing::Test::HasFailure()) std::remove(log.c_str());
}

}  // namespace
