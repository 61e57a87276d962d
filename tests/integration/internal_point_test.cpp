// Internal-point bundle, end to end: `pliant launch deployments/internal_point.xml` as a
// process, with the real bench, planner, controller and scorer processes over DDS on the sim
// clock; assertions on the launcher's `result:` line (seed 000 ch. V, tasks 2-4, on the
// deployment's default object, the dissertation's ellipse).
//
// DDS domains 60..69 (this bundle's range). The bench runs in lockstep (it holds the sim
// clock until the controller's command for the coming step is in), so process latency does
// not become loop delay; rtf 2 is a ceiling the clock slows below when the machine is
// loaded. Three runs of 12 s sim: about 25 s wall on an idle machine. Environment (set by
// ctest): PLIANT_SOURCE_DIR, PLIANT_BUILD_DIR (tests/support).
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>
#include <vector>

#include "tests/support/deployment_run.hpp"

namespace {

using Outcome = pliant::testing::DeploymentOutcome;

Outcome run(std::vector<std::string> args, const std::string& tag, double duration_s = 60.0) {
  args.insert(args.end(), {"--ready-timeout", "60"});
  const Outcome o = pliant::testing::run_deployment("internal_point.xml", args, tag, duration_s);
  (void)std::system("fastdds shm clean > /dev/null 2>&1");
  return o;
}

}  // namespace

// Task 4 (optimal contacts, passivity controller on, the chapter's form without reserve):
// every observer energy >= 0 throughout (finger_control README, "Order within a step"), the
// plant-side PC acts, the trajectory side only in the few steps the case test leaves. Bounds:
// docs/internal_point.md's runs of 2026-12-18 (8 runs: final error 0.0035-0.0134 mm, peak
// force 0.120-0.123 N, trajectory-side PC force 0.037-0.061 N), with a 3-4x margin.
TEST(InternalPoint, Task4PassivityControllerKeepsEveryFingerPassive) {
  const Outcome o = run({"domain:=62", "contacts:=optimal", "passivity:=on", "rtf:=2"}, "task4");
  ASSERT_TRUE(o.have_result) << o.tail();
  EXPECT_EQ(o.exit_code, 0) << o.tail();
  EXPECT_TRUE(o.success) << o.tail();
  EXPECT_LE(o.at("target_error_mm"), 0.05);  // success (chapter-level bound): 0.1 mm
  EXPECT_GE(o.at("min_observer_energy_J"), 0.0);
  EXPECT_EQ(o.at("fingers_with_negative_energy"), 0.0);  // chapter: all POs >= 0
  for (const char* f : {"min_observer_energy_finger1_J", "min_observer_energy_finger2_J", "min_observer_energy_finger3_J"})
    EXPECT_GE(o.at(f), 0.0) << f;
  EXPECT_GT(o.at("max_plant_pc_force_N"), 0.0);  // the plant-side PC did act
  EXPECT_LE(o.at("max_trajectory_pc_force_N"), 0.2);  // reflected only, f^T in [0, f]
  EXPECT_GT(o.at("peak_force_N"), 0.0);
  EXPECT_LT(o.at("peak_force_N"), 0.4);
}

// Task 3 (optimal contacts, PC off): the observers see energy going negative.
TEST(InternalPoint, Task3WithoutControllerObserverEnergyGoesNegative) {
  const Outcome o = run({"domain:=63", "contacts:=optimal", "passivity:=off", "rtf:=2"}, "task3");
  ASSERT_TRUE(o.have_result) << o.tail();
  // The run ends with a result either way: without the PC the target is not required to
  // settle within the 0.1 mm success bound (the last sample swung to 0.116 mm in CI while the
  // last second's mean was 0.003 mm), so exit 2 (task failure) is an allowed outcome here.
  EXPECT_TRUE(o.exit_code == 0 || o.exit_code == 2) << o.tail();
  EXPECT_LT(o.at("final_mean_error_mm"), 0.1);  // tracking is good on average (chapter, task 3)
  // Some finger energies negative (chapter: fingers 2 and 3): -3.0e-4 to -3.5e-4 J measured
  // (8 runs, 2026-12-18).
  EXPECT_LT(o.at("min_observer_energy_J"), -1e-4);
  // Per finger (2026-12-14, ellipse): -4e-5 / -2.7e-4 / -3.1e-4 J: the chapter's fingers 2
  // and 3 clearly, finger 1 barely.
  EXPECT_LT(o.at("min_observer_energy_finger2_J"), -1e-4);
  EXPECT_LT(o.at("min_observer_energy_finger3_J"), -1e-4);
  EXPECT_GT(o.at("min_observer_energy_finger1_J"), -1e-4);
  EXPECT_LT(o.at("max_cross_track_error_mm"), 0.05);  // the path stays on the line (cf. task 2)
  EXPECT_EQ(o.at("max_plant_pc_force_N"), 0.0);
  EXPECT_EQ(o.at("max_trajectory_pc_force_N"), 0.0);
}

// Task 2 (fixed 0/120/240 deg, PC off): the path leaves the straight line (Fig. 5.10's
// "some error": 0.08 mm measured, four times task 3's) and observer energy goes negative.
TEST(InternalPoint, Task2FixedContactsLeaveThePathAndLoseEnergy) {
  const Outcome o = run({"domain:=61", "contacts:=fixed", "passivity:=off", "rtf:=2"}, "task2");
  ASSERT_TRUE(o.have_result) << o.tail();
  EXPECT_TRUE(o.exit_code == 0 || o.exit_code == 2) << o.tail();  // as task 3: no settling bound
  EXPECT_GT(o.at("max_cross_track_error_mm"), 0.05);  // measured 0.075-0.081 mm (8 runs)
  EXPECT_LE(o.at("max_cross_track_error_mm"), o.at("max_tracking_error_mm") + 1e-9);
  EXPECT_LT(o.at("min_observer_energy_J"), -1e-3);  // measured -0.0021 to -0.0024 J
  // Per finger (2026-12-14, ellipse): -5e-6 / -0.0020 / -0.0019 J.
  EXPECT_LT(o.at("min_observer_energy_finger2_J"), -1e-3);
  EXPECT_LT(o.at("min_observer_energy_finger3_J"), -1e-3);
  EXPECT_EQ(o.at("max_plant_pc_force_N"), 0.0);
}
