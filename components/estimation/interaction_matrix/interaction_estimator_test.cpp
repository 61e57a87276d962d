// Unit tests of the receding-window interaction-matrix estimator (eqs. 4.8-4.11), the
// Broyden baseline, rest detection and pair formation.
#include "estimation/interaction_matrix/interaction_estimator.hpp"
#include "estimation/interaction_matrix/rest_pairs.hpp"
#include "estimation/interaction_matrix/synthetic_plant.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <utility>
#include <vector>

namespace pliant::dlo {
namespace {

Vector6 random_motion(std::mt19937& rng, double lin = 0.025, double ang = 0.087) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Vector6 d;
  d << lin * u(rng), lin * u(rng), ang * u(rng), lin * u(rng), lin * u(rng), ang * u(rng);
  return d;
}

TEST(InteractionEstimatorTest, RecoversKnownConstantJacobianExactly) {
  std::mt19937 rng(1);
  const int m = 18;  // 4N+2 with N = 4
  const Eigen::MatrixXd L_true = Eigen::MatrixXd::Random(m, 6) * 3000.0;  // px/m, px/rad
  InteractionOptions o;
  o.window = 10;
  o.length_scale = 0.5;
  InteractionEstimator est(o);
  for (int k = 0; k < 5; ++k) {
    const Vector6 dr = random_motion(rng);
    EXPECT_TRUE(est.add_pair(L_true * dr, dr).accepted);
    EXPECT_FALSE(est.valid()) << "no estimate before 6 pairs";
    EXPECT_EQ(est.mode(), EstimatorMode::kInitialising);
  }
  for (int k = 5; k < 30; ++k) {
    const Vector6 dr = random_motion(rng);
    const PairUpdate u = est.add_pair(L_true * dr, dr);
    ASSERT_TRUE(u.accepted);
    if (k > 5) {
      ASSERT_TRUE(u.predicted);
      EXPECT_LT(u.prediction_error, 1e-8 * (L_true * dr).norm());
    }
    ASSERT_TRUE(est.valid());
    EXPECT_EQ(est.mode(), EstimatorMode::kRecedingWindow);
    EXPECT_LT((est.L() - L_true).cwiseAbs().maxCoeff(), 1e-8 * L_true.cwiseAbs().maxCoeff());
  }
  EXPECT_EQ(est.window_size(), 10);
  EXPECT_EQ(est.rows(), m);
  EXPECT_GT(est.window_condition_number(), 1.0);
  EXPECT_TRUE(std::isfinite(est.condition_number()));
  // Scaled-units estimate: L~ = L D, D = diag(l, l, 1, l, l, 1).
  EXPECT_NEAR(est.L_scaled()(3, 0), L_true(3, 0) * 0.5, 1e-6);
  EXPECT_NEAR(est.L_scaled()(3, 2), L_true(3, 2), 1e-6);
}

// The last `window` pairs never rotate the right gripper: the rank test fails on them.
void feed_deficient(InteractionEstimator& est, const Eigen::MatrixXd& L_true, std::mt19937& rng, int exciting,
                    int deficient) {
  for (int k = 0; k < exciting; ++k) {
    const Vector6 dr = random_motion(rng);
    est.add_pair(L_true * dr, dr);
  }
  for (int k = 0; k < deficient; ++k) {
    Vector6 dr = random_motion(rng);
    dr(5) = 0.0;
    est.add_pair(L_true * dr, dr);
  }
}

TEST(InteractionEstimatorTest, RankDeficientWindowIsExtended) {
  std::mt19937 rng(2);
  const Eigen::MatrixXd L_true = Eigen::MatrixXd::Random(10, 6) * 1000.0;
  InteractionOptions o;
  o.deficiency = InteractionOptions::Deficiency::kExtend;
  InteractionEstimator est(o);
  feed_deficient(est, L_true, rng, 8, 10);
  ASSERT_TRUE(est.valid());
  EXPECT_EQ(est.mode(), EstimatorMode::kWindowExtended);
  EXPECT_GT(est.window_size(), 10);
  EXPECT_NE(est.reason().find("window extended"), std::string::npos) << est.reason();
  EXPECT_LT((est.L() - L_true).cwiseAbs().maxCoeff(), 1e-7 * L_true.cwiseAbs().maxCoeff());
}

TEST(InteractionEstimatorTest, RankDeficientWindowWithTikhonov) {
  std::mt19937 rng(3);
  const Eigen::MatrixXd L_true = Eigen::MatrixXd::Random(10, 6) * 1000.0;
  InteractionOptions o;
  o.deficiency = InteractionOptions::Deficiency::kTikhonov;
  o.tikhonov = 1e-6;
  InteractionEstimator est(o);
  feed_deficient(est, L_true, rng, 8, 10);
  ASSERT_TRUE(est.valid());
  EXPECT_EQ(est.mode(), EstimatorMode::kTikhonov);
  EXPECT_EQ(est.window_size(), 10);
  EXPECT_DOUBLE_EQ(est.regularisation(), 1e-6);
  // Excited columns are recovered (up to the tiny bias of lambda); the never-excited column is
  // driven to zero (eq. 4.11 shrinks towards 0), not to garbage.
  const Eigen::MatrixXd L = est.L();
  EXPECT_LT((L.leftCols(5) - L_true.leftCols(5)).cwiseAbs().maxCoeff(), 1e-3 * L_true.cwiseAbs().maxCoeff());
  EXPECT_LT(L.col(5).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_TRUE(std::isinf(est.window_condition_number()) || est.window_condition_number() > 1e6);
}

TEST(InteractionEstimatorTest, RankDeficientEverywhereKeepsPreviousOrStaysInvalid) {
  std::mt19937 rng(4);
  const Eigen::MatrixXd L_true = Eigen::MatrixXd::Random(6, 6) * 1000.0;
  InteractionOptions o;
  o.deficiency = InteractionOptions::Deficiency::kExtend;
  {
    InteractionEstimator est(o);
    feed_deficient(est, L_true, rng, 0, 20);  // theta2 never moves
    EXPECT_FALSE(est.valid());
    EXPECT_NE(est.reason().find("rank test failed"), std::string::npos) << est.reason();
  }
  {
    // Default (extend then Tikhonov) with no exciting history at all: Tikhonov estimate.
    InteractionEstimator est;
    feed_deficient(est, L_true, rng, 0, 20);
    EXPECT_TRUE(est.valid());
    EXPECT_EQ(est.mode(), EstimatorMode::kTikhonov);
    EXPECT_EQ(est.window_size(), 20);
  }
  // Zero / non-finite motions are refused, not used.
  InteractionEstimator est;
  EXPECT_FALSE(est.add_pair(Eigen::VectorXd::Ones(6), Vector6::Zero()).accepted);
  Vector6 nan = Vector6::Ones();
  nan(2) = NAN;
  EXPECT_FALSE(est.add_pair(Eigen::VectorXd::Ones(6), nan).accepted);
  EXPECT_TRUE(est.add_pair(Eigen::VectorXd::Ones(6), Vector6::Ones() * 0.01).accepted);
  EXPECT_THROW(est.add_pair(Eigen::VectorXd::Ones(7), Vector6::Ones() * 0.01), std::invalid_argument);
  InteractionOptions bad;
  bad.window = 5;
  EXPECT_THROW(InteractionEstimator{bad}, std::invalid_argument);
}

TEST(InteractionEstimatorTest, RemapExpressesWindowInNewBasis) {
  std::mt19937 rng(5);
  const Eigen::MatrixXd L_true = Eigen::MatrixXd::Random(4, 6) * 100.0;
  InteractionEstimator est;
  for (int k = 0; k < 12; ++k) {
    const Vector6 dr = random_motion(rng);
    est.add_pair(L_true * dr, dr);
  }
  const Eigen::MatrixXd T = Eigen::MatrixXd::Random(5, 4);  // new model: 5 features
  est.remap(T);
  EXPECT_EQ(est.rows(), 5);
  EXPECT_LT((est.L() - T * L_true).cwiseAbs().maxCoeff(), 1e-8);
  const Vector6 dr = random_motion(rng);
  const PairUpdate u = est.add_pair(T * L_true * dr, dr);
  ASSERT_TRUE(u.predicted);
  EXPECT_LT(u.prediction_error, 1e-8);
  EXPECT_LT((est.L() - T * L_true).cwiseAbs().maxCoeff(), 1e-8);
  EXPECT_THROW(est.remap(Eigen::MatrixXd::Ones(3, 4)), std::invalid_argument);
}

TEST(InteractionEstimatorTest, BroydenStartsFromTheWindowAndUpdatesRankOne) {
  std::mt19937 rng(6);
  const Eigen::MatrixXd L_true = Eigen::MatrixXd::Random(8, 6) * 100.0;
  InteractionOptions o;
  o.method = InteractionOptions::Method::kBroyden;
  o.broyden_beta = 0.5;
  InteractionEstimator est(o);
  for (int k = 0; k < 10; ++k) {
    const Vector6 dr = random_motion(rng);
    est.add_pair(L_true * dr, dr);
  }
  EXPECT_EQ(est.mode(), EstimatorMode::kRecedingWindow);  // first window = the initialisation
  const Eigen::MatrixXd L0 = est.L_scaled();
  // A pair inconsistent with L: Broyden moves L by beta * residual along dr only.
  const Vector6 dr = random_motion(rng);
  Eigen::VectorXd ds = L_true * dr;
  ds(0) += 10.0;
  est.add_pair(ds, dr);
  EXPECT_EQ(est.mode(), EstimatorMode::kBroyden);
  const Vector6 drs = est.scale(dr);
  const Eigen::MatrixXd expected = L0 + 0.5 * (ds - L0 * drs) * drs.transpose() / drs.squaredNorm();
  EXPECT_LT((est.L_scaled() - expected).cwiseAbs().maxCoeff(), 1e-9);
  // Secant condition with beta = 1 would be exact; with 0.5 half the residual remains.
  EXPECT_NEAR((est.L_scaled() * drs - ds)(0), -5.0, 1e-8);
}

TEST(RestPairsTest, RestNeedsStationaryStateSettleAndCoverage) {
  RestOptions o;
  o.settle_s = 0.1;
  RestDetector rd(o);
  Vector6 p = Vector6::Zero();
  p(3) = 0.4;
  const std::int64_t ms = 1000000;
  EXPECT_FALSE(rd.rest_pose_at(0));
  for (int k = 0; k <= 10; ++k) {  // moving until t = 100 ms
    p(0) = 0.001 * k;
    rd.add_state(k * 10 * ms, p);
  }
  EXPECT_FALSE(rd.rest_pose_at(100 * ms));
  for (int k = 11; k <= 30; ++k) rd.add_state(k * 10 * ms, p);  // still until 300 ms
  EXPECT_FALSE(rd.rest_pose_at(150 * ms));   // not settled (moved at 100 ms)
  EXPECT_TRUE(rd.rest_pose_at(200 * ms));    // settled
  EXPECT_TRUE(rd.rest_pose_at(300 * ms));
  EXPECT_FALSE(rd.rest_pose_at(320 * ms));   // newer than the state: not covered
  EXPECT_NEAR((*rd.rest_pose_at(250 * ms))(0), 0.01, 1e-12);
  Vector6 bad = p;
  bad(1) = NAN;
  EXPECT_FALSE(rd.add_state(310 * ms, bad));
  EXPECT_FALSE(rd.rest_pose_at(300 * ms));
  EXPECT_NEAR(wrap_angle(3 * M_PI), M_PI, 1e-12);
  Vector6 a = Vector6::Zero(), b = Vector6::Zero();
  a(2) = 3.1;
  b(2) = -3.1;
  EXPECT_NEAR(pose_difference(b, a)(2), 2 * M_PI - 6.2, 1e-12);
}

// A frame that arrives before the gripper state covering it waits and is judged when that
// state comes, in arrival order; the verdict is the same as with the state first. (The
// bench's camera fires 1 ns ahead of the state of the same instant: on the lockstep clock the
// frame's features always came first and no rest sample was ever seen.)
TEST(RestPairsTest, FramesWaitForTheCoveringStateWhicheverArrivesFirst) {
  const std::int64_t ms = 1000000;
  Vector6 p = Vector6::Zero();
  RestDetector rd;  // settle 0.1 s, stamp tolerance 1 ms
  for (int k = 0; k <= 20; ++k) rd.add_state(k * 10 * ms, p);  // still from 0 to 200 ms
  AwaitCoverage<int> waiting(3);
  std::vector<std::pair<int, bool>> judged;  // (frame, rest?)
  const auto judge = [&](std::int64_t stamp) {
    return [&, stamp](const int& frame) { judged.emplace_back(frame, rd.rest_pose_at(stamp).has_value()); };
  };
  EXPECT_TRUE(rd.covers(200 * ms + ms));
  EXPECT_FALSE(rd.covers(200 * ms + ms + 1));
  waiting.offer(190 * ms, 1, rd, judge(190 * ms));          // covered: judged at once
  ASSERT_EQ(judged.size(), 1u);
  EXPECT_TRUE(judged[0].second);
  const std::int64_t t2 = 230 * ms - 1, t3 = 260 * ms - 2;   // the camera's 29 999 999 ns period
  waiting.offer(t2, 2, rd, judge(t2));                      // its state (230 ms) is not there yet
  waiting.offer(t3, 3, rd, judge(t3));
  EXPECT_EQ(waiting.waiting(), 2u);
  EXPECT_FALSE(rd.rest_pose_at(t2));                        // judged now it would not be rest
  rd.add_state(210 * ms, p);
  waiting.release(rd, [&](const int& f) { judged.emplace_back(f, rd.rest_pose_at(f == 2 ? t2 : t3).has_value()); });
  EXPECT_EQ(judged.size(), 1u);                             // 210 ms covers neither
  rd.add_state(220 * ms, p);
  rd.add_state(230 * ms, p);
  waiting.release(rd, [&](const int& f) { judged.emplace_back(f, rd.rest_pose_at(f == 2 ? t2 : t3).has_value()); });
  ASSERT_EQ(judged.size(), 2u);
  EXPECT_EQ(judged[1], std::make_pair(2, true));
  EXPECT_EQ(waiting.waiting(), 1u);                         // 3 waits for 260 ms
  // A later frame queues behind it even if covered (arrival order is kept), and without any
  // state the queue drops its oldest beyond capacity, counted.
  EXPECT_EQ(waiting.offer(225 * ms, 4, rd, judge(225 * ms)), 0u);
  EXPECT_EQ(waiting.offer(300 * ms, 5, rd, judge(300 * ms)), 0u);
  EXPECT_EQ(waiting.offer(310 * ms, 6, rd, judge(310 * ms)), 1u);
  EXPECT_EQ(waiting.dropped(), 1u);
  EXPECT_EQ(waiting.waiting(), 3u);
  std::vector<int> order;
  rd.add_state(400 * ms, p);
  waiting.release(rd, [&](const int& f) { order.push_back(f); });
  EXPECT_EQ(order, (std::vector<int>{4, 5, 6}));            // 3 was the oldest: dropped
  EXPECT_EQ(waiting.waiting(), 0u);
}

TEST(RestPairsTest, PairsBetweenRestsAndModelChanges) {
  InteractionEstimator est;
  PairTracker pt;
  Eigen::VectorXd s0 = Eigen::VectorXd::Zero(3), s1 = Eigen::VectorXd::Ones(3);
  Vector6 r0 = Vector6::Zero(), r1 = Vector6::Zero();
  r1(0) = 0.01;
  EXPECT_EQ(pt.on_model(0, 0, {}, &est), PairTracker::ModelAction::kSame);
  EXPECT_FALSE(pt.on_rest(s0, r0, 10, est));  // reference
  EXPECT_EQ(pt.reference_stamp_ns(), 10);
  EXPECT_FALSE(pt.on_rest(s0, r0, 20, est));  // same rest
  EXPECT_EQ(pt.reference_stamp_ns(), 20);
  auto p = pt.on_rest(s1, r1, 30, est);
  ASSERT_TRUE(p);
  EXPECT_EQ(p->ds, s1 - s0);
  EXPECT_EQ(p->dr, r1 - r0);
  EXPECT_EQ(pt.last_pair_stamp_ns(), 30);
  // New model with a consistent transition: remapped, reference dropped.
  est.add_pair(p->ds, p->dr);
  EXPECT_EQ(pt.on_model(1, 0, Eigen::MatrixXd::Identity(2, 3), &est), PairTracker::ModelAction::kRemapped);
  EXPECT_EQ(est.rows(), 2);
  EXPECT_FALSE(pt.has_reference());
  // A jump over a version: reset.
  std::string why;
  EXPECT_EQ(pt.on_model(3, 2, Eigen::MatrixXd::Identity(2, 2), &est, &why), PairTracker::ModelAction::kReset);
  EXPECT_EQ(est.rows(), 0);
  EXPECT_NE(why.find("reset"), std::string::npos);
}

TEST(SyntheticPlantTest, ContourIsOrderedEquallySpacedAndNonlinear) {
  SyntheticPlant plant;
  Vector6 r;
  r << 0.0, 0.0, 0.3, 0.4, 0.0, -0.3;
  const auto C = plant.contour(r);
  ASSERT_EQ(C.rows(), 100);
  const Eigen::VectorXd seg = (C.bottomRows(99) - C.topRows(99)).rowwise().norm();
  EXPECT_LT(seg.maxCoeff() - seg.minCoeff(), 0.02 * seg.mean());
  EXPECT_NEAR(C(0, 0), plant.u0, 1e-9);
  // Nonlinear: the Jacobian changes by about 1.2 % of its norm over a 5 deg rotation.
  Vector6 r2 = r;
  r2(2) += 0.087;
  const Eigen::MatrixXd J1 = plant.contour_jacobian(r), J2 = plant.contour_jacobian(r2);
  EXPECT_GT((J1 - J2).norm(), 0.008 * J1.norm());
}

}  // namespace
}  // namespace pliant::dlo
