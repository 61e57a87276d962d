// Cable routing end to end: `pliant launch deployments/cable_routing.xml scenario:=N` as a
// process — the cable bench with pins and calibration markers (camera, grippers, routing truth),
// fixture_localizer, the cable_routing planner (OMPL), routing_executor and routing_metrics over
// DDS on the sim clock — for one scenario of each size (1: one contact, 3: two, 6: three).
// Assertions on the launcher's `result:` line (routing_metrics' TaskResult, scored on the
// bench's TRUE cable and wraps). DDS domain 74 (the runs are sequential). Environment (set by
// ctest): PLIANT_SOURCE_DIR, PLIANT_BUILD_DIR; PLIANT_LAUNCHER overrides the launcher.
//
// NOT REGISTERED in tests/integration/CMakeLists.txt yet: with the soft routing cable scenarios 1
// and 2 succeed end to end (docs/cable_routing.md, "Measured": wrap errors -5.9 / -2.8 deg, 10.6 /
// 11.6 s sim, 12 s wall on a quiet host, 46-70 s under load), 3 and 6 do not yet (their first
// contact is left slack; the second contact's move). Register it once they do, with the
// thresholds below set from the measured wrap errors and times:
//   pliant_add_deployment_test(cable_routing_integration_test SOURCE cable_routing_test.cpp TIMEOUT 240
//     LABEL routing
//     COMPONENTS cable_bench fixture_localizer cable_routing routing_executor routing_metrics)
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "tests/support/deployment_run.hpp"

namespace {

using Outcome = pliant::testing::DeploymentOutcome;

constexpr int kDomain = 74;

Outcome run_scenario(int scenario) {
  const std::string tag = "routing_" + std::to_string(scenario);
  const auto l = pliant::testing::start_deployment(
      "cable_routing.xml", {"domain:=" + std::to_string(kDomain), "scenario:=" + std::to_string(scenario)}, 100.0, tag);
  const Outcome o = pliant::testing::wait_deployment(l, 60.0);
  std::printf("[%s] %.1f s wall, exit %d%s\n", tag.c_str(), o.wall_s, o.exit_code,
              o.have_result ? "" : " (no result line)");
  for (const auto& [k, v] : o.figures) std::printf("    %s = %g\n", k.c_str(), v);
  std::fflush(stdout);
  if (o.have_result && o.success) std::remove(l.log_path.c_str());
  (void)std::system("fastdds shm clean > /dev/null 2>&1");
  return o;
}

// Every contact made in order on the right side (scored on the truth), each true wrap within
// max_wrap_error_deg of its nominal, no re-plan needed, within the suite's wall budget.
void expect_routed(const Outcome& o, int contacts, double max_wrap_error_deg, double max_time_s) {
  ASSERT_TRUE(o.have_result) << o.tail();
  EXPECT_EQ(o.exit_code, 0) << o.tail();
  EXPECT_TRUE(o.success) << o.tail();
  EXPECT_EQ(o.at("contacts"), contacts);
  EXPECT_EQ(o.at("contacts_made"), contacts);
  EXPECT_EQ(o.at("executor_done"), 1.0);
  for (int k = 1; k <= contacts; ++k) {
    SCOPED_TRACE("contact " + std::to_string(k));
    EXPECT_EQ(o.at("side_ok_" + std::to_string(k)), 1.0);
    EXPECT_LE(std::abs(o.at("wrap_error_deg_" + std::to_string(k))), max_wrap_error_deg);
    EXPECT_TRUE(std::isfinite(o.at("acmi_nominal_" + std::to_string(k))));
    EXPECT_TRUE(std::isfinite(o.at("acmi_after_" + std::to_string(k))));
  }
  EXPECT_LE(o.at("manipulation_time_s"), max_time_s);
  EXPECT_GT(o.at("manipulation_time_s"), 1.0);
  EXPECT_GT(o.at("planning_ms"), 0.0);
  EXPECT_LE(o.at("planning_ms_max"), 1000.0 * contacts) << "OMPL budget: 1 s per contact";
  EXPECT_LE(o.wall_s, 30.0) << "the suite's budget per integration run";
}

TEST(CableRouting, Scenario1OneContact) { expect_routed(run_scenario(1), 1, 10.0, 30.0); }
TEST(CableRouting, Scenario3TwoContacts) { expect_routed(run_scenario(3), 2, 10.0, 45.0); }
TEST(CableRouting, Scenario6ThreeContacts) { expect_routed(run_scenario(6), 3, 10.0, 60.0); }

}  // namespace
