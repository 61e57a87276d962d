// Replay regression (issue 18), the pattern for a replay-based integration test (README,
// "Recording and replay"): record a needle insertion on the lockstep sim clock, replay its
// tracker and encoder topics into a fresh needle_ekf driven by `pliant play --clock lockstep`,
// and compare the fresh filter's estimates with the recorded ones, sample by sample.
//
// Why lockstep: needle_ekf is event-driven on the stamps of its inputs (it predicts to each
// measurement's stamp), but not only: which unit readbacks it holds when a measurement
// arrives (interpolated or extrapolated odometry), the unit readback's age and its 10 Hz
// prediction-only tick depend on the order of the two input streams and on the clock at
// which each sample reaches it. On the lockstep clock each sample reaches it inside the
// grant it was written in, at that grant's time and in port order; `play --clock lockstep`
// reproduces exactly that, so the estimates must be bit-identical.
//
// Domains 58 (the recorded insertion) and 59 (the replay).
// One transport (PLIANT_TRANSPORT=shm): lockstep order holds per transport (clock.hpp).
// Environment (set by ctest): PLIANT_SOURCE_DIR, PLIANT_BUILD_DIR.
#include <gtest/gtest.h>

#include "tests/support/child_process.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "pliant/idl/estimation_traits.hpp"
#include "pliant/idl/sensing_traits.hpp"
#include "pliant/idl/actuation_traits.hpp"
#include "pliant/idl/system_traits.hpp"
#include "tests/support/deployment_run.hpp"
#include "tools/pliant/bag/mcap_reader.hpp"

extern char** environ;

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using Steady = std::chrono::steady_clock;
using pliant::testing::run_deployment;
using pliant::testing::source_dir;

constexpr int kRecordDomain = 58, kReplayDomain = 59;

fs::path scratch() {
  static const fs::path dir = [] {
    fs::path d = fs::temp_directory_path() / ("pliant_replay_test_" + std::to_string(::getpid()));
    fs::create_directories(d);
    return d;
  }();
  return dir;
}

// After the suite: the shared-memory files of the processes it started itself (the launcher
// cleans up after its own runs); the scratch files stay when something failed.
class SuiteEnvironment : public ::testing::Environment {
 public:
  void TearDown() override {
    if (std::system("fastdds shm clean > /dev/null 2>&1") != 0) std::fprintf(stderr, "note: 'fastdds shm clean' failed\n");
    if (::testing::UnitTest::GetInstance()->Passed()) fs::remove_all(scratch());
  }
};
const auto* const g_env = ::testing::AddGlobalTestEnvironment(new SuiteEnvironment);

std::string build_dir() {
  const char* b = std::getenv("PLIANT_BUILD_DIR");
  return b ? b : "build";
}
std::string bin(const std::string& name) { return build_dir() + "/bin/" + name; }

/// A child process with stdout and stderr in the scratch directory (tests/support/child_process.hpp).
class Child : public pliant::testing::ChildProcess {
 public:
  Child(const std::string& name, std::vector<std::string> args) : ChildProcess(scratch(), name, std::move(args)) {}
};

struct Sample {
  std::vector<std::uint8_t> bytes;
  std::uint64_t log = 0;
};

/// Every message of `topic` in the file, in log order.
std::vector<Sample> messages(const std::string& file, const std::string& topic) {
  std::vector<Sample> out;
  pliant::bag::McapReader reader(file);
  pliant::bag::ReadOptions ro;
  ro.channel_filter = [&](const pliant::bag::Channel& c) { return c.topic == topic; };
  reader.read_messages(
      [&](const pliant::bag::Channel&, const pliant::bag::MessageView& m) {
        out.push_back({std::vector<std::uint8_t>(m.data, m.data + m.size), m.log_time});
      },
      ro);
  return out;
}

template <class T>
T decode(const Sample& s) {
  typename pliant::idl::TypeTraits<T>::PubSubType codec;
  eprosima::fastrtps::rtps::SerializedPayload_t p(static_cast<std::uint32_t>(s.bytes.size()));
  std::copy(s.bytes.begin(), s.bytes.end(), p.data);
  p.length = static_cast<std::uint32_t>(s.bytes.size());
  T v;
  if (!codec.deserialize(&p, &v)) throw std::runtime_error("undecodable sample");
  return v;
}

