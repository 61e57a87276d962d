// Cable shape servoing end to end: `pliant launch deployments/dlo_shape_servo.xml` (and the
// learned variant) as a process, with the real bench (elastica + renderer), camera_contours,
// shape_features, interaction_matrix, shape_servo and dlo_metrics processes over DDS on the
// sim clock; assertions on the launcher's `result:` line (TaskResult of dlo_metrics, scored on
// the TRUE projected centreline). DDS domains 75..89 (one per run). Environment (set by
// ctest): PLIANT_SOURCE_DIR, PLIANT_BUILD_DIR; PLIANT_LAUNCHER overrides the launcher (tests/support).
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <regex>
#include <string>
#include <vector>

#include "tests/support/deployment_run.hpp"

namespace {

using Outcome = pliant::testing::DeploymentOutcome;

Outcome run(const std::string& deployment, const std::vector<std::string>& args, const std::string& tag,
            double duration_s, double timeout_s, bool keep_log = false) {
  const auto l = pliant::testing::start_deployment(deployment, args, duration_s, tag);
  const Outcome o = pliant::testing::wait_deployment(l, timeout_s);
  std::printf("[%s] %.1f s wall, exit %d%s\n", tag.c_str(), o.wall_s, o.exit_code,
              o.have_result ? "" : " (no result line)");
  for (const auto& [k, v] : o.figures) std::printf("    %s = %g\n", k.c_str(), v);
  std::fflush(stdout);
  if (o.have_result && o.success && !keep_log) std::remove(l.log_path.c_str());
  (void)std::system("fastdds shm clean > /dev/null 2>&1");
  return o;
}

void expect_converged(const Outcome& o) {
  ASSERT_TRUE(o.have_result) << o.tail();
  EXPECT_EQ(o.exit_code, 0) << o.tail();
  EXPECT_TRUE(o.success) << o.tail();
  EXPECT_LE(o.at("shape_error_px"), 1.0);            // true centreline vs target
  EXPECT_LE(o.at("measured_shape_error_px"), 1.0);   // what the servo saw when it stopped
  EXPECT_EQ(o.at("initialisation_motions"), 10.0);
  EXPECT_GE(o.at("iterations"), 1.0);
  EXPECT_GT(o.at("duration_s"), 0.0);
}

// Fourier features (N = 4, orthonormal basis): three fixed targets of the bench's draw.
TEST(DloShapeServo, FourierConvergesForFixedTargets) {
  int domain = 75;
  for (int seed : {1, 2, 3}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const Outcome o = run("dlo_shape_servo.xml",
                          {"domain:=" + std::to_string(domain++), "seed:=" + std::to_string(seed), "rtf:=1"},
                          "fourier_" + std::to_string(seed), 300.0, 420.0);
    expect_converged(o);
    EXPECT_LE(o.at("iterations"), 80.0);
  }
}

// Learned features (ch. 5 reconstruction): one fixed target. The learned model needs its own
// min_pairs rest samples before the interaction matrix gets pairs, so initialisation takes a
// few more motions than the nominal 10 (README); the deployment's result still counts them.
TEST(DloShapeServo, LearnedConvergesForAFixedTarget) {
  const Outcome o = run("dlo_shape_servo_learned.xml", {"domain:=80", "seed:=2", "rtf:=1"}, "learned_2", 300.0,
                        420.0);
  ASSERT_TRUE(o.have_result) << o.tail();
  EXPECT_EQ(o.exit_code, 0) << o.tail();
  EXPECT_TRUE(o.success) << o.tail();
  EXPECT_LE(o.at("shape_error_px"), 1.0);
  EXPECT_GE(o.at("initialisation_motions"), 10.0);
}

// Garbage frames while servoing (issue 4): the bench injects, one 0.4 s window each, an all-black
// frame, a blank (saturated) frame, the table without the cable, two cables and a crossing
// cable. camera_contours must refuse every one with its reason, the servo must hold (the bench
// measures zero gripper travel in each window after 0.1 s of reaction time) and resume, and
// the task must still converge.
TEST(DloShapeServo, GarbageFramesAreRejectedAndTheServoHolds) {
  const std::string kinds = "black,blank,no_cable,two_cables,crossing_cable";
  const Outcome o = run("dlo_shape_servo.xml",
                        {"domain:=81", "seed:=1", "rtf:=1", "faults:=" + kinds, "fault_start:=11", "fault_duration:=0.4"},
                        "faults_1", 300.0, 420.0);
  expect_converged(o);
  // Each window: the bench's report of the gripper travel after the reaction time.
  const std::regex window_re(R"(fault window (\d)/5 '(\w+)' ended: (\d+) frames; grippers moved ([0-9.]+) mm and ([0-9.]+) deg)");
  int windows = 0;
  for (std::sregex_iterator it(o.log.begin(), o.log.end(), window_re), end; it != end; ++it) {
    const std::smatch& m = *it;
    SCOPED_TRACE(m.str());
    ++windows;
    EXPECT_GE(std::stoi(m[3]), 10);            // ~12 frames at 30 Hz in 0.4 s
    EXPECT_LT(std::stod(m[4]), 1e-3);          // mm: held
    EXPECT_LT(std::stod(m[5]), 1e-3);          // deg
  }
  EXPECT_EQ(windows, 5) << o.tail();
  // The extractor's reasons, one per kind.
  for (const char* reason : {"dark or saturated frame", "blank frame", "two cables", "branching"})
    EXPECT_NE(o.log.find(reason), std::string::npos) << "no rejection naming '" << reason << "'\n" << o.tail();
  // The servo held because of the refused contours, while servoing, and went back to it.
  EXPECT_NE(o.log.find("phase HOLDING: contour rejected"), std::string::npos) << o.tail();
  EXPECT_NE(o.log.find("phase SERVOING: hold released"), std::string::npos) << o.tail();
  // camera_contours' final counts: 4 windows refused as not found/ambiguous/rejected.
  const std::regex counts_re(R"(finalized: (\d+) frames, (\d+) ok, (\d+) not found, (\d+) ambiguous, (\d+) rejected)");
  std::smatch c;
  ASSERT_TRUE(std::regex_search(o.log, c, counts_re)) << o.tail();
  EXPECT_GE(std::stoi(c[3]), 30);  // black + blank + no_cable
  EXPECT_GE(std::stoi(c[4]), 10);  // two cables
  EXPECT_GE(std::stoi(c[5]), 10);  // crossing
}

// The target from given gripper poses (the bench renders the shape it reaches along the
// straight pose path) and from a contour file (contour_file publishes it; the bench draws
// nothing): issue 4's two other target sources. The file holds the bench's projection for
// other poses than the first test's (tests/data/dlo_target_contour.txt says which).
TEST(DloShapeServo, TargetFromGivenGripperPoses) {
  const Outcome o = run("dlo_shape_servo.xml",
                        {"domain:=82", "seed:=4", "rtf:=1", "target_left:=-0.14 0.03 0.9", "target_right:=0.19 -0.02 -0.3"},
                        "given_poses", 300.0, 420.0);
  expect_converged(o);
  EXPECT_NE(o.log.find("target at the given poses: left (-0.140, 0.030, 51.6 deg)"), std::string::npos) << o.tail();
}

TEST(DloShapeServo, TargetFromAContourFile) {
  const std::string file = pliant::testing::source_dir() + "/tests/data/dlo_target_contour.txt";
  const Outcome o = run("dlo_shape_servo_target_file.xml", {"domain:=83", "seed:=1", "rtf:=1", "target_file:=" + file},
                        "file_target", 300.0, 420.0);
  expect_converged(o);
  EXPECT_NE(o.log.find("100 points after resampling"), std::string::npos) << o.tail();
  EXPECT_EQ(o.log.find("target (seed"), std::string::npos) << "the bench drew a target\n" << o.tail();
}

}  // namespace

