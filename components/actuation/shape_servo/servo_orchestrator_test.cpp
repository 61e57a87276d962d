// Unit tests of the shape servo's orchestration (servo_orchestrator.hpp), DDS-free: every phase
// and the edge cases the component meets in a deployment — inputs missing or stale (by arrival
// and by stamp), rejected frames, a target that arrives late or is of another feature model,
// the stop, convergence, failure, motion and rest timeouts, and decisions refused on garbage.
#include "actuation/shape_servo/servo_orchestrator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <utility>
#include <vector>

namespace pliant::dlo {
namespace {

using Phase = OrchestratorPhase;

constexpr std::int64_t kMs = 1'000'000;

struct RecordingSink : OrchestratorSink {
  std::vector<Pose6> commands;
  std::vector<OrchestratorStatus> statuses;
  std::vector<std::pair<OrchestratorLog, std::string>> logs;
  void command(const Pose6& v) override { commands.push_back(v); }
  void status(const OrchestratorStatus& s) override { statuses.push_back(s); }
  void log(OrchestratorLog level, const std::string& m) override { logs.emplace_back(level, m); }
  bool logged(const std::string& part) const {
    for (const auto& [level, m] : logs)
      if (m.find(part) != std::string::npos) return true;
    return false;
  }
};

Pose6 start_pose() {
  Pose6 r;
  r << -0.2, 0.0, 0.6, 0.2, 0.0, -0.6;
  return r;
}

// A linear plant s = L r: a known interaction matrix and features that follow the pose.
Eigen::MatrixXd plant_matrix() {
  Eigen::MatrixXd L(6, 6);
  L.setIdentity();
  L *= 1000.0;  // px/m on x, y; px/rad on theta
  L(0, 2) = 50.0;
  return L;
}

OrchestratorOptions options() {
  OrchestratorOptions o;
  o.servo.init_motions = 2;
  o.servo.max_init_motions = 4;
  o.servo.termination_px = 1.0;
  o.settle = 0.15;
  o.rest_timeout = 2.0;
  o.max_age = 0.5;
  return o;
}

// Drives the orchestrator on a deployment clock in ms, with inputs stamped on arrival.
class Rig {
 public:
  explicit Rig(const OrchestratorOptions& o = options()) : orch(o) {}

  void at_ms(std::int64_t t) { now = t * kMs; }
  void later_ms(std::int64_t dt) { now += dt * kMs; }
  void gripper() { orch.observe_gripper_pose(pose, now); }
  /// Features of the current pose; `ase` is the shape error the extractor reports.
  void features(double ase, bool valid = true) {
    FeatureObservation f;
    f.stamp_ns = now;
    f.contour_ok = true;
    f.valid = valid;
    if (valid) f.values = plant_matrix() * pose;
    f.shape_error_px = ase;
    f.reason = valid ? "" : "no model yet";
    orch.observe_features(f, now);
  }
  void rejected_frame(const std::string& why) {
    FeatureObservation f;
    f.stamp_ns = now;
    f.reason = why;
    orch.observe_features(f, now);
  }
  void target(const Pose6& goal, std::uint32_t model_version = 0) {
    FeatureObservation t;
    t.stamp_ns = now;
    t.contour_ok = t.valid = true;
    t.model_version = model_version;
    t.values = plant_matrix() * goal;
    orch.observe_target(t);
  }
  void matrix(bool valid = true) {
    MatrixObservation m;
    m.stamp_ns = now;
    if (valid) m.L = plant_matrix();
    orch.observe_matrix(m);
  }
  /// A camera frame with everything the servo needs to decide at a rest.
  void frame(double ase = 20.0) {
    gripper();
    features(ase);
    matrix();
  }
  void tick(bool stop = false) { orch.tick(now, stop, sink); }
  const Pose6& last_command() const { return sink.commands.back(); }
  /// Moves the plant to where the current motion goes (the bench followed the commands).
  void arrive() { pose = goal; }

