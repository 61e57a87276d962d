// Dough shape-control bundle, end to end: `pliant launch deployments/dough_shape_control.xml`
// as a process (bench with its overhead camera, shape observer, planner, 12 replicated
// controllers, scorer over DDS, lockstep sim clock); assertions on the launcher's `result:`
// line (seed 000 ch. III, set 1, case I).
// DDS domains 201-202 (this bundle's range 201-209, tests/README.md; PLIANT_DOUGH_TEST_DOMAIN_BASE
// moves them to base and base + 1, for loops beside a running suite). 8 s of sim time; 14-25 s
// wall on a loaded 2-core machine. Environment (set by ctest): PLIANT_SOURCE_DIR, PLIANT_BUILD_DIR.
#include <gtest/gtest.h>

#include <signal.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "pliant/idl/dough_traits.hpp"
#include "tests/support/deployment_run.hpp"
#include "tests/support/topic_probe.hpp"

namespace {
using Outcome = pliant::testing::DeploymentOutcome;
using pliant::actuation::ArmTorqueCommand;
using SampleInfo = eprosima::fastdds::dds::SampleInfo;

int domain_base() {
  if (const char* env = std::getenv("PLIANT_DOUGH_TEST_DOMAIN_BASE")) return std::atoi(env);
  return 201;
}
}  // namespace

// Twelve contacts to the ellipse with the robust term and the controllers' G observer: from
// 9.3 mm RMS at the start to below 0.8 mm in 8 s (measured 0.691 mm through the deployment, the
// same in every lockstep run, 0.674 mm in-process; the PD alone with the observer 1.89 mm at 8 s
// in-process, which this bound fails: the robust term must act). The
// controllers hold zero torque only while the targets are not in yet (one frame each, 12
// measured).
TEST(DoughShapeControl, TwelveContactsConvergeTowardTheEllipse) {
  const Outcome o = pliant::testing::run_deployment(
      "dough_shape_control.xml",
      {"domain:=" + std::to_string(domain_base()), "contacts:=12", "target:=ellipse", "robust:=on", "duration:=8", "tolerance_mm:=0.8", "rtf:=10",
       "--ready-timeout", "60"},
      "dough12", 90.0);
  (void)std::system("fastdds shm clean > /dev/null 2>&1");
  ASSERT_TRUE(o.have_result) << o.tail();
  EXPECT_EQ(o.exit_code, 0) << o.tail();
  EXPECT_TRUE(o.success) << o.tail();
  EXPECT_LT(o.at("rms_contact_error_mm"), 0.8);
  EXPECT_GT(o.at("rms_contact_error_mm"), 0.05);  // 8 s is too short to converge fully: the figure is live
  EXPECT_NEAR(o.at("duration_s"), 8.0, 0.2);
  EXPECT_GT(o.at("peak_force_N"), 1.0);  // the arms did push and pull (4.4-4.5 N measured)
  EXPECT_LT(o.at("peak_force_N"), 6.0);
  EXPECT_LT(o.at("area_error_m2"), 3e-4);
  EXPECT_LE(o.at("held_commands"), 36.0);
  // The overhead camera -> shape_observer (issue 17): 5 frames/s of sim time, every one
  // measured (39 of 40 by the end, the first comes at activation). Against the truth at the
  // frame's instant, by the observer's own definition (every contour sample): measured
  // +0.011 mm (the unit tests: <= 0.003 mm on static shapes; the camera sits 0.3 mm higher
  // than its specification, 0.06 % scale). Against the seed's figure (non-actuated nodes only)
  // the measured one is lower by the contacts it includes: -0.19 mm of 2.58 mm at 8 s. Area:
  // -8.9e-6 m^2 (the scale's -1.2e-3 relative and the edge's -6e-4).
  EXPECT_GE(o.at("observed_frames"), 35.0);
  EXPECT_LT(std::abs(o.at("image_dissimilarity_error_mm")), 0.03);
  EXPECT_LT(std::abs(o.at("dissimilarity_measured_mm") - o.at("dissimilarity_mm")), 0.25);
  EXPECT_LT(std::abs(o.at("image_area_error_m2")), 1.5e-5);
}

