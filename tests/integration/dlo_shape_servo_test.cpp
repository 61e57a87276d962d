// Cable shape servoing end to end: `pliant launch deployments/dlo_shape_servo.xml` (and the
// learned variant) as a process, with the real bench (elastica + renderer), camera_contours,
// shape_features, interaction_matrix, shape_servo and dlo_metrics processes over DDS on the
// sim clock; assertions on the launcher's `result:` line (TaskResult of dlo_metrics, scored on
// the TRUE projected centreline). DDS domains 75..89 (one per run) and 219..221 (issue 14's
// honest-bench tests). Environment (set by
// ctest): PLIANT_SOURCE_DIR, PLIANT_BUILD_DIR; PLIANT_LAUNCHER overrides the launcher (tests/support).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

#include "tests/support/deployment_run.hpp"
#include "tests/support/topic_probe.hpp"

namespace {

using Outcome = pliant::testing::DeploymentOutcome;

// The deployments' default clock (lockstep) with a ceiling of 4x real time: the run goes as fast
// as the chain computes (~1.2x real time at load 6 on 2 cores since the bench's renderer got
// cheaper, 2026-12-21; seeds 2 and 3: 16.4 and 12.8 s wall against 18.9 and 15.0 s on ticks at
// rtf:=1, the earlier setting; docs/dlo_shape_servo.md §4), and the same run on any load.
const std::string kRtf = "rtf:=4";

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

// Fourier features (N = 4, orthonormal basis): fixed targets of the bench's draw. Seed 1's
// target converges in three other cases of this file (garbage frames, both length
// estimates), so these runs take seeds 2 and 3 (CI budget: ~20 s a run).
TEST(DloShapeServo, FourierConvergesForFixedTargets) {
  int domain = 76;
  for (int seed : {2, 3}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const Outcome o = run("dlo_shape_servo.xml",
                          {"domain:=" + std::to_string(domain++), "seed:=" + std::to_string(seed), kRtf},
                          "fourier_" + std::to_string(seed), 300.0, 420.0);
    expect_converged(o);
    EXPECT_LE(o.at("iterations"), 80.0);
  }
}

// Learned features (ch. 5 reconstruction): one fixed target. The learned model needs its own
// min_pairs rest samples before the interaction matrix gets pairs, so initialisation takes a
// few more motions than the nominal 10 (README); the deployment's result still counts them.
TEST(DloShapeServo, LearnedConvergesForAFixedTarget) {
  const Outcome o = run("dlo_shape_servo_learned.xml", {"domain:=80", "seed:=2", kRtf}, "learned_2", 300.0,
                        420.0);
  ASSERT_TRUE(o.have_result) << o.tail();
  EXPECT_EQ(o.exit_code, 0) << o.tail();
  EXPECT_TRUE(o.success) << o.tail();
  EXPECT_LE(o.at("shape_error_px"), 1.0);
  EXPECT_GE(o.at("initialisation_motions"), 10.0);
}

// Garbage frames while servoing (issue 4): the bench injects, in five back-to-back 0.4 s windows,
// an all-black frame, a blank (saturated) frame, the table without the cable, two cables and a
// crossing cable. camera_contours must refuse every one (dlo/contour: quality and reason), the
// servo must hold (dlo/gripper_state: zero gripper travel in each window after 0.1 s of reaction
// time; dlo/servo_status: HOLDING) and resume (SERVOING after the windows), and the task must
// still converge. Everything is read off the deployment's samples, on their sim-time stamps.
TEST(DloShapeServo, GarbageFramesAreRejectedAndTheServoHolds) {
  using pliant::actuation::DualGripperState;
  using pliant::actuation::ShapeServoPhase;
  using pliant::actuation::ShapeServoStatus;
  using pliant::sensing::Contour2D;
  using pliant::sensing::ContourQuality;
  using SampleInfo = eprosima::fastdds::dds::SampleInfo;
  const int domain = 81;
  constexpr double kWindow = 0.4, kReaction = 0.1, kFrame = 1.0 / 30.0;  // s
  pliant::testing::TopicProbe<Contour2D> contours(domain, "dlo/contour");
  pliant::testing::TopicProbe<DualGripperState> grippers(domain, "dlo/gripper_state");
  pliant::testing::TopicProbe<ShapeServoStatus> servo(domain, "dlo/servo_status");
  std::vector<Contour2D> contour_log;
  std::vector<DualGripperState> gripper_log;
  std::vector<ShapeServoStatus> servo_log;
  const auto l = pliant::testing::start_deployment(
      "dlo_shape_servo.xml",
      {"domain:=" + std::to_string(domain), "seed:=1", kRtf, "faults:=black,blank,no_cable,two_cables,crossing_cable",
       "fault_start:=11", "fault_duration:=" + std::to_string(kWindow)},
      300.0, "faults_1");
  // Drain the three streams while the deployment runs (each wait ends at the next contour).
  while (!l.process->poll()) {
    contours.take_available([&](const Contour2D& c, const SampleInfo&) { contour_log.push_back(c); });
    grippers.take_available([&](const DualGripperState& g, const SampleInfo&) { gripper_log.push_back(g); });
    servo.take_available([&](const ShapeServoStatus& st, const SampleInfo&) { servo_log.push_back(st); });
    contours.wait_for([&](const Contour2D& c, const SampleInfo&) { contour_log.push_back(c); return true; }, 0.2);
    if (l.process->elapsed_s() > 420.0) break;
  }
  const Outcome o = pliant::testing::wait_deployment(l, 420.0);
  contours.take_available([&](const Contour2D& c, const SampleInfo&) { contour_log.push_back(c); });
  grippers.take_available([&](const DualGripperState& g, const SampleInfo&) { gripper_log.push_back(g); });
  servo.take_available([&](const ShapeServoStatus& st, const SampleInfo&) { servo_log.push_back(st); });
  std::printf("[faults_1] %.1f s wall, exit %d; %zu contours, %zu gripper states, %zu servo statuses\n", o.wall_s,
              o.exit_code, contour_log.size(), gripper_log.size(), servo_log.size());
  expect_converged(o);
  if (!(o.have_result && o.success)) return;
  (void)std::system("fastdds shm clean > /dev/null 2>&1");

  auto seconds = [](const pliant::common::Header& h) { return static_cast<double>(h.stamp_ns()) * 1e-9; };
  // The windows follow each other from the first refused frame on (the bench's schedule).
  const auto first_bad = std::find_if(contour_log.begin(), contour_log.end(),
                                      [](const Contour2D& c) { return c.quality() != ContourQuality::CONTOUR_OK; });
  ASSERT_NE(first_bad, contour_log.end()) << "no contour was refused";
  const double t0 = seconds(first_bad->header());
  struct Expect {
    const char* kind;
    ContourQuality quality;
    const char* reason;  // in the sample's reason field; "" for any
  };
  const std::vector<Expect> windows{{"black", ContourQuality::CONTOUR_NOT_FOUND, "dark or saturated frame"},
                                    {"blank", ContourQuality::CONTOUR_NOT_FOUND, "blank frame"},
                                    {"no_cable", ContourQuality::CONTOUR_NOT_FOUND, ""},
                                    {"two_cables", ContourQuality::CONTOUR_AMBIGUOUS, "two cables"},
                                    {"crossing_cable", ContourQuality::CONTOUR_REJECTED, "branching"}};
  for (std::size_t w = 0; w < windows.size(); ++w) {
    SCOPED_TRACE(std::string("window ") + std::to_string(w + 1) + " '" + windows[w].kind + "'");
    // Frames well inside the window (a frame period of slack at both ends).
    const double a = t0 + w * kWindow + kFrame, b = t0 + (w + 1) * kWindow - kFrame;
    int refused = 0, expected = 0, named = 0, ok = 0;
    for (const auto& c : contour_log) {
      const double t = seconds(c.header());
      if (t < a || t >= b) continue;
      if (c.quality() == ContourQuality::CONTOUR_OK) {
        ++ok;
        continue;
      }
      ++refused;
      expected += c.quality() == windows[w].quality;
      named += std::string(c.reason()).find(windows[w].reason) != std::string::npos;
      EXPECT_TRUE(c.points().empty());
    }
    EXPECT_GE(refused, 8);  // ~12 frames at 30 Hz in 0.4 s, less the slack
    EXPECT_EQ(ok, 0);
    EXPECT_EQ(expected, refused);
    EXPECT_EQ(named, refused);
    // Held: the grippers do not move from the reaction time to the end of the window.
    const DualGripperState* ref = nullptr;
    double moved_m = 0.0, turned_rad = 0.0;
    for (const auto& g : gripper_log) {
      const double t = seconds(g.header());
      if (t < t0 + w * kWindow + kReaction + kFrame || t >= t0 + (w + 1) * kWindow) continue;
      if (!ref) ref = &g;
      for (auto [p, q] : {std::pair{g.left_pose(), ref->left_pose()}, std::pair{g.right_pose(), ref->right_pose()}}) {
        moved_m = std::max(moved_m, std::hypot(p.x() - q.x(), p.y() - q.y()));
        turned_rad = std::max(turned_rad, std::abs(p.theta() - q.theta()));
      }
    }
    ASSERT_NE(ref, nullptr) << "no gripper state in the window";
    EXPECT_LT(moved_m * 1e3, 1e-3);                 // mm
    EXPECT_LT(turned_rad * 180.0 / M_PI, 1e-3);     // deg
  }
  // The servo held during the windows and servoed again after them.
  const double end = t0 + windows.size() * kWindow;
  bool held = false, resumed = false;
  for (const auto& st : servo_log) {
    const double t = seconds(st.header());
    held |= t >= t0 && t < end && st.phase() == ShapeServoPhase::SHAPE_SERVO_HOLDING;
    resumed |= t >= end && held && st.phase() == ShapeServoPhase::SHAPE_SERVO_SERVOING;
  }
  EXPECT_TRUE(held) << "no HOLDING status during the fault windows";
  EXPECT_TRUE(resumed) << "no SERVOING status after the fault windows";
}

// The target from given gripper poses (the bench renders the shape it reaches along the
// straight pose path) and from a contour file (contour_file publishes it; the bench draws
// nothing): issue 4's two other target sources. The file holds the bench's projection for
// other poses than the first test's (tests/data/dlo_target_contour.txt says which).
// Final encoder poses against the given target. Measured 2026-12-20, seed 4: stopping at
// 0.75 px (loaded machine) 0.6/0.6 mm and 1.0 deg off on the left, 0.2/0.7 mm and 0.6 deg on
// the right; stopping at 0.88 px (CI clean clone) 2.25 deg on the left. The servo stops
// anywhere below 1 px, and the shape constrains the jaw angles less than the positions: the
// bounds are about twice the worst seen. A target drawn elsewhere is off by up to 15 % of the
// cable length and 30 deg (the bench's draw), far outside them.
constexpr double kFinalPoseTolM = 0.003;
constexpr double kFinalPoseTolRad = 0.087;  // 5 deg

// The bench draws the target with the grippers at the given poses (its truth topic says so,
// exactly), and the servo, which only sees contours, ends with the encoders near those poses.
TEST(DloShapeServo, TargetFromGivenGripperPoses) {
  using pliant::actuation::DualGripperState;
  using pliant::actuation::Planar;
  pliant::testing::TopicProbe<DualGripperState> drawn(82, "truth/dlo/target_grippers", "latched");
  pliant::testing::TopicProbe<DualGripperState> encoders(82, "dlo/gripper_state");
  const Outcome o = run("dlo_shape_servo.xml",
                        {"domain:=82", "seed:=4", kRtf, "target_left:=-0.14 0.03 0.9", "target_right:=0.19 -0.02 -0.3"},
                        "given_poses", 300.0, 420.0);
  expect_converged(o);
  auto expect_pose = [](const Planar& p, double x, double y, double theta, double tol_m, double tol_rad,
                        const char* what) {
    EXPECT_NEAR(p.x(), x, tol_m) << what;
    EXPECT_NEAR(p.y(), y, tol_m) << what;
    EXPECT_NEAR(p.theta(), theta, tol_rad) << what;
  };
  int targets = 0;
  drawn.take_available([&](const DualGripperState& s, const eprosima::fastdds::dds::SampleInfo&) {
    ++targets;
    expect_pose(s.left_pose(), -0.14, 0.03, 0.9, 1e-12, 1e-12, "drawn target, left");
    expect_pose(s.right_pose(), 0.19, -0.02, -0.3, 1e-12, 1e-12, "drawn target, right");
  });
  EXPECT_EQ(targets, 1) << "one latched target";
  DualGripperState last;
  int states = 0;
  encoders.take_available([&](const DualGripperState& s, const eprosima::fastdds::dds::SampleInfo&) {
    last = s;
    ++states;
  });
  ASSERT_GT(states, 0) << "no gripper state seen";
  expect_pose(last.left_pose(), -0.14, 0.03, 0.9, kFinalPoseTolM, kFinalPoseTolRad, "final encoders, left");
  expect_pose(last.right_pose(), 0.19, -0.02, -0.3, kFinalPoseTolM, kFinalPoseTolRad, "final encoders, right");
}

TEST(DloShapeServo, TargetFromAContourFile) {
  using pliant::sensing::Contour2D;
  const std::string file = pliant::testing::source_dir() + "/tests/data/dlo_target_contour.txt";
  // The file's 100 points (after its 4 header lines): every target on dlo/target_contour must
  // be these, resampled to 100 with the same ends; a target the bench drew would not be.
  std::vector<std::pair<double, double>> points;
  {
    std::ifstream in(file);
    std::string line;
    while (std::getline(in, line)) {
      double u = 0, v = 0;
      if (std::sscanf(line.c_str(), "%lf %lf", &u, &v) == 2) points.emplace_back(u, v);
    }
  }
  ASSERT_EQ(points.size(), 100u) << file;
  pliant::testing::TopicProbe<Contour2D> target(83, "dlo/target_contour", "latched");
  const Outcome o = run("dlo_shape_servo_target_file.xml", {"domain:=83", "seed:=1", kRtf, "target_file:=" + file},
                        "file_target", 300.0, 420.0);
  expect_converged(o);
  int targets = 0;
  target.take_available([&](const Contour2D& c, const eprosima::fastdds::dds::SampleInfo&) {
    ++targets;
    ASSERT_EQ(c.points().size(), 100u);
    for (std::size_t i : {std::size_t{0}, std::size_t{99}}) {  // resampling by arc length keeps the ends
      EXPECT_NEAR(c.points()[i].x(), points[i].first, 0.5) << "point " << i;
      EXPECT_NEAR(c.points()[i].y(), points[i].second, 0.5) << "point " << i;
    }
  });
  EXPECT_GE(targets, 1) << "no target contour was published";
}

// Issue 14: the target contour comes from the bench's photograph of the target through the
// same pipeline, never from the bench's projection. On dlo/target_contour: 100 points lying on
// the true target axis (truth/dlo/target_contour_px, within 1.5 px), but shorter by the two
// stretches the jaws hide (2 x 1.5 cm, ~70 px: a projection of the whole axis would not be),
// first point at the true first end. Domain 219 (issue 14's cable range 216-222).
TEST(DloShapeServo, TargetContourIsExtractedFromThePhotograph) {
  using pliant::sensing::Contour2D;
  pliant::testing::TopicProbe<Contour2D> target(219, "dlo/target_contour", "latched");
  pliant::testing::TopicProbe<Contour2D> truth(219, "truth/dlo/target_contour_px", "latched");
  const Outcome o = run("dlo_shape_servo.xml", {"domain:=219", "seed:=2", kRtf}, "photographed_target", 300.0, 420.0);
  expect_converged(o);
  std::vector<Contour2D> targets, truths;
  target.take_available([&](const Contour2D& c, const eprosima::fastdds::dds::SampleInfo&) { targets.push_back(c); });
  truth.take_available([&](const Contour2D& c, const eprosima::fastdds::dds::SampleInfo&) { truths.push_back(c); });
  ASSERT_EQ(targets.size(), 1u) << "one photograph, one target contour";
  ASSERT_EQ(truths.size(), 1u);
  const auto& t = targets[0].points();
  const auto& g = truths[0].points();
  ASSERT_EQ(t.size(), 100u);
  ASSERT_EQ(g.size(), 100u);
  auto to_truth = [&](double x, double y) {  // distance to the true target polyline
    double best = 1e300;
    for (std::size_t i = 0; i + 1 < g.size(); ++i) {
      const double ax = g[i].x(), ay = g[i].y(), bx = g[i + 1].x() - ax, by = g[i + 1].y() - ay;
      const double u = std::clamp(((x - ax) * bx + (y - ay) * by) / std::max(bx * bx + by * by, 1e-12), 0.0, 1.0);
      best = std::min(best, std::hypot(x - ax - u * bx, y - ay - u * by));
    }
    return best;
  };
  for (std::size_t i = 0; i < t.size(); ++i) EXPECT_LE(to_truth(t[i].x(), t[i].y()), 1.5) << "point " << i;
  EXPECT_LT(targets[0].length_px(), truths[0].length_px() - 40.0) << "the jaws hide both ends of the photographed cable";
  EXPECT_GT(targets[0].length_px(), truths[0].length_px() - 110.0);
  const double d_first = std::hypot(t[0].x() - g[0].x(), t[0].y() - g[0].y());
  const double d_last = std::hypot(t[0].x() - g[99].x(), t[0].y() - g[99].y());
  EXPECT_LT(d_first, d_last) << "first point at the left gripper's end";
}

// Issue 14: the chain's length scale and gripper-distance limit are a user's estimate of the
// cable length (cable_length_estimate), not the bench's 0.5 m; the task still converges with
// the estimate 20 % long and 20 % short. Domains 220, 221.
TEST(DloShapeServo, ConvergesWithTheCableLengthEstimate20PercentOff) {
  int domain = 220;
  for (const char* estimate : {"0.6", "0.4"}) {
    SCOPED_TRACE(std::string("cable_length_estimate ") + estimate);
    const Outcome o = run("dlo_shape_servo.xml",
                          {"domain:=" + std::to_string(domain++), "seed:=1", kRtf,
                           std::string("cable_length_estimate:=") + estimate},
                          std::string("length_estimate_") + estimate, 300.0, 420.0);
    expect_converged(o);
    EXPECT_LE(o.at("iterations"), 80.0);
  }
}

}  // namespace

