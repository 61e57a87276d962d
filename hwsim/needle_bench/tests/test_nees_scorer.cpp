// NeesScorer: truth interpolated to the estimate's stamp, angles wrapped, NEES against P.
#include "hwsim/needle_bench/nees_scorer.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace pliant::hwsim {
namespace {

using State = NeesScorer::State;
using Covariance = NeesScorer::Covariance;

State truth_at(double t) {
  State q;
  // gamma unwrapped across +pi, as the bench publishes it while the bevel spins.
  q << 0.001 * t, -0.002 * t, 0.01 + 0.001 * t, 0.1, -0.05, 3.0 + 2.0 * t;
  return q;
}

TEST(NeesScorer, InterpolatesTruthAndWeighsTheErrorByTheCovariance) {
  NeesScorer s;
  for (int k = 0; k <= 10; ++k) s.add_truth(0.02 * k, truth_at(0.02 * k));
  const Covariance P = (State() << 1e-6, 4e-6, 1e-6, 1e-4, 1e-4, 1e-2).finished().asDiagonal();
  // An estimate between truth samples, off by 1 sigma in y and 2 sigma in roll, with the
  // roll difference straddling the +-pi seam (the filter wraps gamma, the truth does not).
  const double t = 0.113;
  State est = truth_at(t);
  est[1] -= 2e-3;
  est[5] = std::remainder(est[5] - 0.2, 2.0 * M_PI);
  ASSERT_TRUE(s.add_estimate(t, est, P));
  EXPECT_NEAR(s.mean(), 1.0 + 4.0, 1e-9);
  EXPECT_DOUBLE_EQ(s.share_inside(), 1.0);
  // An exact estimate: NEES 0, below the chi2(6) 2.5 % quantile.
  ASSERT_TRUE(s.add_estimate(0.05, truth_at(0.05), P));
  EXPECT_EQ(s.count(), 2u);
  EXPECT_NEAR(s.mean(), 2.5, 1e-9);
  EXPECT_DOUBLE_EQ(s.share_inside(), 0.5);
}

TEST(NeesScorer, DoesNotScoreWhatItCannotCompare) {
  NeesScorer s;
  const Covariance P = Covariance::Identity() * 1e-6;
  EXPECT_FALSE(s.add_estimate(0.0, truth_at(0.0), P));  // no truth yet
  s.add_truth(0.0, truth_at(0.0));
  s.add_truth(0.02, truth_at(0.02));
  EXPECT_FALSE(s.add_estimate(0.03, truth_at(0.03), P));  // after the newest truth
  EXPECT_FALSE(s.add_estimate(0.01, truth_at(0.01), -P));  // P not positive definite
  State bad = truth_at(0.01);
  bad[2] = std::nan("");
  EXPECT_FALSE(s.add_estimate(0.01, bad, P));
  EXPECT_EQ(s.count(), 0u);
  EXPECT_TRUE(std::isnan(s.mean()));
}

}  // namespace
}  // namespace pliant::hwsim
