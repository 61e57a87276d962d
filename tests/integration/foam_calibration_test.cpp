// Blind-FEM calibration (issue 15): `pliant launch deployments/foam_calibration.xml` as a
// process on the soft bar, seed 1: payload swing, grasp, rest, two probes (8 mm along the bar,
// 15 mm up), the Ceres fits (the material through the co-rotational model on the estimator's
// mesh refined 2x with gravity, here instead of the deployment's 3x, which takes minutes; the
// estimator's effective E on its own mesh); the scorer compares them with the drawn modulus. The record the sensing / pose-control deployments load is
// written and read back. DDS domain 95, Net F/T ports 49352 / 49351 (tests/README.md).
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "models/fem/material_record.hpp"
#include "tests/support/deployment_run.hpp"

namespace {
using Outcome = pliant::testing::DeploymentOutcome;
}  // namespace

// Measured (bar soft seed 1, model_refine 2 + gravity, 2 probes): E_fit 8256 Pa for a drawn
// 8698 Pa (-5.1 %, 2.2 SE), E_model 7195 Pa (with the estimator's gravity); the bound is the
// issue's 10 % goal.
TEST(FoamCalibration, FitsTheSoftBarWithinTheGoalAndWritesTheRecord) {
  const std::string dir = ::testing::TempDir();
  const std::string record = dir + "/pliant-foam-material-bar-soft.txt";
  std::remove(record.c_str());
  const Outcome o = pliant::testing::run_deployment(
      "foam_calibration.xml",
      {"domain:=95", "rtf:=10", "netft_port:=49352", "netft_tcp_port:=49351", "calibration_time:=5",
       "probe_offsets:=0 0.008 0  0 0 0.015", "probes:=2", "probe_hold:=3", "settle:=1.5", "window:=1",
       "model_refine:=2", "material_dir:=" + dir, "--ready-timeout", "60"},
      "foam_cal", 150.0);
  (void)std::system("fastdds shm clean > /dev/null 2>&1");
  ASSERT_TRUE(o.have_result) << o.tail();
  EXPECT_EQ(o.at("probes"), 2.0) << o.tail();
  EXPECT_GT(o.at("E_true_small_strain_Pa"), 0.0);
  EXPECT_LT(std::abs(o.at("E_error_pct")), 10.0) << o.tail();
  EXPECT_GT(o.at("E_se_Pa"), 0.0);
  EXPECT_LT(o.at("E_se_Pa"), 0.05 * o.at("E_fit_Pa"));
  EXPECT_LT(o.at("residual_N"), 0.05);
  EXPECT_TRUE(o.success) << o.tail();
  const pliant::fem::MaterialRecord r = pliant::fem::read_material_record(record);
  // The record carries the estimator's effective E (its own mesh with the gravity the rigid
  // chain runs with, estimator_gravity: fem_deformation uses it) and the material's modulus
  // beside it.
  EXPECT_NEAR(r.youngs_modulus, o.at("E_model_Pa"), 1e-6 * o.at("E_model_Pa"));
  EXPECT_NEAR(r.material_youngs_modulus, o.at("E_fit_Pa"), 1e-6 * o.at("E_fit_Pa"));
  EXPECT_DOUBLE_EQ(r.estimator_gravity[2], -9.81);
  // Measured: E_model 6825 Pa fitted without gravity, 7195 Pa (+5.4 %) with it (the sag softens
  // the axial pull, so the gravity-free fit read a softer E): below the material's (the coarse
  // mesh's locking) and above the gravity-free value by more than 3 % (64-110 s wall).
  EXPECT_LT(o.at("E_model_Pa"), o.at("E_fit_Pa"));
  EXPECT_GT(o.at("E_model_Pa"), 6825.0 * 1.03);
  EXPECT_EQ(r.object, "bar");
  EXPECT_EQ(r.density, 26.0);  // Table 2's Bultex 26, the catalogue
}