// The chain's needle_ekf parameters (deployments/include/needle_insertion_chain.xml with the
// args below and the deployment's defaults).
const std::vector<std::pair<std::string, std::string>> kEkfParams{
    {"curvature", "8.264462809917354"},
    {"curvature_file", ""},
    {"noise_profile", "spec"},
    {"process_noise", "1e-10 1e-10 1e-10 1e-6 1e-6 3e-6"},
    {"coil_offset", "0.005"},
    {"curvature_state", "false"},
};

TEST(ReplayRegression, NeedleEkfFedTheRecordedTrackerAndEncoderGivesTheRecordedEstimates) {
  ::setenv("PLIANT_TRANSPORT", "shm", 1);
  const auto t0 = Steady::now();
  // The chain's tracker registration as the registration procedure measured it
  // (needle_registration.xml, seed 1), kept as test data: re-measuring it would cost 15 s of
  // this test, and the replay does not depend on its accuracy.
  const std::string registration = source_dir() + "/tests/data/needle_registration_record.txt";

  // 1. The recorded run: the whole chain on the lockstep clock, recorded from the first sample.
  const std::string recorded = (scratch() / "insertion.mcap").string();
  const auto run = run_deployment("needle_insertion.xml",
                                  {"domain:=" + std::to_string(kRecordDomain), "rtf:=20", "speed:=0.004",
                                   "curvature_file:=", "registration_file:=" + registration, "max_duration:=3",
                                   "--clock-mode", "lockstep", "--record", recorded},
                                  "replay_insertion", 60.0);
  ASSERT_TRUE(run.have_result) << run.tail();
  const double recording_s = std::chrono::duration<double>(Steady::now() - t0).count();
  const auto all_estimates = messages(recorded, "needle/state");
  const auto tracker = messages(recorded, "tracker/measurement");
  const auto unit = messages(recorded, "needle/unit_state");
  // The recorded filter followed the clock up to its last reply (the clock master may run on
  // while the deployment shuts down), the first round of that grant at least (its timers; the
  // samples of an instant are delivered in the next round): the estimates are compared before it.
  std::int64_t followed_ns = -1;
  for (const auto& d : messages(recorded, "pliant/clock_done")) {
    const auto done = decode<pliant::system::ClockDone>(d);
    if (done.name() == "ekf" && done.active()) followed_ns = std::max(followed_ns, done.ns());
  }
  ASSERT_GT(followed_ns, 2'000'000'000) << "the recorded needle_ekf's lockstep replies";
  auto followed = [&](const std::vector<Sample>& v) {
    std::vector<Sample> out;
    for (const auto& x : v)
      if (decode<pliant::estimation::NeedleState>(x).header().stamp_ns() < followed_ns) out.push_back(x);
    return out;
  };
  const auto estimates = followed(all_estimates);
  ASSERT_GT(estimates.size(), 80u);
  ASSERT_GT(tracker.size(), 80u);   // 40 Hz for the 3 s the scorer allows (max_duration)
  ASSERT_GT(unit.size(), 200u);     // 100 Hz
  // --record gates sim time on the recorder's readers: every writer is recorded from its first sample.
  EXPECT_EQ(decode<pliant::sensing::TrackerMeasurement>(tracker.front()).header().seq(), 0u);
  EXPECT_EQ(decode<pliant::actuation::InsertionUnitState>(unit.front()).header().seq(), 0u);
  EXPECT_EQ(decode<pliant::estimation::NeedleState>(all_estimates.front()).header().seq(), 0u);

  // 2. The component under test alone, on a fresh domain, a lockstep follower of the player.
  const std::string replayed = (scratch() / "replayed.mcap").string();
  Child rec("replay_recorder", {bin("pliant"), "record", "needle/state", "-o", replayed, "--domain",
                                std::to_string(kReplayDomain), "--quiet"});
  std::vector<std::string> ekf_args{bin("needle_ekf"), "--name", "ekf", "--domain", std::to_string(kReplayDomain),
                                    "--clock", "sim", "--clock-mode", "lockstep", "--autostart", "--qos-file",
                                    source_dir() + "/deployments/profiles/pliant_qos.xml", "--qos",
                                    "measurement=sensor", "--qos", "unit_state=reliable", "--qos", "state=sensor"};
  for (const auto& [k, v] : kEkfParams) ekf_args.insert(ekf_args.end(), {"--param", k + "=" + v});
  Child ekf("replay_ekf", ekf_args);
  const auto replay_t0 = Steady::now();
  Child play("replay_play", {bin("pliant"), "play", recorded, "--clock", "lockstep", "--topics",
                             "tracker/measurement,needle/unit_state", "--rate", "1000", "--domain",
                             std::to_string(kReplayDomain), "--wait", "1", "--quiet"});
  ASSERT_EQ(play.wait(60s), 0) << play.err() << play.out();
  const double replay_s = std::chrono::duration<double>(Steady::now() - replay_t0).count();
  rec.signal(SIGINT);
  ASSERT_EQ(rec.wait(10s), 0) << rec.err();
  ekf.signal(SIGINT);
  EXPECT_EQ(ekf.wait(10s), 0) << ekf.err();
  std::printf("play: %s", play.out().c_str());
  EXPECT_NE(play.out().find(" 0 messages late"), std::string::npos) << play.out();

  // 3. Sample by sample: the same count, the same bytes (stamp, state, covariance, counters).
  const auto all_again = messages(replayed, "needle/state");
  const auto again = followed(all_again);
  EXPECT_EQ(again.size(), estimates.size());
  const std::size_t n = std::min(again.size(), estimates.size());
  std::size_t identical = 0, first_diff = n;
  double max_q = 0, max_p = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const auto a = decode<pliant::estimation::NeedleState>(estimates[i]);
    const auto b = decode<pliant::estimation::NeedleState>(again[i]);
    if (a.header().stamp_ns() != b.header().stamp_ns() && first_diff == n) first_diff = i;
    for (int k = 0; k < 6; ++k) max_q = std::max(max_q, std::abs(a.q()[k] - b.q()[k]));
    for (int k = 0; k < 36; ++k) max_p = std::max(max_p, std::abs(a.covariance()[k] - b.covariance()[k]));
    if (estimates[i].bytes == again[i].bytes) ++identical;
    else if (first_diff == n) first_diff = i;
  }
  auto show = [&](const char* what, const Sample& x) {
    const auto v = decode<pliant::estimation::NeedleState>(x);
    std::printf("  %s seq %llu stamp %.4f s updates %u rejected %u nis %.6g depth %.6g q %.9g %.9g %.9g %.9g %.9g %.9g\n",
                what, static_cast<unsigned long long>(v.header().seq()), v.header().stamp_ns() * 1e-9, v.updates(),
                v.rejected(), v.nis(), v.insertion_depth(), v.q()[0], v.q()[1], v.q()[2], v.q()[3], v.q()[4], v.q()[5]);
  };
  for (std::size_t i = first_diff > 0 ? first_diff - 1 : 0; i < std::min(n, first_diff + 3); ++i) {
    show("recorded", estimates[i]);
    show("replayed", again[i]);
  }
  if (!estimates.empty() && !again.empty()) {
    show("last recorded", estimates.back());
    show("last replayed", again.back());
  }
  std::printf("replay regression: before sim %.3f s (the recorded filter's last reply; %zu and %zu in all), "
              "%zu recorded estimates, %zu replayed, %zu bit-identical (first difference at %zu), "
              "max |dq| %.3g, max |dP| %.3g; wall: recorded run %.1f s, replay %.1f s\n",
              followed_ns * 1e-9, all_estimates.size(), all_again.size(), estimates.size(), again.size(), identical, first_diff, max_q, max_p, recording_s,
              replay_s);
  EXPECT_EQ(identical, estimates.size()) << "first difference at estimate " << first_diff;
  EXPECT_LE(max_q, 1e-9);
  EXPECT_LE(max_p, 1e-9);
}

}  // namespace
