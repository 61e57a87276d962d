// Blind-FEM bundle, bench and sensor side (issue 15): `pliant launch
// deployments/foam_force_observer.xml` as a process (foam bench with its Net F/T emulator on
// loopback UDP/TCP, force observer, scripted motion, scorer; lockstep sim clock). The observer
// identifies the hand payload during the no-contact swing and then reports the contact wrench
// while the grasped bar is moved; the scorer compares it with the bench's true contact wrench.
// The bench injects the device faults of the bad-input goal: every 997th record as a
// 20-byte datagram, every 1499th record lost, no record for 0.5 s from t = 12 s (grasped).
// DDS domain 94 and Net F/T ports 49252/49251 (this side's range 94-97, tests/README.md).
// 16 s of sim time, 21-24 s wall on a loaded 2-core machine.
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>
#include <vector>

#include "tests/support/deployment_run.hpp"

namespace {
using Outcome = pliant::testing::DeploymentOutcome;
}  // namespace

// Measured (bar, soft, seed 1, with the faults): force RMS error 0.028 N, max 0.062 N, truth RMS
// 0.32 N, 19 drops, 99 invalid, 2697 scored samples (without faults: 0.029 N, 3001 samples). The goal of issue 15 is 0.05 N; the bound leaves the margin of a loaded
// machine's lockstep jitter (one 2 ms step of misalignment of a swinging 4.3 kg hand is ~0.04 N).
TEST(FoamForceObserver, ContactForceWithinTheGoalWhileTheArmMovesThroughDeviceFaults) {
  const Outcome o = pliant::testing::run_deployment(
      "foam_force_observer.xml",
      {"domain:=94", "rtf:=10", "netft_port:=49252", "netft_tcp_port:=49251", "fault_short_every:=997",
       "fault_gap_every:=1499", "fault_stall:=12 0.5", "--ready-timeout", "60"},
      "foam_fo", 60.0);
  (void)std::system("fastdds shm clean > /dev/null 2>&1");
  ASSERT_TRUE(o.have_result) << o.tail();
  EXPECT_EQ(o.exit_code, 0) << o.tail();
  EXPECT_TRUE(o.success) << o.tail();
  EXPECT_LT(o.at("force_rms_error_N"), 0.05);
  EXPECT_GT(o.at("force_rms_error_N"), 0.003);  // sensor noise through the MA: the figure is live
  EXPECT_LT(o.at("force_max_error_N"), 0.15);
  EXPECT_GT(o.at("truth_force_rms_N"), 0.1);    // the grasped bar was loaded (0.32 N measured)
  EXPECT_GT(o.at("samples"), 2400.0);           // 6 s at 500 Hz less the stall and the refill
  // Counted drops: 7 short datagrams and 12 lost records (7 behind the short ones, 5 gaps).
  EXPECT_EQ(o.at("dropped"), 19.0);
  // Invalid estimates: the first partial window (49), the stale marker, the refill after it.
  EXPECT_GE(o.at("invalid"), 99.0);
  EXPECT_LE(o.at("invalid"), 110.0);
}
