#include "actuation/needle_steering/batch_eval.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

namespace pliant::needle {
namespace {

constexpr double kPi = 3.14159265358979323846;

TEST(Workspace, TrumpetBoundary) {
  const double kappa = 1.0 / 0.121, arc = 0.30;
  EXPECT_TRUE(in_workspace({0.0, 0.0, 0.15}, kappa, arc));
  EXPECT_FALSE(in_workspace({0.0, 0.0, 0.31}, kappa, arc));  // too deep for the arc budget
  EXPECT_FALSE(in_workspace({0.0, 0.0, -0.01}, kappa, arc));
  // A point on the full-curvature circle is reachable; just inside that circle it is not.
  const double a = 0.9;  // rad along the circle of radius 1/kappa bending towards +x
  const Eigen::Vector3d on((1.0 - std::cos(a)) / kappa, 0.0, std::sin(a) / kappa);
  EXPECT_TRUE(in_workspace(Eigen::Vector3d(on.x() * (1.0 - 1e-6), 0.0, on.z()), kappa, arc));
  EXPECT_FALSE(in_workspace(Eigen::Vector3d(on.x() * 1.01, 0.0, on.z()), kappa, arc));
  // The paper's Fig. 6.17 target (3, 6, 6) cm needs a radius of 7.5 cm < 12.1 cm.
  EXPECT_FALSE(in_workspace({0.03, 0.06, 0.06}, kappa, arc));
  // Every target of the random slab is inside the trumpet (radius >= 13.7 cm).
  EXPECT_TRUE(in_workspace({0.05, 0.05, 0.12}, kappa, arc));
}

TEST(BatchOptions, IsValidNamesTheField) {
  std::string why;
  EXPECT_TRUE(BatchOptions().IsValid(&why)) << why;
  BatchOptions o;
  o.step_length = 0.0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("step_length"), std::string::npos) << why;
  o = BatchOptions();
  o.slab_z_max = 0.3;  // beyond the medium
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("slab_z_max"), std::string::npos) << why;
  o = BatchOptions();
  o.law.k2 = 0.0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("law.k1, k2, k3"), std::string::npos) << why;
  o = BatchOptions();
  o.entry_state[4] = kPi / 2;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("entry_state"), std::string::npos) << why;
  o = BatchOptions();
  o.kappa = -1.0;
  EXPECT_THROW(run_batch(o), std::invalid_argument);
}

TEST(BatchEval, TargetsAreReproducibleAndInTheSlab) {
  BatchOptions o;
  o.num_targets = 500;
  const auto a = sample_targets(o), b = sample_targets(o);
  ASSERT_EQ(a.size(), 500u);
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i], b[i]);
    EXPECT_LE(std::abs(a[i].x()), 0.05);
    EXPECT_LE(std::abs(a[i].y()), 0.05);
    EXPECT_GE(a[i].z(), 0.12);
    EXPECT_LT(a[i].z(), 0.20);
  }
  o.seed += 1;
  EXPECT_NE(sample_targets(o)[0], a[0]);
}

// A few reachable targets, including the slab's corners, are reached within 1 mm by the
// default (nominal) law on the exact model.
TEST(BatchEval, ReachesReachableTargets) {
  const BatchOptions o;
  for (const Eigen::Vector3d& t :
       {Eigen::Vector3d(0.0, 0.0, 0.16), Eigen::Vector3d(0.03, -0.02, 0.14),
        Eigen::Vector3d(0.05, 0.05, 0.12), Eigen::Vector3d(-0.05, 0.05, 0.20),
        Eigen::Vector3d(-0.045, -0.03, 0.125), Eigen::Vector3d(0.0, 0.05, 0.12)}) {
    const TargetResult r = run_target(t, o);
    EXPECT_TRUE(r.in_workspace);
    EXPECT_LT(r.final_error, 1e-3) << t.transpose() << " stopped by " << to_string(r.reason);
    EXPECT_EQ(r.reason, SteeringReason::kClosestApproach);
    // Stopped at the sample nearest to the closest approach: within half a step of it.
    EXPECT_LE(r.final_error, r.min_error + 1e-12);
  }
}

