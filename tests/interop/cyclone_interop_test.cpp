// Another vendor on a running deployment: an Eclipse Cyclone DDS program (cyclone_peer.c,
// types from Cyclone's idlc, Debian's libddsc) discovers `pliant launch
// tests/interop/cyclone_interop.xml`, decodes a small struct (pliant/clock), a sequence-bearing
// one (interop/chatter), the keyed latched status and the latched task result, and its own
// samples reach a pliant component (the listener's result counts them).
//
// Cyclone talks UDP only (pliant participants: shared memory + UDP). Its configuration here
// (CYCLONEDDS_URI) keeps discovery on this host: no multicast, unicast discovery to 127.0.0.1,
// the pliant participants' ports found by participant index. Fast DDS announces its
// non-loopback addresses only, and Cyclone drops unicast addresses its interface cannot reach,
// so Cyclone keeps its default interface (on a host with no network that is the loopback).
// Domain 180 (tests/interop owns 180-189).

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "tests/support/deployment_run.hpp"
#include "tools/pliant/launch/deployment_process.hpp"

namespace {

namespace fs = std::filesystem;

constexpr int kDomain = 180;
constexpr int kToPliant = 10;

std::string read_file(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// The lines of text containing any of the words (for failure messages).
std::string lines_with(const std::string& text, const std::vector<std::string>& words) {
  std::istringstream in(text);
  std::string out;
  for (std::string line; std::getline(in, line);) {
    for (const auto& w : words) {
      if (line.find(w) != std::string::npos) {
        out += line.substr(0, 300) + "\n";
        break;
      }
    }
  }
  return out;
}

class CycloneInterop : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/pliant_cyclone_interop_XXXXXX";
    ASSERT_NE(::mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
    trace_ = dir_ / "cyclonedds.log";
    std::ofstream(dir_ / "cyclonedds.xml")
        << "<CycloneDDS><Domain id=\"any\">\n"
           "  <General><AllowMulticast>false</AllowMulticast></General>\n"
           "  <Discovery>\n"
           "    <Peers><Peer address=\"127.0.0.1\"/></Peers>\n"
           // Unicast discovery reaches participant indices 0..N on the peer: the launcher and
           // the components take the lowest free ones, a crashed earlier run may hold some.
           "    <ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>40</MaxAutoParticipantIndex>\n"
           // Without multicast a participant that starts after this one is found only when
           // Cyclone next sends its SPDP to the peers (default every 30 s).
           "    <SPDPInterval>500ms</SPDPInterval>\n"
           "  </Discovery>\n"
           "  <Tracing><Verbosity>warning</Verbosity><Category>discovery</Category>\n"
           "    <OutputFile>" << trace_.string() << "</OutputFile></Tracing>\n"
           "</Domain></CycloneDDS>\n";
    // Inherited by the Cyclone program only: Fast DDS does not read it.
    ::setenv("CYCLONEDDS_URI", ("file://" + (dir_ / "cyclonedds.xml").string()).c_str(), 1);
  }
  void TearDown() override {
    ::unsetenv("CYCLONEDDS_URI");
    if (!HasFailure()) {
      std::error_code ec;
      fs::remove_all(dir_, ec);
    } else {
      std::fprintf(stderr, "kept %s for diagnosis\n", dir_.c_str());
    }
  }

  fs::path dir_;
  fs::path trace_;
};

TEST_F(CycloneInterop, ACycloneProgramReadsAndWritesARunningDeployment) {
  const std::string name = "cyclone_interop_" + std::to_string(::getpid());
  std::vector<std::string> launch = pliant::testing::launcher_command();
  launch.push_back(pliant::testing::source_dir() + "/tests/interop/cyclone_interop.xml");
  launch.push_back("domain:=" + std::to_string(kDomain));
  launch.push_back("name:=" + name);
  launch.push_back("expect:=" + std::to_string(kToPliant));
  launch.insert(launch.end(), {"--duration", "90"});
  pliant::launch::DeploymentProcess deployment(launch, (dir_ / "launch.log").string());

  pliant::launch::DeploymentProcess peer({PLIANT_CYCLONE_PEER, "--domain", std::to_string(kDomain), "--deployment",
                                          name, "--to-pliant", std::to_string(kToPliant), "--samples", "10",
                                          "--real-time-factor", "1", "--timeout", "60"},
                                         (dir_ / "cyclone_peer.log").string());
  const int peer_exit = peer.wait(75.0);
  const std::string peer_log = peer.log();
  const std::string trace = read_file(trace_);
  EXPECT_EQ(peer_exit, 0) << peer_log << "\nCyclone warnings:\n"
                          << lines_with(trace, {"invalid", "Invalid", "no unicast address"}) << "\nlauncher:\n"
                          << deployment.log();
  // Each kind of sample was decoded and checked, field by field, by the Cyclone program.
  for (const char* check : {"ok: interop/chatter (pliant::common::VectorStamped): 10 consecutive samples",
                            "ok: pliant/clock (pliant::system::Clock)",
                            "ok: pliant/status (pliant::system::ComponentStatus): talker (test_talker",
                            "ok: pliant/status (pliant::system::ComponentStatus): listener (test_listener",
                            "ok: interop/from_cyclone: wrote 10 samples",
                            "ok: pliant/task_result (pliant::system::TaskResult): listener success, received=10 gaps=0"}) {
    EXPECT_NE(peer_log.find(check), std::string::npos) << "missing '" << check << "' in:\n" << peer_log;
  }
  // No pliant endpoint was dropped for an unparsable parameter (Fast DDS 2.9's TypeInformation).
  EXPECT_EQ(lines_with(trace, {"invalid parameter list", "Invalid PublicationBuiltinTopicData",
                               "Invalid SubscriptionBuiltinTopicData"}),
            "");

  // The listener's result is the launcher's too: Cyclone's samples reached a pliant component.
  const int launch_exit = deployment.wait(30.0);
  const auto result = deployment.result();
  EXPECT_EQ(launch_exit, 0) << deployment.log();
  ASSERT_TRUE(result.found) << deployment.log();
  EXPECT_TRUE(result.success) << result.line;
  EXPECT_EQ(result.figures.count("received") ? result.figures.at("received") : -1.0, kToPliant) << result.line;
  EXPECT_EQ(result.figures.count("gaps") ? result.figures.at("gaps") : -1.0, 0.0) << result.line;
}

}  // namespace
