// The needle insertion loop (bench model, Aurora noise model, driver conversion, EKF with
// the coil-offset sensor model and encoder odometry, steering law) closed in-process: the
// accuracy and EKF consistency figures of issue 3 over many seeds, as regressions.
#include "closed_loop.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <stdexcept>

namespace pliant::needle_mc {
namespace {

TEST(ClosedLoop, Table61WithinTwoMillimetresAndMeanBelowOne) {
  ClosedLoopOptions o;
  double sum = 0.0, worst = 0.0;
  int n = 0;
  std::vector<std::vector<double>> nees;
  for (const ReferenceTrial& t : needle::table_6_1()) {
    for (std::uint64_t seed = 1; seed <= 10; ++seed) {
      const InsertionOutcome r = run_insertion(o, target_m(t), seed);
      EXPECT_TRUE(r.stopped) << "trial " << t.number << " seed " << seed << ": " << r.reason;
      EXPECT_LE(r.tip_error, 2e-3) << "trial " << t.number << " seed " << seed;
      sum += r.tip_error;
      worst = std::max(worst, r.tip_error);
      ++n;
      nees.push_back(r.nees);
    }
  }
  const double mean = sum / n;
  RecordProperty("mean_tip_error_mm", std::to_string(mean * 1e3));
  std::printf("Table 6.1, %d insertions: mean tip error %.3f mm, worst %.3f mm\n", n, mean * 1e3, worst * 1e3);
  EXPECT_LE(mean, 1e-3);  // issue 3: mean <= 1.0 mm (paper 1.34 mm)

  // EKF consistency over the ensemble: the time-and-ensemble mean NEES of a consistent
  // 6-state filter is 6. The process here is not the filter's white-noise model (the
  // curvature error is constant per insertion, and roll errors are heavy-tailed across
  // runs), so the mean is held to [4, 8]; without the coil model or with speed-based
  // prediction the filter sat at 8-800.
  const NeesSummary s = ensemble_nees(nees);
  std::printf("NEES mean %.2f, per-update 95 %% region [%.2f, %.2f] holds %.0f %% of updates\n", s.mean, s.step_lo,
              s.step_hi, 100.0 * s.share_inside);
  EXPECT_GT(s.updates, 2000u);
  EXPECT_GT(s.mean, 4.0);
  EXPECT_LT(s.mean, 8.0);
}

TEST(ClosedLoop, CoilOffsetIgnoredByTheFilterMakesItInconsistent) {
  // Sensitivity of the check above: the same loop with the filter's sensor model switched
  // off (bench coil 5 mm behind the tip; the filter takes the report as the tip's).
  ClosedLoopOptions o;
  o.filter_models_coil = false;
  std::vector<std::vector<double>> runs;
  for (std::uint64_t seed : {1u, 1001u, 2001u})
    runs.push_back(run_insertion(o, target_m(needle::table_6_1()[4]), seed).nees);
  EXPECT_GT(ensemble_nees(runs).mean, 5.0 * 6.0);
}

TEST(ClosedLoop, RobustLawReachesWhatTheNominalMissesWithCurvatureFifteenPercentHigh) {
  // The deployment test's case (tests/integration/needle_test.cpp): moderate gains, the
  // needle at exactly 1.15 times the believed curvature, zero entry pose.
  ClosedLoopOptions nominal;
  nominal.kappa_scale = 1.15;
  nominal.radius_sd = 0.0;
  nominal.entry_angles_deg.setZero();
  nominal.poles = {20, 10, 0.5};
  ClosedLoopOptions robust = nominal;
  robust.variant = "robust";
  const Eigen::Vector3d target = Eigen::Vector3d(-45, 30, 125) * 1e-3;
  const InsertionOutcome n = run_insertion(nominal, target, 1);
  const InsertionOutcome r = run_insertion(robust, target, 1);
  std::printf("kappa +15 %%: nominal %.2f mm, robust %.2f mm\n", n.tip_error * 1e3, r.tip_error * 1e3);
  EXPECT_GT(n.tip_error, 2e-3);
  EXPECT_LT(r.tip_error, 2e-3);
}

TEST(ClosedLoop, InvalidOptionsAreRefusedWithTheFieldNamed) {
  ClosedLoopOptions o;
  o.noise = "loud";
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("noise"), std::string::npos);
  EXPECT_THROW(run_insertion(o, Eigen::Vector3d(0, 0, 0.1), 1), std::invalid_argument);
}

}  // namespace
}  // namespace pliant::needle_mc
