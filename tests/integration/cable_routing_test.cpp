// Cable routing end to end: `pliant launch deployments/cable_routing.xml scenario:=N` as a
// process — the cable bench with pins and calibration markers (camera, grippers, routing truth),
// fixture_localizer, the cable_routing planner (OMPL), routing_executor and routing_metrics over
// DDS on the deployment's default lockstep sim clock (rtf:=4, a ceiling) — for the scenarios 1 (one contact), 3 (two) and 6 (three).
// Assertions on the launcher's `result:` line (routing_metrics' TaskResult, scored on the
// bench's TRUE cable and wraps). DDS domain 74 (the runs are sequential). Environment (set by
// ctest): PLIANT_SOURCE_DIR, PLIANT_BUILD_DIR; PLIANT_LAUNCHER overrides the launcher.
//
// Three cases, each <= 20 s wall on an idle 2-core host (13.7 s for scenario 3, 18.9 s for
// scenario 6, 2026-12-21 04:40, idle): scenario 1 (one contact), 3 (two: F lets cable out for
// the second; the move, reach and wrap with the slack kept) and 6 (three). Thresholds from the
// runs of 2026-12-21 (docs/cable_routing.md, "Measured"): wrap errors -3 to -11.4 deg over the
// eight scenarios (bound 13 deg; the task's success is 15 deg), sim time 10.6 / 13.6 / 23.7 s
// (bounds 16 / 16 / 26 s).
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
      "cable_routing.xml", {"domain:=" + std::to_string(kDomain), "scenario:=" + std::to_string(scenario), "rtf:=4"}, 110.0,
      tag);
  const Outcome o = pliant::testing::wait_deployment(l, 115.0);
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
  EXPECT_EQ(o.at("replans"), 0.0);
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
  // No wall-time assertion: 10-19 s per case on an idle host, 52 s for scenario 5 at load ~12
  // (three routing runs and other builds beside it); the ctest TIMEOUT guards a hang.
}

TEST(CableRouting, Scenario1OneContact) { expect_routed(run_scenario(1), 1, 13.0, 16.0); }
TEST(CableRouting, Scenario3TwoContacts) { expect_routed(run_scenario(3), 2, 13.0, 16.0); }
TEST(CableRouting, Scenario6ThreeContacts) { expect_routed(run_scenario(6), 3, 13.0, 26.0); }

}  // namespace
