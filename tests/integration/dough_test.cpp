// Dough shape-control bundle, end to end: `pliant launch deployments/dough_shape_control.xml`
// as a process (bench, planner, 12 replicated controllers, scorer over DDS, lockstep sim
// clock); assertions on the launcher's `result:` line (seed 000 ch. III, set 1, case I).
// DDS domain 201 (this bundle's range 201-205, tests/README.md). 8 s of sim time; 14-25 s
// wall on a loaded 2-core machine. Environment (set by ctest): PLIANT_SOURCE_DIR, PLIANT_BUILD_DIR.
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>
#include <vector>

#include "tests/support/deployment_run.hpp"

namespace {
using Outcome = pliant::testing::DeploymentOutcome;
}  // namespace

// Twelve contacts to the ellipse with the robust term: from 9.3 mm RMS at the start to below
// 1.5 mm in 8 s (in-process dough_eval, same model: 1.08 mm at 8 s; the deployment 0.77 mm at
// 12 s; the PD alone 2.97 mm at 8 s, which this bound fails: the robust term must act). The
// controllers hold zero torque only while the targets are not in yet (one frame each, 12
// measured).
TEST(DoughShapeControl, TwelveContactsConvergeTowardTheEllipse) {
  const Outcome o = pliant::testing::run_deployment(
      "dough_shape_control.xml",
      {"domain:=201", "contacts:=12", "target:=ellipse", "robust:=on", "duration:=8", "tolerance_mm:=1.5", "rtf:=10",
       "--ready-timeout", "60"},
      "dough12", 90.0);
  (void)std::system("fastdds shm clean > /dev/null 2>&1");
  ASSERT_TRUE(o.have_result) << o.tail();
  EXPECT_EQ(o.exit_code, 0) << o.tail();
  EXPECT_TRUE(o.success) << o.tail();
  EXPECT_LT(o.at("rms_contact_error_mm"), 1.5);
  EXPECT_GT(o.at("rms_contact_error_mm"), 0.05);  // 8 s is too short to converge fully: the figure is live
  EXPECT_NEAR(o.at("duration_s"), 8.0, 0.2);
  EXPECT_GT(o.at("peak_force_N"), 1.0);  // the arms did push and pull (4.4-4.5 N measured)
  EXPECT_LT(o.at("peak_force_N"), 6.0);
  EXPECT_LT(o.at("area_error_m2"), 3e-4);
  EXPECT_LE(o.at("held_commands"), 36.0);
}
