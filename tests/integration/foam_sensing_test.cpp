// Blind-FEM sensing (seed 002 §4.1, issue 15): `pliant launch deployments/foam_sensing.xml` as a
// process on the soft bar, seed 1: the grasp is moved 20 mm along the bar and 20 mm up and held;
// the FEM estimate driven by the force observer is scored against the truth mesh. The
// estimator's material is Table 2's (material_file:=''): the test does not depend on a
// calibration run (foam_calibration_test pins that record). DDS domain 96, Net F/T 49452 / 49451.
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "tests/support/deployment_run.hpp"

namespace {
using Outcome = pliant::testing::DeploymentOutcome;
}  // namespace

// Measured (the deployment's rigid-grasp chain: grasp rigid, gravity, MA 500, still_hold 1.5 s,
// the measured moment about the pad at torque_weight 10; Table 2 E), 2026-12-21 22:40: error x
// 3.39, y 0.21, z 2.86 mm, node_rms 2.23 mm for a 28.3 mm true displacement; the force alone
// (torque_weight:=0) 3.46 / 0.16 / 2.13 mm, node_rms 1.98 mm. The seed's chain (grasp:=force
// ft_window:=50 still_hold:=0 torque_weight:=0): 1.7 / 3.1 / 13.6 mm. The run is lockstep and
// repeats to 1e-4 mm here; the bounds leave ~10 % for another machine's floating point (a
// different vector width changes the sums) and stay below the 5 mm goal.
TEST(FoamSensing, EstimatedGraspPoseTracksTheTruthOnTheSoftBar) {
  const Outcome o = pliant::testing::run_deployment(
      "foam_sensing.xml",
      {"domain:=96", "rtf:=10", "netft_port:=49452", "netft_tcp_port:=49451", "material_file:=", "youngs_modulus:=9000",
       "density:=26", "offset:=0 0.02 0.02", "move_time:=6", "duration:=17", "--ready-timeout", "60"},
      "foam_sense", 120.0);
  (void)std::system("fastdds shm clean > /dev/null 2>&1");
  ASSERT_TRUE(o.have_result) << o.tail();
  EXPECT_GT(o.at("displacement_mm"), 20.0) << o.tail();  // the grasp really moved (28 mm commanded)
  EXPECT_GT(o.at("samples"), 500.0);
  EXPECT_LT(o.at("error_x_mm"), 3.75) << o.tail();
  EXPECT_LT(o.at("error_y_mm"), 0.4) << o.tail();
  EXPECT_LT(o.at("error_z_mm"), 3.15) << o.tail();
  EXPECT_LT(o.at("node_rms_mm"), 2.45) << o.tail();
}
