// Blind pose control (seed 002 §5.2, issue 15): `pliant launch deployments/foam_pose_control.xml`
// as a process on the soft bar, seed 1, target 20 mm along the bar, with the rigid-grasp
// estimator (grasp rigid, gravity, MA 500, still_hold 1.5 s, servo resume band 6 mm:
// docs/blind_fem.md). The estimator's E is 6889 Pa, the effective modulus the calibration
// (foam_calibration.xml, E_model) measured on this bar, given as a parameter
// (material_file:=''): the test does not depend on a calibration run. DDS domain 97,
// Net F/T 49552 / 49551.
//
// Once the servo has stopped and the observer holds the wrench (the arm still), the force
// observer is killed (SIGKILL). The launcher respawns it; the new process cannot re-identify
// the payload with the hand closed (documented), so it publishes no valid wrench, the estimator
// holds, its pose goes stale and the servo writes a zero twist: the arm holds where it was (the
// true pose, from the scorer's trace, stops moving) and the run ends with the scorer's result,
// which is the true pose where the servo left it: pinned against the goal (5 mm, 20 s).
#include <gtest/gtest.h>

#include <signal.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <string>
#include <thread>

#include "tests/support/deployment_run.hpp"
#include "tools/plotlib/csv_trace.hpp"

namespace {
using Outcome = pliant::testing::DeploymentOutcome;
}  // namespace

TEST(FoamPoseControl, ServoSettlesWithinTheGoalThenAKilledObserverIsRespawnedAndTheArmHolds) {
  const std::string trace = std::string(::testing::TempDir()) + "/pliant_foam_pc_kill.csv";
  const pliant::testing::LaunchedDeployment l = pliant::testing::start_deployment(
      "foam_pose_control.xml",
      {"domain:=97", "rtf:=10", "netft_port:=49552", "netft_tcp_port:=49551", "material_file:=", "youngs_modulus:=6889",
       "density:=26", "calibration_time:=5", "target:=20 0 0", "duration:=30", "grasp:=rigid", "gravity:=0 0 -9.81",
       "ft_window:=500", "still_hold:=1.5", "resume_position:=0.006", "trace_file:=" + trace, "--ready-timeout", "60"},
      150.0, "foam_pc_kill");
  // Kill once the servo has stopped and the observer holds (its log line).
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(200);
  std::string log;
  while (std::chrono::steady_clock::now() < deadline) {
    log = pliant::testing::read_text_file(l.log_path);
    if (log.find("wrench held") != std::string::npos) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_NE(log.find("wrench held"), std::string::npos) << log;
  const auto pid = pliant::testing::started_pid(log, "observer", 0);
  ASSERT_TRUE(pid.has_value()) << log;
  ASSERT_EQ(::kill(*pid, SIGKILL), 0);
  const Outcome o = pliant::testing::wait_deployment(l, 240.0);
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
  // Where the servo left the true pose. Measured (lockstep, seed 1): 4.8 mm, settled in 8.1 s
  // (X 30 mm with the record: 4.2 mm, 8.8 s); the bounds are the goal.
  EXPECT_LT(o.at("final_error_mm"), 5.0) << o.tail();
  EXPECT_LT(o.at("settling_s"), 20.0) << o.tail();
}