// One controller process (container:=false: a process per controller) is killed with SIGKILL
// mid-run. The bench unpowers its arm (command timeout), the lockstep clock stops waiting for
// the dead participant, the launcher respawns the controller (0.5 s), the new process takes
// its sigma_i from the latched targets and drives its arm again; the run ends with a result.
// "Mid-run" and "respawned" are read off dough/torque (stamps, a new writer), not timings.
TEST(DoughShapeControl, KilledControllerIsRespawnedAndTheRunEndsWithAResult) {
  const int domain = domain_base() + 1;
  constexpr int kArm = 5;
  constexpr double kKillAt = 3.0;  // s of sim time
  pliant::testing::TopicProbe<ArmTorqueCommand> torque(domain, "dough/torque", "command_stream");
  const pliant::testing::LaunchedDeployment l = pliant::testing::start_deployment(
      "dough_shape_control.xml",
      {"domain:=" + std::to_string(domain), "contacts:=12", "target:=ellipse", "robust:=on", "container:=false",
       "duration:=8", "tolerance_mm:=2", "rtf:=10", "--ready-timeout", "60"},
      90.0, "dough_kill");
  const auto before = torque.wait_for(
      [&](const ArmTorqueCommand& c, const SampleInfo&) {
        return c.arm() == kArm && !c.held() && 1e-9 * static_cast<double>(c.header().stamp_ns()) >= kKillAt;
      },
      60.0);
  ASSERT_TRUE(before.has_value()) << "arm " << kArm << " never commanded past " << kKillAt << " s:\n"
                                  << pliant::testing::read_text_file(l.log_path);
  const auto first_writer = torque.last_info().publication_handle;
  const std::string instance = "arm" + std::to_string(kArm) + "/controller";
  const auto pid = pliant::testing::started_pid(pliant::testing::read_text_file(l.log_path), instance, 0);
  ASSERT_TRUE(pid.has_value()) << pliant::testing::read_text_file(l.log_path);
  ASSERT_EQ(::kill(*pid, SIGKILL), 0) << instance << " pid " << *pid;
  const double killed_at = 1e-9 * static_cast<double>(before->header().stamp_ns());
  // The respawned controller commands its arm again (not a hold), from a new writer, while
  // the run is still on.
  double other_after = 0.0;  // newest stamp of another arm's command, s
  const auto respawned = torque.wait_for(
      [&](const ArmTorqueCommand& c, const SampleInfo& info) {
        if (c.arm() != kArm) other_after = std::max(other_after, 1e-9 * static_cast<double>(c.header().stamp_ns()));
        return c.arm() == kArm && !c.held() && info.publication_handle != first_writer;
      },
      60.0);
  ASSERT_TRUE(respawned.has_value()) << "no command from a respawned " << instance << ":\n"
                                     << pliant::testing::read_text_file(l.log_path);
  const double back_at = 1e-9 * static_cast<double>(respawned->header().stamp_ns());
  const auto new_pid = pliant::testing::started_pid(pliant::testing::read_text_file(l.log_path), instance, 1);
  EXPECT_TRUE(new_pid.has_value() && *new_pid != *pid) << "the launcher did not start " << instance << " again";
  const Outcome o = pliant::testing::wait_deployment(l, 90.0);
  (void)std::system("fastdds shm clean > /dev/null 2>&1");
  std::printf("[dough_kill] killed %s at %.2f s sim, commanding again at %.2f s sim (others up to %.2f s meanwhile), "
              "%.1f s wall, exit %d\n",
              instance.c_str(), killed_at, back_at, other_after, o.wall_s, o.exit_code);
  for (const auto& [k, v] : o.figures) std::printf("    %s = %g\n", k.c_str(), v);
  ASSERT_TRUE(o.have_result) << o.tail();
  EXPECT_EQ(o.exit_code, 0) << o.tail();
  // Lockstep: no grant passes the instant the dead controller did not answer until the
  // respawned one answers (or 5 s wall, then it is not waited for), so the deployment holds
  // its sim time meanwhile; measured: back at 3.03 s, the others at 3.03 s too.
  EXPECT_GT(back_at, killed_at);
  EXPECT_LT(back_at, 6.0);  // back well before the end of the run
  EXPECT_TRUE(o.success) << o.tail();
  EXPECT_NEAR(o.at("duration_s"), 8.0, 0.2);
  // The PD + Delta v keep no state; the G observer's estimate restarts from zero in the new
  // process and settles in ~2 s (its 0.5 1/s bandwidth), so a controller respawned within the
  // lockstep wait goes on about where the old one stopped: measured 0.662 mm at 8 s against
  // 0.691 mm without the kill.
  EXPECT_LT(o.at("rms_contact_error_mm"), 0.8);
  EXPECT_LT(o.at("peak_force_N"), 6.0);
  if (o.have_result) std::remove(l.log_path.c_str());
}
