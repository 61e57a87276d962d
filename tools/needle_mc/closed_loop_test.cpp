// The needle insertion loop (bench model, Aurora noise model, driver conversion, EKF with
// the coil-offset sensor model and encoder odometry, steering law) closed in-process: the
// accuracy and EKF consistency figures of issue 3 over many seeds, as regressions.
#include "closed_loop.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <stdexcept>

namespace pliant::needle_mc {
namespace {

// The EKF configuration whose closed-loop NEES is consistent against the bench: the
// curvature state (prior SD = the bench's 2.9 % radius spread) and a Q for what is left,
// which on the bench is only the tracker noise and the encoder quantisation (needle_ekf
// README, "Closed-loop consistency").
// These regressions check the filter against the kinematic bench of issue 3 (the bench
// effects are unmodelled on purpose and make the 6-state filter inconsistent; the honest
// bench's figures are in docs/needle_insertion.md): honest_bench = false.
ClosedLoopOptions kinematic_bench() {
  ClosedLoopOptions o;
  o.honest_bench = false;
  return o;
}

ClosedLoopOptions consistent_filter() {
  ClosedLoopOptions o = kinematic_bench();
  o.curvature_state = true;
  o.process_noise = {1e-13, 1e-13, 1e-13, 1e-10, 1e-10, 1e-9};
  return o;
}

struct Ensemble {
  std::vector<std::vector<double>> nees;
  double mean_tip = 0.0, worst_tip = 0.0;
};

Ensemble run_table(const ClosedLoopOptions& o, int seeds, const std::vector<int>& targets = {}) {
  Ensemble e;
  int n = 0, index = -1;
  for (const ReferenceTrial& t : needle::table_6_1()) {
    ++index;
    if (!targets.empty() && std::find(targets.begin(), targets.end(), t.number) == targets.end()) continue;
    for (int r = 0; r < seeds; ++r) {
      // Each insertion its own seed: shared seeds share the tracker noise sequence, and
      // the ensemble's runs would not be independent (closed_loop.hpp, insertion_seed).
      const std::uint64_t seed = insertion_seed(1, r, index);
      const InsertionOutcome out = run_insertion(o, target_m(t), seed);
      EXPECT_TRUE(out.stopped) << "trial " << t.number << " seed " << seed << ": " << out.reason;
      EXPECT_LE(out.tip_error, 2e-3) << "trial " << t.number << " seed " << seed;
      e.mean_tip += out.tip_error;
      e.worst_tip = std::max(e.worst_tip, out.tip_error);
      ++n;
      e.nees.push_back(out.nees);
    }
  }
  e.mean_tip /= n;
  return e;
}

TEST(ClosedLoop, Table61WithinTwoMillimetresAndTheEkfConsistent) {
  const Ensemble e = run_table(consistent_filter(), 10);
  RecordProperty("mean_tip_error_mm", std::to_string(e.mean_tip * 1e3));
  std::printf("Table 6.1, %zu insertions: mean tip error %.3f mm, worst %.3f mm\n", e.nees.size(), e.mean_tip * 1e3,
              e.worst_tip * 1e3);
  EXPECT_LE(e.mean_tip, 1e-3);  // issue 3: mean <= 1.0 mm (paper 1.34 mm)

  // Issue 3: EKF consistency over a Monte Carlo of insertions. At each update, 90 times the
  // ensemble mean of the NEES is chi2(540) for a consistent filter: the mean over updates
  // is 6 and about 95 % of the per-update means lie in their 95 % region. Measured 6.04 and
  // 93 %; the 6-state filter of the dissertation sat at 3.9 / 11 % (and at 5.96 / 55 % or
  // 7.2 / 21 % before the encoder odometry telescoped), see the test below.
  const NeesSummary s = ensemble_nees(e.nees);
  std::printf("NEES mean %.2f, per-update 95 %% region [%.2f, %.2f] holds %.1f %% of updates\n", s.mean, s.step_lo,
              s.step_hi, 100.0 * s.share_inside);
  EXPECT_EQ(s.excluded, 0);
  EXPECT_GT(s.updates, 2000u);
  EXPECT_GT(s.mean, 5.5);
  EXPECT_LT(s.mean, 6.6);
  EXPECT_GT(s.share_inside, 0.85);
}

TEST(ClosedLoop, SixStateFilterIsNotConsistentAgainstTheBench) {
  // Sensitivity of the check above: the dissertation's 6-state filter (curvature taken as
  // known, its error absorbed by white heading noise; the deployment's Q), same loop, on
  // 3 targets x 10 seeds. The curvature error is constant per insertion, which no white
  // noise describes: the per-update ensemble mean leaves its 95 % region most of the time.
  const Ensemble e = run_table(kinematic_bench(), 10, {1, 5, 8});
  const NeesSummary s = ensemble_nees(e.nees);
  std::printf("6-state: NEES mean %.2f, %.1f %% of updates inside [%.2f, %.2f]\n", s.mean, 100.0 * s.share_inside,
              s.step_lo, s.step_hi);
  EXPECT_LT(s.share_inside, 0.5);
}

TEST(ClosedLoop, CoilOffsetIgnoredByTheFilterMakesItInconsistent) {
  // Sensitivity of the check above: the same loop with the filter's sensor model switched
  // off (bench coil 5 mm behind the tip; the filter takes the report as the tip's).
  ClosedLoopOptions o = kinematic_bench();
  o.filter_models_coil = false;
  std::vector<std::vector<double>> runs;
  for (std::uint64_t seed : {1u, 1001u, 2001u})
    runs.push_back(run_insertion(o, target_m(needle::table_6_1()[4]), seed).nees);
  EXPECT_GT(ensemble_nees(runs).mean, 5.0 * 6.0);
}

TEST(ClosedLoop, RobustLawReachesWhatTheNominalMissesWithCurvatureFifteenPercentHigh) {
  // The deployment test's case (tests/integration/needle_test.cpp): moderate gains, the
  // needle at exactly 1.15 times the believed curvature, zero entry pose.
  ClosedLoopOptions nominal = kinematic_bench();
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
  ClosedLoopOptions o = kinematic_bench();
  o.noise = "loud";
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("noise"), std::string::npos);
  EXPECT_THROW(run_insertion(o, Eigen::Vector3d(0, 0, 0.1), 1), std::invalid_argument);
}

}  // namespace
}  // namespace pliant::needle_mc
