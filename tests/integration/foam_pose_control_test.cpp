// Blind pose control (seed 002 §5.2, issue 15): `pliant launch deployments/foam_pose_control.xml`
// as a process on the soft bar, seed 1, with the deployment's chain (rigid grasp + gravity, MA
// 500, payload compensation from the arm kinematics, still_hold 1.0 s, servo gain 1.5 1/s with
// the lag compensation, 30 mm/s, settle 1.2 s, band 1 / 3 mm: docs/blind_fem.md). The estimator's E (7250 Pa) and its pad force
// correction C are what the calibration (foam_calibration.xml: E_model and the record's
// pad_force_correction, 2026-12-21) gives on this bar, passed as parameters (material_file:=''):
// the test does not depend on a calibration run. DDS domain 97, Net F/T
// 49552 / 49551. Sim time is short (payload swing 4 s, result at 16 / 20 s) so that each case
// stays near 30 s of wall time at normal load.
//
// Z 30 mm: the hard axis (bending, 1.65 N/m at the held pad: the F/T offset's random
// walk is read as bending while the arm moves). X 20 mm: once the servo has stopped and the
// observer holds the wrench (the arm still), the force observer is killed (SIGKILL). The
// launcher respawns it; the new process cannot re-identify the payload with the hand closed
// (documented), so it publishes no valid wrench, the estimator holds, its pose goes stale and
// the servo writes a zero twist: the arm holds where it was (the true pose, from the scorer's
// trace, stops moving) and the run ends with the scorer's result.
#include <gtest/gtest.h>

#include <signal.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include "tests/support/deployment_run.hpp"
#include "tools/plotlib/csv_trace.hpp"

namespace {
using Outcome = pliant::testing::DeploymentOutcome;

// PLIANT_FOAM_TEST_DOMAIN / PLIANT_FOAM_TEST_NETFT_PORT (UDP; TCP one above) move a by-hand run
// off the suite's domain 97 and ports 49552 / 49551, e.g. beside a running suite.
std::string env_or(const char* name, const std::string& fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::string(v) : fallback;
}

std::vector<std::string> args(const std::string& target, const std::string& duration, const std::string& trace) {
  const std::string udp = env_or("PLIANT_FOAM_TEST_NETFT_PORT", "49552");
  const std::string tcp = udp == "49552" ? "49551" : std::to_string(std::stoi(udp) + 1);
  return {"domain:=" + env_or("PLIANT_FOAM_TEST_DOMAIN", "97"), "rtf:=10", "netft_port:=" + udp,
          "netft_tcp_port:=" + tcp, "material_file:=",
          "youngs_modulus:=7250", "density:=26",
          "force_correction:=1.0000 -0.0624 -0.2351 -0.0129 1.2499 0.0835 -0.0188 0.0785 1.1435", "calibration_time:=4", "target:=" + target, "duration:=" + duration,
          "trace_file:=" + trace, "--ready-timeout", "60"};
}
}  // namespace

TEST(FoamPoseControl, ZTargetEndsWithinTheGoalWithSmallOvershoot) {
  const std::string trace = std::string(::testing::TempDir()) + "/pliant_foam_pc_z.csv";
  const Outcome o = pliant::testing::run_deployment("foam_pose_control.xml", args("0 0 30", "16", trace), "foam_pc_z", 150.0);
  (void)std::system("fastdds shm clean > /dev/null 2>&1");
  ASSERT_TRUE(o.have_result) << o.tail();
  // This draw (lockstep: it repeats bit for bit) ends at 3.59 mm, overshoot 2.76 mm, with the
  // lag-compensated servo at gain 1.5 (docs/blind_fem.md, "a lag-compensated approach"): eight
  // draws -1, 2..8 3.59, 4.94, 4.77, 0.59, 1.89, 1.29, 2.85, 4.83 mm, all within the goal but three
  // at 4.8-4.9; the chain before it (gain 0.75, still_hold 0.5) 3.73 on this draw, draw 2 5.68 mm
  // (y: the F/T offset's walk from the tare to the hold, which a force-only estimate cannot see).
  // The bounds pin this draw with ~0.7 mm of margin (the test's E and C are the record's to 4
  // digits).
  EXPECT_LT(o.at("final_error_mm"), 4.3) << o.tail();
  EXPECT_LT(o.at("overshoot_mm"), 3.5) << o.tail();
}

TEST(FoamPoseControl, ServoSettlesWithinTheGoalThenAKilledObserverIsRespawnedAndTheArmHolds) {
  const std::string trace = std::string(::testing::TempDir()) + "/pliant_foam_pc_kill.csv";
  const pliant::testing::LaunchedDeployment l =
      pliant::testing::start_deployment("foam_pose_control.xml", args("20 0 0", "20", trace), 150.0, "foam_pc_kill");
  // Kill once the servo is within its tolerance (its log line). Not at the observer's first
  // "wrench held": that is the hold at rest, before the servo starts, and later holds are not
  // logged.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(150);
  std::string log;
  while (std::chrono::steady_clock::now() < deadline) {
    log = pliant::testing::read_text_file(l.log_path);
    if (log.find("within tolerance") != std::string::npos) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_NE(log.find("within tolerance"), std::string::npos) << log;
  const auto pid = pliant::testing::started_pid(log, "observer", 0);
  ASSERT_TRUE(pid.has_value()) << log;
  ASSERT_EQ(::kill(*pid, SIGKILL), 0);
  const Outcome o = pliant::testing::wait_deployment(l, 200.0);
  (void)std::system("fastdds shm clean > /dev/null 2>&1");
  ASSERT_TRUE(o.have_result) << o.tail();
  EXPECT_TRUE(pliant::testing::started_pid(o.log, "observer", 1).has_value()) << "not respawned:\n" << o.tail();
  EXPECT_NE(o.log.find("pose stale or invalid"), std::string::npos) << o.tail();  // the servo held
  // The arm held: over the last 5 s of the run the true grasp moved < 1 mm.
  const auto table = pliant::plot::read_csv_table(trace);
  ASSERT_GT(table.rows.size(), 50u);
  const auto t = table.values("t"), x = table.values("true_x"), z = table.values("true_z");
  double x_end = x.back(), z_end = z.back(), moved = 0.0;
  for (std::size_t k = 0; k < t.size(); ++k)
    if (t[k] >= t.back() - 5.0) moved = std::max(moved, std::hypot(x[k] - x_end, z[k] - z_end));
  EXPECT_LT(moved, 1e-3) << "moved " << moved << " m after the kill";
  EXPECT_GT(std::abs(x_end - x.front()), 15e-3);  // it had moved before the kill
  // Where the servo left the true pose; the bounds are the goal (measured 4.19 mm, 2.1 s with the
  // lag-compensated servo, killed at its first stop, 2026-12-21 19:08; 3.78 mm, 2.3 s with the chain
  // before it and no kill; docs/blind_fem.md).
  EXPECT_LT(o.at("final_error_mm"), 5.0) << o.tail();
  EXPECT_LT(o.at("settling_s"), 20.0) << o.tail();
}