  ServoOrchestrator orch;
  RecordingSink sink;
  Pose6 pose = start_pose();
  Pose6 goal = start_pose();
  std::int64_t now = 1000 * kMs;
};

Pose6 target_pose() {
  Pose6 g = start_pose();
  g(0) += 0.01;
  g(4) -= 0.01;
  return g;
}

// Runs the rig from "started" to its first decision (settle passed, fresh frame and matrix).
void decide(Rig& r, double ase = 20.0) {
  r.later_ms(160);
  r.frame(ase);
  r.tick();
}

TEST(ServoOrchestratorOptions, EveryFieldIsChecked) {
  std::string why;
  EXPECT_TRUE(options().IsValid(&why)) << why;
  auto o = options();
  o.servo.gain = 0.0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_EQ(why, "servo options: gain must be in (0, 2]");
  o = options();
  o.motion.time_constant = -1.0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_EQ(why, "motion options: time_constant must be > 0");
  o = options();
  o.settle = -0.1;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_EQ(why, "settle must be >= 0 s");
  o = options();
  o.max_age = 0.0;
  EXPECT_FALSE(o.IsValid(&why));
  o = options();
  o.rest_timeout = NAN;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_THROW(ServoOrchestrator{o}, std::invalid_argument);
}

TEST(ServoOrchestrator, HoldsWithZeroCommandUntilGripperStateAndFeaturesArrive) {
  Rig r;
  r.tick();
  ASSERT_EQ(r.sink.commands.size(), 1u);
  EXPECT_TRUE(r.last_command().isZero(0.0));
  EXPECT_EQ(r.orch.phase(), Phase::kHolding);
  EXPECT_EQ(r.orch.reason(), "gripper state missing or stale (> 0.5 s)");
  ASSERT_EQ(r.sink.statuses.size(), 1u);  // the phase change
  EXPECT_EQ(r.sink.statuses[0].phase, Phase::kHolding);
  r.gripper();
  r.tick();
  EXPECT_EQ(r.orch.reason(), "features missing or stale (> 0.5 s)");
  EXPECT_EQ(r.sink.statuses.size(), 1u) << "a new reason within a hold is not a phase change";
  EXPECT_EQ(r.orch.holds(), 1u) << "one hold, however many ticks and reasons";
}

TEST(ServoOrchestrator, WaitsForTargetThenStartsInitialisingWhenItArrives) {
  Rig r;
  r.gripper();
  r.features(20.0);
  r.tick();
  EXPECT_EQ(r.orch.phase(), Phase::kWaiting);
  EXPECT_EQ(r.orch.reason(), "waiting for target features");
  EXPECT_TRUE(r.last_command().isZero(0.0));
  r.later_ms(10);
  r.target(target_pose());
  r.tick();
  EXPECT_EQ(r.orch.phase(), Phase::kInitialising);
  EXPECT_EQ(r.orch.reason(), "started");
  EXPECT_TRUE(r.last_command().isZero(0.0)) << "at rest until the settle has passed";
  EXPECT_FALSE(r.orch.moving());
}

TEST(ServoOrchestrator, DecidesOnlyAfterSettleWithAFrameAndMatrixOfTheSettledShape) {
  Rig r;
  r.gripper();
  r.features(20.0);
  r.target(target_pose());
  r.tick();  // started: rest since now
  r.later_ms(100);
  r.frame();
  r.tick();
  EXPECT_FALSE(r.orch.moving()) << "settle (0.15 s) not passed";
  r.later_ms(60);
  r.gripper();  // fresh gripper state, but the newest frame predates the end of the settle
  r.tick();
  EXPECT_FALSE(r.orch.moving());
  r.features(20.0);  // a frame of the settled shape, but the matrix has not processed it
  r.tick();
  EXPECT_FALSE(r.orch.moving());
  r.matrix();
  r.tick();
  EXPECT_TRUE(r.orch.moving()) << "first initialisation motion";
  EXPECT_EQ(r.orch.servo().initialisation_motions(), 1);
  EXPECT_EQ(r.orch.rest_timeouts(), 0u);
}

TEST(ServoOrchestrator, InitialisationMotionsThenServoingMovesTowardsTheTarget) {
  Rig r;
  r.gripper();
  r.features(20.0);
  r.target(target_pose());
  r.tick();
  for (int k = 0; k < 2; ++k) {
    decide(r);
    ASSERT_TRUE(r.orch.moving()) << "initialisation motion " << k;
    EXPECT_EQ(r.orch.phase(), Phase::kInitialising);
    r.later_ms(10);
    r.gripper();
    r.features(20.0);
    r.tick();
    EXPECT_FALSE(r.last_command().isZero(0.0)) << "a motion commands velocity";
    r.goal = r.orch.status().increment + r.pose;
    r.arrive();
    r.later_ms(10);
    r.gripper();
    r.features(20.0);
    r.tick();
    EXPECT_TRUE(r.last_command().isZero(0.0)) << "goal reached: zero, at rest";
    EXPECT_FALSE(r.orch.moving());
  }
  decide(r);
  EXPECT_EQ(r.orch.phase(), Phase::kServoing);
  EXPECT_TRUE(r.sink.logged("interaction matrix valid after 2 initialisation motions"));
  ASSERT_TRUE(r.orch.moving());
  // The increment points from the pose reached towards the target (exact L, no saturation
  // needed at this distance: the saturated direction is kept anyway).
  const Pose6 inc = r.orch.status().increment;
  const Pose6 wanted = target_pose() - r.pose;
  EXPECT_GT(inc.normalized().dot(wanted.normalized()), 0.99);
  r.later_ms(10);
  r.gripper();
  r.features(20.0);
  r.tick();
  const Pose6 v = r.last_command();
  EXPECT_GT(v.dot(wanted), 0.0);
  const MotionOptions m;
  EXPECT_LE(std::hypot(v(0), v(1)), m.max_linear_speed + 1e-12);
  EXPECT_LE(std::abs(v(2)), m.max_angular_speed + 1e-12);
  EXPECT_EQ(r.orch.servo().iterations(), 1);
}

TEST(ServoOrchestrator, ConvergesAndStaysLatchedAtZero) {
  Rig r;
  r.gripper();
  r.features(0.5);
  r.target(target_pose());
  r.tick();
  decide(r, 0.5);  // 0.5 px <= 1 px before any motion: done at once
  EXPECT_EQ(r.orch.phase(), Phase::kConverged);
  EXPECT_TRUE(r.sink.logged("CONVERGED after 0 iterations"));
  EXPECT_EQ(r.sink.statuses.back().phase, Phase::kConverged);
  EXPECT_EQ(r.sink.statuses.back().shape_error_px, 0.5);
  const auto statuses = r.sink.statuses.size();
  r.later_ms(10);
  r.tick(/*stop=*/true);
  r.later_ms(1000);  // inputs stale too
  r.tick();
  EXPECT_EQ(r.orch.phase(), Phase::kConverged) << "latched: neither a stop nor stale inputs leave it";
  EXPECT_TRUE(r.last_command().isZero(0.0));
  EXPECT_EQ(r.sink.statuses.size(), statuses);
}

TEST(ServoOrchestrator, FailsWithoutAValidMatrixAfterMaxInitMotionsAndStaysLatched) {
  auto o = options();
  o.servo.init_motions = 1;
  o.servo.max_init_motions = 1;
  Rig r(o);
  r.gripper();
  r.features(20.0);
  r.target(target_pose());
  r.tick();
  r.later_ms(160);
  r.gripper();
  r.features(20.0);
  r.matrix(/*valid=*/false);
  r.tick();
  ASSERT_TRUE(r.orch.moving());
  r.goal = r.pose + r.orch.status().increment;
  r.arrive();
  r.later_ms(10);
  r.gripper();
  r.features(20.0);
  r.tick();  // motion done
  r.later_ms(160);
  r.gripper();
  r.features(20.0);
  r.matrix(/*valid=*/false);
  r.tick();
  EXPECT_EQ(r.orch.phase(), Phase::kFailed);
  EXPECT_EQ(r.orch.reason(), "no valid interaction matrix after 1 initialisation motions");
  EXPECT_TRUE(r.sink.logged("FAILED: no valid interaction matrix"));
  r.later_ms(10);
  r.tick();
  EXPECT_TRUE(r.last_command().isZero(0.0));
}

TEST(ServoOrchestrator, StaleFeaturesDuringAMotionHoldAndCancelItThenReDecide) {
  Rig r;
  r.gripper();
  r.features(20.0);
  r.target(target_pose());
  r.tick();
  decide(r);
  ASSERT_TRUE(r.orch.moving());
  r.later_ms(600);  // > max_age since the last frame and gripper state
  r.tick();
  EXPECT_EQ(r.orch.phase(), Phase::kHolding);
  EXPECT_EQ(r.orch.reason(), "gripper state missing or stale (> 0.5 s)");
  EXPECT_TRUE(r.last_command().isZero(0.0));
  EXPECT_FALSE(r.orch.moving()) << "the motion is cancelled";
  r.gripper();
  r.tick();
  EXPECT_EQ(r.orch.reason(), "features missing or stale (> 0.5 s)");
  r.features(20.0);
  r.tick();
  EXPECT_EQ(r.orch.phase(), Phase::kInitialising) << "hold released: back to the servo's phase";
  EXPECT_EQ(r.orch.reason(), "hold released");
  EXPECT_TRUE(r.sink.logged("hold released"));
  EXPECT_FALSE(r.orch.moving()) << "re-decides from the pose reached after a settle";
  decide(r);
  EXPECT_TRUE(r.orch.moving());
  EXPECT_EQ(r.orch.servo().initialisation_motions(), 2);
}

TEST(ServoOrchestrator, FeaturesStaleByStampHoldEvenWhenTheyArrivedJustNow) {
  Rig r;
  r.gripper();
  FeatureObservation late;
  late.stamp_ns = r.now - 600 * kMs;  // a frame 0.6 s old, delivered now
  late.contour_ok = late.valid = true;
  late.values = plant_matrix() * r.pose;
  r.orch.observe_features(late, r.now);
  r.target(target_pose());
  r.tick();
  EXPECT_EQ(r.orch.phase(), Phase::kHolding);
  EXPECT_EQ(r.orch.reason(), "features missing or stale (> 0.5 s)");
}

TEST(ServoOrchestrator, RejectedFrameHoldsWithTheExtractorsReason) {
  Rig r;
  r.gripper();
  r.rejected_frame("contour rejected: black frame");
  r.target(target_pose());
  r.tick();
  EXPECT_EQ(r.orch.phase(), Phase::kHolding);
  EXPECT_EQ(r.orch.reason(), "contour rejected: black frame");
  EXPECT_TRUE(r.last_command().isZero(0.0));
  EXPECT_TRUE(r.sink.logged("phase HOLDING: contour rejected: black frame"));
}

TEST(ServoOrchestrator, NonFiniteGripperPoseHolds) {
  Rig r;
  r.pose(1) = NAN;
  r.gripper();
  r.features(20.0);
  r.tick();
  EXPECT_EQ(r.orch.phase(), Phase::kHolding);
  EXPECT_EQ(r.orch.reason(), "non-finite gripper pose");
}

TEST(ServoOrchestrator, StopEngagedHoldsAndReleasedResumes) {
  Rig r;
  r.gripper();
  r.features(20.0);
  r.target(target_pose());
  r.tick();
  decide(r);
  ASSERT_TRUE(r.orch.moving());
  r.later_ms(10);
  r.gripper();
  r.features(20.0);
  r.tick(/*stop=*/true);
  EXPECT_EQ(r.orch.phase(), Phase::kHolding);
  EXPECT_EQ(r.orch.reason(), "stop engaged");
  EXPECT_TRUE(r.last_command().isZero(0.0));
  EXPECT_FALSE(r.orch.moving());
  r.later_ms(10);
  r.gripper();
  r.features(20.0);
  r.tick(/*stop=*/false);
  EXPECT_EQ(r.orch.phase(), Phase::kInitialising);
  EXPECT_EQ(r.orch.reason(), "hold released");
}

TEST(ServoOrchestrator, StopBeforeAnyMotionReleasesToWaiting) {
  Rig r;
  r.gripper();
  r.features(20.0);
  r.tick(/*stop=*/true);
  EXPECT_EQ(r.orch.reason(), "stop engaged");
  r.tick();
  EXPECT_EQ(r.orch.phase(), Phase::kWaiting);
}

TEST(ServoOrchestrator, RestTimeoutDecidesWithTheLastMatrix) {
  auto o = options();
  o.servo.init_motions = 0;  // straight to SERVOING
  Rig r(o);
  r.frame();
  r.target(target_pose());
  r.tick();
  ASSERT_EQ(r.orch.phase(), Phase::kServoing);
  r.later_ms(160);
  r.gripper();
  r.features(20.0);  // no matrix for this rest
  r.tick();
  EXPECT_FALSE(r.orch.moving());
  r.later_ms(2000);  // > settle + rest_timeout after the rest began
  r.gripper();
  r.features(20.0);
  r.tick();
  EXPECT_TRUE(r.orch.moving()) << "decided with the matrix of an earlier rest";
  EXPECT_EQ(r.orch.rest_timeouts(), 1u);
  EXPECT_TRUE(r.sink.logged("no interaction matrix for this rest after 2 s"));
}

TEST(ServoOrchestrator, TargetOfAnotherFeatureModelIsRefusedAfterTheRestTimeout) {
  Rig r;
  r.gripper();
  r.features(20.0);
  r.target(target_pose(), /*model_version=*/3);  // features are of model 0
  r.tick();
  EXPECT_EQ(r.orch.phase(), Phase::kInitialising);
  r.later_ms(160);
  r.frame();
  r.tick();
  EXPECT_FALSE(r.orch.moving()) << "waits for a matching target until the rest timeout";
  r.later_ms(2100);
  r.frame();
  r.tick();
  EXPECT_FALSE(r.orch.moving());
  EXPECT_EQ(r.orch.reason(), "no target features for the current feature model");
  EXPECT_EQ(r.orch.holds(), 1u);
  EXPECT_TRUE(r.sink.logged("no decision at this rest (1)"));
}

TEST(ServoOrchestrator, InvalidFeaturesAreRefusedAfterTheRestTimeout) {
  Rig r;
  r.gripper();
  r.features(20.0);
  r.target(target_pose());
  r.tick();
  r.later_ms(2200);
  r.gripper();
  r.features(NAN, /*valid=*/false);
  r.tick();
  EXPECT_FALSE(r.orch.moving());
  EXPECT_EQ(r.orch.reason(), "features not valid: no model yet");
}

TEST(ServoOrchestrator, LearnedFeaturesStillBeingLearnedStartWithoutATargetAndInitialise) {
  Rig r;
  r.gripper();
  FeatureObservation learning;
  learning.stamp_ns = r.now;
  learning.contour_ok = true;
  learning.learned = true;
  learning.valid = false;  // the subspace needs rest samples first
  learning.shape_error_px = NAN;
  r.orch.observe_features(learning, r.now);
  FeatureObservation no_target = learning;  // the target is not expressible yet either
  r.orch.observe_target(no_target);
  r.tick();
  EXPECT_EQ(r.orch.phase(), Phase::kInitialising);
  r.later_ms(160);
  learning.stamp_ns = r.now;
  r.gripper();
  r.orch.observe_features(learning, r.now);
  r.tick();
  EXPECT_TRUE(r.orch.moving()) << "initialisation motions feed the learner";
}

TEST(ServoOrchestrator, GarbageFeatureValuesAreRefusedAndCountedNotExecuted) {
  auto o = options();
  o.servo.init_motions = 0;
  Rig r(o);
  r.frame();
  r.target(target_pose());
  r.tick();
  r.later_ms(160);
  r.gripper();
  FeatureObservation garbage;
  garbage.stamp_ns = r.now;
  garbage.contour_ok = garbage.valid = true;
  garbage.values = Eigen::VectorXd::Constant(6, NAN);
  garbage.shape_error_px = 20.0;
  r.orch.observe_features(garbage, r.now);
  r.matrix();
  r.tick();
  EXPECT_FALSE(r.orch.moving());
  EXPECT_TRUE(r.last_command().isZero(0.0));
  EXPECT_EQ(r.orch.reason().rfind("servo step refused: ", 0), 0u) << r.orch.reason();
  EXPECT_EQ(r.orch.holds(), 1u);
  EXPECT_EQ(r.orch.servo().iterations(), 0);
  // The next good frame after another settle is decided normally.
  decide(r);
  EXPECT_TRUE(r.orch.moving());
}

TEST(ServoOrchestrator, MotionTimesOutOnAPlantThatDoesNotMove) {
  Rig r;
  r.gripper();
  r.features(20.0);
  r.target(target_pose());
  r.tick();
  decide(r);
  ASSERT_TRUE(r.orch.moving());
  const MotionOptions m;
  for (std::int64_t t = 0; t <= static_cast<std::int64_t>(m.timeout * 1000) + 100; t += 100) {
    r.later_ms(100);
    r.gripper();  // the pose never changes
    r.features(20.0);
    r.tick();
  }
  EXPECT_FALSE(r.orch.moving());
  EXPECT_EQ(r.orch.motion_timeouts(), 1u);
  EXPECT_TRUE(r.sink.logged("motion timed out after 10 s"));
}

TEST(ServoOrchestrator, OneCommandPerTickWhateverHappens) {
  Rig r;
  std::size_t ticks = 0;
  r.tick(), ++ticks;                  // holding
  r.gripper();
  r.features(20.0);
  r.tick(), ++ticks;                  // waiting
  r.target(target_pose());
  r.tick(), ++ticks;                  // started
  decide(r), ++ticks;                 // decision
  r.tick(true), ++ticks;              // stop
  EXPECT_EQ(r.sink.commands.size(), ticks);
}

}  // namespace
}  // namespace pliant::dlo
