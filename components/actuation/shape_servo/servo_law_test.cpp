// Unit tests of the shape servo (eqs. 4.12-4.13), the motion executor and the library-level
// closed loop on linear and nonlinear synthetic plants.
#include "actuation/shape_servo/loop_sim.hpp"
#include "actuation/shape_servo/servo_law.hpp"
#include "estimation/interaction_matrix/rest_pairs.hpp"
#include "estimation/interaction_matrix/synthetic_plant.hpp"

#include <gtest/gtest.h>

#include <Eigen/SVD>

#include <cmath>
#include <random>

namespace pliant::dlo {
namespace {

Pose6 start_pose() {
  Pose6 r;
  r << -0.2, 0.0, 0.6, 0.2, 0.0, -0.6;  // 0.4 m apart, cable of ~0.5 m sagging up
  return r;
}

double scaled_norm(Pose6 v, double l) {
  for (int c : {0, 1, 3, 4}) v(c) /= l;
  return v.norm();
}

TEST(ServoIncrementTest, PseudoInverseGainAndSaturation) {
  std::mt19937 rng(1);
  const Eigen::MatrixXd L = Eigen::MatrixXd::Random(18, 6) * 2000.0;
  ShapeServoOptions o;
  o.length_scale = 0.5;
  o.r_max = 1e9;  // no saturation
  Pose6 dr_true;
  dr_true << 0.004, -0.002, 0.01, 0.003, 0.001, -0.02;
  const Eigen::VectorXd e = L * dr_true;
  bool sat = true;
  EXPECT_LT((servo_increment(L, e, o, &sat) - dr_true).norm(), 1e-10);
  EXPECT_FALSE(sat);
  o.gain = 0.5;
  EXPECT_LT((servo_increment(L, e, o) - 0.5 * dr_true).norm(), 1e-10);
  // Saturation (eq. 4.13): direction kept, scaled norm = r_max.
  o.gain = 1.0;
  o.r_max = 0.01;
  const Pose6 d = servo_increment(L, e, o, &sat);
  EXPECT_TRUE(sat);
  EXPECT_NEAR(scaled_norm(d, 0.5), 0.01, 1e-12);
  EXPECT_NEAR(d.normalized().dot(dr_true.normalized()), 1.0, 1e-9);
  // An almost rank-deficient L: the weak direction is truncated, not amplified.
  Eigen::MatrixXd Lw = L;
  Lw.col(5) = Lw.col(4) * (1.0 + 1e-9);
  o.r_max = 1e9;
  const Pose6 dw = servo_increment(Lw, e, o);
  EXPECT_LT(dw.norm(), 10.0 * dr_true.norm());
  EXPECT_THROW(servo_increment(L, Eigen::VectorXd::Ones(17), o), std::invalid_argument);
  Eigen::VectorXd en = e;
  en(0) = NAN;
  EXPECT_THROW(servo_increment(L, en, o), std::invalid_argument);
}

TEST(MotionExecutorTest, ReachesGoalWithinSpeedLimits) {
  MotionOptions mo;
  mo.max_linear_speed = 0.05;
  mo.max_angular_speed = 0.5;
  mo.done_fraction = 0.0;
  MotionExecutor ex(mo);
  Pose6 pose = start_pose();
  Pose6 inc;
  inc << 0.03, -0.01, 0.2, -0.02, 0.0, -0.1;
  const Pose6 goal = pose + inc;
  ex.start(pose, inc, 0.0);
  const double dt = 0.01;
  double t = 0;
  int ticks = 0;
  while (ex.active() && ticks < 10000) {
    const Pose6 v = ex.velocity(pose, t);
    for (int g = 0; g < 2; ++g) {
      EXPECT_LE(std::hypot(v(3 * g), v(3 * g + 1)), 0.05 + 1e-12);
      EXPECT_LE(std::abs(v(3 * g + 2)), 0.5 + 1e-12);
    }
    pose += v * dt;
    t += dt;
    ++ticks;
  }
  EXPECT_FALSE(ex.active());
  EXPECT_FALSE(ex.timed_out());
  EXPECT_LT((pose - goal).cwiseAbs().maxCoeff(), 1e-4);
  EXPECT_LT(t, 3.0);
  // A stuck plant times out and commands zero.
  MotionOptions to = mo;
  to.timeout = 0.5;
  MotionExecutor stuck(to);
  stuck.start(pose, inc, 0.0);
  EXPECT_GT(stuck.velocity(pose, 0.1).norm(), 0.0);
  EXPECT_EQ(stuck.velocity(pose, 0.6), Pose6::Zero());
  EXPECT_TRUE(stuck.timed_out());
}

TEST(ShapeServoTest, InitialisationMotionsStayInTheBoxAroundStart) {
  ShapeServoOptions o;
  o.length_scale = 0.5;
  ShapeServo servo(o);
  Pose6 pose = start_pose();
  servo.reset(pose);
  const Eigen::VectorXd none;
  for (int k = 0; k < 10; ++k) {
    const ServoStep st = servo.step(pose, none, none, 50.0, Eigen::MatrixXd());
    ASSERT_EQ(st.phase, ServoPhase::kInitialising);
    pose += st.increment;
    const Pose6 off = pose - start_pose();
    for (int c : {0, 1, 3, 4}) EXPECT_LE(std::abs(off(c)), 0.05 * 0.5 + 1e-12);
    for (int c : {2, 5}) EXPECT_LE(std::abs(off(c)), 5.0 * M_PI / 180.0 + 1e-12);
  }
  EXPECT_EQ(servo.initialisation_motions(), 10);
  // No valid L after 10: more random motions, then FAILED at max_init_motions.
  for (int k = 10; k < 30; ++k) EXPECT_EQ(servo.step(pose, none, none, 50.0, {}).phase, ServoPhase::kInitialising);
  const ServoStep f = servo.step(pose, none, none, 50.0, {});
  EXPECT_EQ(f.phase, ServoPhase::kFailed);
  EXPECT_NE(f.reason.find("no valid interaction matrix"), std::string::npos);
}

// Linear plant: contour = c0 + J (r - r0), J the synthetic plant's Jacobian at r0.
struct LinearPlant {
  SyntheticPlant base;
  Pose6 r0 = start_pose();
  Eigen::VectorXd c0;
  Eigen::MatrixXd J;
  LinearPlant() : c0(stack(base.contour(r0))), J(base.contour_jacobian(r0)) {}
  Contour operator()(const Pose6& r) const { return unstack(c0 + J * pose_difference(r, r0)); }
};

TEST(ShapeServoTest, ConvergesOnLinearPlantAndRespectsSaturation) {
  LinearPlant plant;
  Pose6 goal = start_pose();
  goal << -0.17, 0.04, 0.9, 0.21, -0.03, -0.3;
  const Contour target = plant(goal);
  for (double r_max : {1.0, 0.02}) {
    LoopConfig cfg;
    cfg.fourier.order = 4;
    cfg.interaction.length_scale = 0.5;
    cfg.servo.length_scale = 0.5;
    cfg.servo.r_max = r_max;
    cfg.servo.max_iterations = 100;
    const LoopResult res = run_loop([&](const Pose6& r) { return plant(r); }, start_pose(), target, cfg);
    ASSERT_TRUE(res.converged) << "r_max " << r_max << ": " << res.reason;
    EXPECT_LE(res.final_ase_px, 1.0);
    EXPECT_EQ(res.init_motions, 10);
    // Exact linear plant: the estimate is exact, the prediction error is rounding only.
    for (double e : res.prediction_error[0]) EXPECT_LT(e, 1e-6);
    if (r_max == 1.0) {
      EXPECT_LE(res.iterations, 2);
    } else {
      // Distance to go (scaled) / r_max iterations, saturated all but the last.
      const Pose6 d = pose_difference(goal, start_pose());
      const int expected = static_cast<int>(std::ceil(scaled_norm(d, 0.5) / r_max));
      EXPECT_GE(res.iterations, expected - 1);
      EXPECT_LE(res.iterations, expected + 2);
    }
  }
}

TEST(ShapeServoTest, SaturationBoundsEveryIncrement) {
  LinearPlant plant;
  ShapeServoOptions o;
  o.length_scale = 0.5;
  o.r_max = 0.015;
  o.init_motions = 0;
  ShapeServo servo(o);
  Pose6 pose = start_pose(), goal = start_pose();
  goal(0) += 0.06;
  goal(5) += 0.4;
  servo.reset(pose);
  FourierFeatures ff({4, 1e-8});
  const Eigen::VectorXd s_star = ff.fit(plant(goal)).s;
  // True feature Jacobian of the linear plant: L = F^+ J (features are linear in the contour).
  Eigen::MatrixXd L(18, 6);
  for (int c = 0; c < 6; ++c) {
    Pose6 h = Pose6::Zero();
    h(c) = 1e-3;
    L.col(c) = (ff.fit(plant(pose + h)).s - ff.fit(plant(pose)).s) / 1e-3;
  }
  int steps = 0;
  while (servo.phase() != ServoPhase::kConverged && steps < 200) {
    const Contour c = plant(pose);
    const ServoStep st = servo.step(pose, ff.fit(c).s, s_star, average_shape_error(c, plant(goal)), L);
    EXPECT_LE(scaled_norm(st.increment, 0.5), 0.015 + 1e-12);
    pose += st.increment;
    ++steps;
  }
  EXPECT_EQ(servo.phase(), ServoPhase::kConverged);
  EXPECT_GT(steps, 10);
}

TEST(ShapeServoTest, GripperDistanceLimitShortensSteps) {
  ShapeServoOptions o;
  o.length_scale = 0.5;
  o.init_motions = 0;
  o.r_max = 1.0;
  o.max_gripper_distance = 0.45;
  ShapeServo servo(o);
  const Pose6 pose = start_pose();  // 0.4 m apart
  servo.reset(pose);
  Eigen::MatrixXd L = Eigen::MatrixXd::Identity(6, 6) * 1000.0;
  Eigen::VectorXd s = Eigen::VectorXd::Zero(6), s_star = Eigen::VectorXd::Zero(6);
  s_star(3) = 1000.0 * 0.2;  // asks the right gripper 0.2 m further away
  const ServoStep st = servo.step(pose, s, s_star, 10.0, L);
  EXPECT_TRUE(st.saturated);
  const Pose6 g = pose + st.increment;
  EXPECT_LE(std::hypot(g(3) - g(0), g(4) - g(1)), 0.45);
  EXPECT_GT(st.increment(3), 0.0);
}

TEST(ShapeServoTest, ConvergesOnNonlinearPlantFromLargeDisplacements) {
  // The ch. 4.4 simulation protocol on the synthetic plant: targets from gripper poses displaced
  // within +-15 % of the length and +-30 deg; Fourier (N = 4) and learned features.
  SyntheticPlant plant;
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (FeatureKind kind : {FeatureKind::kFourier, FeatureKind::kLearned}) {
    int converged = 0;
    for (int trial = 0; trial < 6; ++trial) {
      Pose6 goal = start_pose();
      for (int c : {0, 1, 3, 4}) goal(c) += 0.15 * 0.5 * u(rng);
      for (int c : {2, 5}) goal(c) += (30.0 * M_PI / 180.0) * u(rng);
      LoopConfig cfg;
      cfg.features = kind;
      cfg.fourier.order = 4;
      cfg.fourier.orthonormal = true;  // README section 2: raw coefficients are noise-dominated at N = 4
      cfg.learned.length_scale = 0.5;
      cfg.interaction.length_scale = 0.5;
      cfg.servo.length_scale = 0.5;
      cfg.servo.r_max = 0.05;
      cfg.servo.max_iterations = 150;
      cfg.noise_px = 0.2;
      const LoopResult res =
          run_loop([&](const Pose6& r) { return plant.contour(r); }, start_pose(), plant.contour(goal), cfg);
      EXPECT_TRUE(res.converged) << (kind == FeatureKind::kFourier ? "fourier" : "learned") << " trial " << trial
                                 << ": " << res.reason << " final ASE " << res.final_ase_px;
      converged += res.converged;
    }
    EXPECT_EQ(converged, 6);
  }
}

}  // namespace
}  // namespace pliant::dlo