// The paper's Fig. 6.16 point (20, 20, 20) cm from (0, 0, 0, 3, 5, 5 deg) with an arc
// budget long enough is reached too; Fig. 6.17's (3, 6, 6) cm is outside the trumpet and
// the law stops where the error stops decreasing instead of diverging.
TEST(BatchEval, PaperExtremeTargets) {
  BatchOptions o;
  const double deg = kPi / 180.0;
  o.entry_state << 0.0, 0.0, 0.0, 3 * deg, 5 * deg, 5 * deg;
  o.law.max_arc_length = 0.6;
  const TargetResult far = run_target({0.20, 0.20, 0.20}, o);
  EXPECT_TRUE(far.in_workspace);
  EXPECT_LT(far.final_error, 1e-3);
  const TargetResult near = run_target({0.03, 0.06, 0.06}, o);
  EXPECT_FALSE(near.in_workspace);
  EXPECT_GT(near.final_error, 1e-2);
  EXPECT_LT(near.final_error, (Eigen::Vector3d(0.03, 0.06, 0.06)).norm());
  EXPECT_TRUE(std::isfinite(near.final_error));
}

// Pinned robustness case. With moderate gains (poles -20, -10 (zeta 0.5) /m) and the true
// curvature 15 % above the controller's, the nominal law misses this target, which needs
// the bevel turned by ~150 deg before the needle bends the right way; the robust outer
// loop reaches it. (With the default, faster gains both reach it: see README.md.)
TEST(BatchEval, RobustBeatsNominalUnderCurvatureError) {
  BatchOptions o;
  o.law.set_poles(20.0, 10.0, 0.5);
  o.kappa_true_scale = 1.15;
  o.law.kappa_uncertainty = 0.15;
  const Eigen::Vector3d target(-0.045, 0.030, 0.125);
  o.law.robust = false;
  const TargetResult nominal = run_target(target, o);
  o.law.robust = true;
  const TargetResult robust = run_target(target, o);
  EXPECT_GT(nominal.final_error, 5e-3);
  EXPECT_LT(robust.final_error, 1e-3);
  EXPECT_EQ(robust.reason, SteeringReason::kClosestApproach);
}

// The experiment of Fig. 6.15 on a subset: every target within 1 mm. The full 1500-target
// run is needle_batch_eval (README.md has its figures).
TEST(BatchEval, RandomSlabSubset) {
  BatchOptions o;
  o.num_targets = 150;
  const BatchResult r = run_batch(o);
  EXPECT_EQ(r.reachable.count + r.unreachable.count, 150);
  EXPECT_EQ(r.unreachable.count, 0);
  EXPECT_EQ(r.reachable.within_tolerance, r.reachable.count);
  // Stop quantisation: the error at the nearest 0.5 mm sample is at most ~0.25 mm.
  EXPECT_LT(r.reachable.max, 0.26e-3);
  EXPECT_LT(r.reachable.mean, 0.2e-3);
  int reasons = 0;
  for (int k = 0; k < kNumSteeringReasons; ++k) reasons += r.reason_counts[k];
  EXPECT_EQ(reasons, 150);
}

TEST(BatchEval, ErrorStats) {
  const ErrorStats s = error_stats({0.5e-3, 2e-3, 0.1e-3, 0.3e-3}, 1e-3);
  EXPECT_EQ(s.count, 4);
  EXPECT_EQ(s.within_tolerance, 3);
  EXPECT_DOUBLE_EQ(s.share_within, 0.75);
  EXPECT_NEAR(s.mean, 0.725e-3, 1e-15);
  EXPECT_NEAR(s.median, 0.4e-3, 1e-15);
  EXPECT_DOUBLE_EQ(s.max, 2e-3);
  EXPECT_EQ(error_stats({}, 1e-3).count, 0);
}

}  // namespace
}  // namespace pliant::needle
