// The multi-insertion calibration protocol of seed 000 (10 insertions to 150 mm, reported
// mean radius 12.1 cm, SD 0.35 cm), on synthetic insertions with run-to-run radius variation,
// tracker noise, an entry transient, NaN samples, and insertions that must be rejected.
#include "estimation/curvature_fit/calibration.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>

#include "estimation/curvature_fit/test/synthetic_needle.hpp"

namespace pliant::curvature_fit {
namespace {

using test::NeedlePath;
using test::random_path;

constexpr double kMeanR = 0.121;   // m
constexpr double kSdR = 0.0035;    // m, run-to-run
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct InsertionSpec {
  double length = 0.150;  // m
  double step = 0.001;    // m between tracker samples
  double sigma = 0.001;   // m per axis
  // Entry transient: samples shallower than 10 mm are pushed up to 8 mm sideways, so a fit
  // that used them would be visibly wrong.
  bool entry_transient = true;
  int nan_samples = 2;
  // Serially correlated tracker noise: AR(1) per sample with this lag-1 coefficient
  // (stationary SD sigma); 0 = white.
  double ar1 = 0.0;
};

// The bench's tracker noise (lag-1 0.78 at 40 Hz) at 0.2 mm steps: 700 points per 140 mm.
InsertionSpec correlated_noise_spec() {
  InsertionSpec spec;
  spec.step = 0.0002;
  spec.ar1 = 0.78;
  return spec;
}

// Feeds one insertion; returns the depths/positions that a fit should see (>= min_depth).
std::vector<Eigen::Vector3d> feed(CurvatureCalibration& cal, const NeedlePath& path,
                                  const InsertionSpec& spec, std::mt19937& rng) {
  std::normal_distribution<double> n01(0.0, 1.0);
  // Mostly in the bending plane, so that the transient shows in the in-plane residuals.
  const Eigen::Vector3d side = path.rotation * Eigen::Vector3d(0.3, 1.0, 0.0).normalized();
  std::vector<Eigen::Vector3d> kept;
  cal.begin_insertion();
  const int n = static_cast<int>(std::floor(spec.length / spec.step + 1e-9)) + 1;
  Eigen::Vector3d e = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) {
    const double s = i * spec.step;
    const Eigen::Vector3d w(n01(rng), n01(rng), n01(rng));
    e = i == 0 ? w : Eigen::Vector3d(spec.ar1 * e + std::sqrt(1.0 - spec.ar1 * spec.ar1) * w);
    Eigen::Vector3d p = path.at(s) + spec.sigma * e;
    if (spec.entry_transient && s < 0.010) p += 0.008 * (1.0 - s / 0.010) * side;
    if (i > 0 && i <= spec.nan_samples) {
      EXPECT_FALSE(cal.add_point(Eigen::Vector3d(kNaN, 0, 0), 0.05 + 0.01 * i));
      EXPECT_FALSE(cal.add_point(p, kNaN));
    }
    if (cal.add_point(p, s)) kept.push_back(p);
  }
  return kept;
}

TEST(CalibrationOptions, ValidationNamesTheField) {
  EXPECT_TRUE(CalibrationOptions().IsValid(nullptr));
  struct Case {
    const char* field;
    void (*mutate)(CalibrationOptions&);
  };
  const Case cases[] = {
      {"fit.min_points", [](CalibrationOptions& o) { o.fit.min_points = 2; }},
      {"fit.loss_scale", [](CalibrationOptions& o) { o.fit.loss_scale = 0; }},
      {"min_depth", [](CalibrationOptions& o) { o.min_depth = -0.001; }},
      {"min_depth_span", [](CalibrationOptions& o) { o.min_depth_span = kNaN; }},
      {"max_rms_residual", [](CalibrationOptions& o) { o.max_rms_residual = 0; }},
      {"max_curvature_mismatch_z", [](CalibrationOptions& o) { o.max_curvature_mismatch_z = -1; }},
      {"min_insertions", [](CalibrationOptions& o) { o.min_insertions = 0; }},
  };
  for (const auto& c : cases) {
    CalibrationOptions o;
    c.mutate(o);
    std::string why;
    EXPECT_FALSE(o.IsValid(&why)) << c.field;
    EXPECT_EQ(why.rfind(c.field, 0), 0u) << why;
    try {
      CurvatureCalibration cal(o);
      ADD_FAILURE() << "constructor accepted invalid " << c.field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(c.field), std::string::npos) << e.what();
    }
  }
}

// The reference protocol. Ten needle paths with radii drawn from N(12.1 cm, 0.35 cm), each in
// its own tilted plane, sampled at 1 mm with tracker noise. Tolerances:
//  - the mean against the population mean: 4 reported SEMs (Student t, 9 dof: P = 0.3 %);
//  - the mean against the mean of the ten true radii: 4 x rms_fit_se / sqrt(10) (only the
//    tracker noise separates them);
//  - the SD against sqrt(0.35 cm^2 + fit SE^2): the chi-square (9 dof) 0.1 %..99.9 % band.
void run_protocol(double sigma, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> radius_dist(kMeanR, kSdR);
  CurvatureCalibration cal;
  std::vector<double> true_r;
  InsertionSpec spec;
  spec.sigma = sigma;
  for (int k = 0; k < 10; ++k) {
    // Between insertions the tracker keeps streaming: those samples must be ignored.
    EXPECT_FALSE(cal.add_point(Eigen::Vector3d(0.1, 0.1, 0.1), 0.0));
    true_r.push_back(radius_dist(rng));
    feed(cal, random_path(rng, true_r.back()), spec, rng);
    const auto ins = cal.end_insertion();
    ASSERT_TRUE(ins.has_value());
    EXPECT_TRUE(ins->accepted) << ins->reason;
    EXPECT_EQ(ins->num_points_shallow, 10);  // depths 0..9 mm
    EXPECT_EQ(ins->num_points_kept, 141);
    EXPECT_EQ(ins->num_points_nonfinite, 2 * spec.nan_samples);
    EXPECT_NEAR(ins->depth_span, 0.140, 1e-12);
    EXPECT_LT(ins->curvature_mismatch_z, cal.options().max_curvature_mismatch_z);
    EXPECT_EQ(ins->index, k);
  }
  const CalibrationResult res = cal.result();
  std::printf("[ protocol   ] sigma %.0f mm: %s\n", sigma * 1e3, res.BriefReport().c_str());
  double true_mean = 0;
  for (double r : true_r) true_mean += r / 10.0;
  std::printf("[ protocol   ]   true radii mean %.5f m; fit SE (RMS) %.3f mm; excess SD %.3f mm "
              "(truth 3.5); error of mean %+.3f %%\n",
              true_mean, res.rms_fit_se * 1e3, res.excess_sd * 1e3,
              100.0 * (res.mean_radius - kMeanR) / kMeanR);
  ASSERT_TRUE(res.ok) << res.message;
  EXPECT_EQ(res.num_insertions, 10);
  EXPECT_EQ(res.num_accepted, 10);
  EXPECT_EQ(res.num_points_outside_insertion, 10);
  EXPECT_LT(std::abs(res.mean_radius - kMeanR), 4.0 * res.radius_sem);
  EXPECT_LT(std::abs(res.mean_radius - true_mean), 4.0 * res.rms_fit_se / std::sqrt(10.0));
  const double expected_sd = std::hypot(kSdR, res.rms_fit_se);
  EXPECT_GT(res.radius_sd, 0.358 * expected_sd);
  EXPECT_LT(res.radius_sd, 1.760 * expected_sd);
  EXPECT_DOUBLE_EQ(res.radius_sem, res.radius_sd / std::sqrt(10.0));
  EXPECT_DOUBLE_EQ(res.curvature, 1.0 / res.mean_radius);
  EXPECT_DOUBLE_EQ(res.curvature_se, res.radius_sem / (res.mean_radius * res.mean_radius));
  // The per-fit SE has the size of the single-fit Monte Carlo (1.35 sigma for 151 points,
  // a little more for 141, more at 3 mm where Cauchy gives up ~5 % and SE grows ~ r^2).
  EXPECT_GT(res.rms_fit_se / sigma, 1.1);
  EXPECT_LT(res.rms_fit_se / sigma, 2.3);
}

TEST(CurvatureCalibration, TenInsertionProtocolAuroraNoise) { run_protocol(0.001, 2024); }
TEST(CurvatureCalibration, TenInsertionProtocolThreeMillimetreNoise) { run_protocol(0.003, 7); }

TEST(CurvatureCalibration, FitUsesExactlyThePointsBeyondMinDepth) {
  std::mt19937 rng(3);
  CurvatureCalibration cal;
  const NeedlePath path = random_path(rng, kMeanR);
  const std::vector<Eigen::Vector3d> kept = feed(cal, path, InsertionSpec(), rng);
  const auto ins = cal.end_insertion();
  ASSERT_TRUE(ins && ins->accepted) << (ins ? ins->reason : "none");
  const CircleFitSummary direct = fit_circle(kept, cal.options().fit);
  EXPECT_DOUBLE_EQ(ins->fit.radius, direct.radius);
  EXPECT_DOUBLE_EQ(ins->fit.radius_se, direct.radius_se);
  EXPECT_LT(std::abs(ins->fit.radius - kMeanR), 4.5 * ins->fit.radius_se);

  // Without the depth gate the 8 mm entry transient enters the fit and biases it.
  CalibrationOptions no_gate;
  no_gate.min_depth = 0.0;
  CurvatureCalibration cal2(no_gate);
  std::mt19937 rng2(3);
  const NeedlePath path2 = random_path(rng2, kMeanR);
  feed(cal2, path2, InsertionSpec(), rng2);
  const auto ins2 = cal2.end_insertion();
  ASSERT_TRUE(ins2.has_value());
  EXPECT_EQ(ins2->num_points_shallow, 0);
  EXPECT_EQ(ins2->num_points_kept, 151);
  // 10 points up to 8 mm off (sum of squares 246 mm^2, partly absorbed by the fit): the
  // residual grows by 1.2-1.5x over 60 simulated seeds.
  EXPECT_GT(ins2->fit.rms_residual, 1.1 * ins->fit.rms_residual);
}

TEST(CurvatureCalibration, RejectsInsertionsThatCannotCalibrate) {
  std::mt19937 rng(5);
  CurvatureCalibration cal;
  InsertionSpec good;

  // 1: accepted.
  feed(cal, random_path(rng, kMeanR), good, rng);
  ASSERT_TRUE(cal.end_insertion()->accepted);

  // 2: too few samples (tracker dropped out): 6 points beyond min_depth.
  InsertionSpec sparse = good;
  sparse.step = 0.025;
  feed(cal, random_path(rng, kMeanR), sparse, rng);
  auto ins = cal.end_insertion();
  EXPECT_FALSE(ins->accepted);
  EXPECT_NE(ins->reason.find("too few points"), std::string::npos) << ins->reason;

  // 3: stopped at 40 mm: depth span 30 mm < 50 mm.
  InsertionSpec shallow = good;
  shallow.length = 0.040;
  feed(cal, random_path(rng, kMeanR), shallow, rng);
  ins = cal.end_insertion();
  EXPECT_FALSE(ins->accepted);
  EXPECT_NE(ins->reason.find("depth span"), std::string::npos) << ins->reason;

  // 4: a straight needle has no curvature to calibrate.
  feed(cal, random_path(rng, std::numeric_limits<double>::infinity()), good, rng);
  ins = cal.end_insertion();
  EXPECT_FALSE(ins->accepted);
  EXPECT_EQ(ins->fit.status, FitStatus::kDegenerate);

  // 5: the bevel was rotated 180 deg at 60 mm (the seed's two-curve run, to 170 mm).
  NeedlePath flipped = random_path(rng, kMeanR);
  flipped.flip_depth = 0.060;
  InsertionSpec longer = good;
  longer.length = 0.170;
  feed(cal, flipped, longer, rng);
  ins = cal.end_insertion();
  std::printf("[ rejection  ] flipped bevel: single-circle r = %.4f m, rms %.2f mm, split-half "
              "kappa %.2f vs %.2f 1/m, z = %.1f\n",
              ins->fit.radius, ins->fit.rms_residual * 1e3, ins->half_curvature[0],
              ins->half_curvature[1], ins->curvature_mismatch_z);
  EXPECT_TRUE(ins->fit.ok());  // a single circle "fits" ...
  EXPECT_LT(ins->fit.rms_residual, 0.010);  // ... with an unremarkable residual ...
  EXPECT_FALSE(ins->accepted);  // ... but the curvature is not constant
  EXPECT_NE(ins->reason.find("curvature changes"), std::string::npos) << ins->reason;
  EXPECT_GT(ins->curvature_mismatch_z, cal.options().max_curvature_mismatch_z);
  // The halves bend in opposite directions (which one counts as "positive" depends on which
  // dominates the single-circle fit).
  EXPECT_LT(ins->half_curvature[0] * ins->half_curvature[1], 0.0);

  // 6: tracker far out of spec (12 mm noise): residual too large for a trustworthy arc.
  InsertionSpec noisy = good;
  noisy.sigma = 0.012;
  feed(cal, random_path(rng, kMeanR), noisy, rng);
  ins = cal.end_insertion();
  // Rejected by the residual bound, or earlier: the fit itself may not converge or may find
  // the curvature insignificant at this noise.
  EXPECT_FALSE(ins->accepted);
  EXPECT_TRUE(ins->reason.find("RMS residual") != std::string::npos || !ins->fit.ok())
      << ins->reason;

  // 7: accepted.
  const double r7 = 0.118;
  feed(cal, random_path(rng, r7), good, rng);
  ASSERT_TRUE(cal.end_insertion()->accepted);

  const CalibrationResult res = cal.result();
  EXPECT_TRUE(res.ok);
  EXPECT_EQ(res.num_insertions, 7);
  EXPECT_EQ(res.num_accepted, 2);
  EXPECT_DOUBLE_EQ(res.mean_radius, 0.5 * (res.insertions[0].fit.radius + res.insertions[6].fit.radius));
  const std::string full = res.FullReport();
  EXPECT_NE(full.find("REJECTED"), std::string::npos) << full;
  EXPECT_NE(full.find("#6 accepted"), std::string::npos) << full;
}

TEST(CurvatureCalibration, ConstantCurvatureCheckDoesNotRejectGoodInsertions) {
  // 40 good insertions at 3 mm noise: the split-half statistic stays below its threshold
  // (simulated false-reject rate at the default 5 SE: < 1e-3 per insertion).
  std::mt19937 rng(17);
  CurvatureCalibration cal;
  InsertionSpec spec;
  spec.sigma = 0.003;
  double max_z = 0.0;
  for (int k = 0; k < 40; ++k) {
    feed(cal, random_path(rng, kMeanR), spec, rng);
    const auto ins = cal.end_insertion();
    EXPECT_TRUE(ins->accepted) << ins->reason;
    max_z = std::max(max_z, ins->curvature_mismatch_z);
  }
  std::printf("[ split-half ] max z over 40 good insertions at 3 mm noise: %.2f\n", max_z);
  EXPECT_EQ(cal.result().num_accepted, 40);
}

// The bench's (and an Aurora's) tracker noise is correlated over frames: AR(1), tau 0.1 s,
// lag-1 0.78 at 40 Hz. With the fit's independent-sample SEs the split-half z of good
// insertions was ~2.8x too large (the lockstep calibration rejected insertion 2 at z 6.3 and
// the calibration integration test failed 1 in 4 runs). Here: 10 good insertions, 1 mm noise
// with lag-1 0.78 at 0.2 mm steps (700 points; the bench's 25 um steps give the same factor):
// the estimated correlation gives the AR(1) factor sqrt(1.78 / 0.22) = 2.84, and the corrected
// z has the spread of a standard normal (RMS ~1; uncorrected it would be ~2.8).
TEST(CurvatureCalibration, CorrelatedTrackerNoiseInflatesTheSplitHalfSEs) {
  std::mt19937 rng(29);
  CurvatureCalibration cal;
  const InsertionSpec spec = correlated_noise_spec();
  double ss_z = 0.0, min_inflation = 1e9, max_inflation = 0.0;
  for (int k = 0; k < 10; ++k) {
    feed(cal, random_path(rng, kMeanR), spec, rng);
    const auto ins = cal.end_insertion();
    ASSERT_TRUE(ins.has_value());
    EXPECT_TRUE(ins->accepted) << ins->reason;
    ss_z += ins->curvature_mismatch_z * ins->curvature_mismatch_z;
    min_inflation = std::min(min_inflation, ins->se_inflation);
    max_inflation = std::max(max_inflation, ins->se_inflation);
    EXPECT_DOUBLE_EQ(ins->radius_se, ins->fit.radius_se * ins->se_inflation);
  }
  const double rms_z = std::sqrt(ss_z / 10.0);
  std::printf("[ split-half ] AR(1) 0.78 noise: SE inflation %.2f..%.2f (AR(1) factor 2.84), RMS z %.2f\n",
              min_inflation, max_inflation, rms_z);
  EXPECT_GT(min_inflation, 2.3);  // 2.84 +- 20 %: the estimate spreads ~10 % over 700 points
  EXPECT_LT(max_inflation, 3.4);
  EXPECT_GT(rms_z, 0.45);  // chi2(10) 99 % range of the RMS: 0.51..1.52
  EXPECT_LT(rms_z, 1.6);
  // White noise: no inflation to speak of (the estimate is clamped at rho >= 0).
  InsertionSpec white;
  white.step = 0.0002;
  feed(cal, random_path(rng, kMeanR), white, rng);
  const auto ins = cal.end_insertion();
  ASSERT_TRUE(ins.has_value());
  EXPECT_LT(ins->se_inflation, 1.15);
}

// The correction does not blind the check: the bevel flip of the seed's two-curve run is
// still caught under the same correlated noise (its misfit is smooth, so the difference-based
// estimate does not take it for correlated noise).
TEST(CurvatureCalibration, AFlippedBevelIsRejectedUnderCorrelatedNoise) {
  std::mt19937 rng(31);
  CurvatureCalibration cal;
  InsertionSpec spec = correlated_noise_spec();
  spec.length = 0.170;
  NeedlePath flipped = random_path(rng, kMeanR);
  flipped.flip_depth = 0.060;
  feed(cal, flipped, spec, rng);
  const auto ins = cal.end_insertion();
  ASSERT_TRUE(ins.has_value());
  std::printf("[ rejection  ] flipped bevel, AR(1) noise: SE x %.2f, z = %.1f\n", ins->se_inflation,
              ins->curvature_mismatch_z);
  EXPECT_LT(ins->se_inflation, 3.6);  // the misfit barely counts as noise
  EXPECT_FALSE(ins->accepted);
  EXPECT_GT(ins->curvature_mismatch_z, 2.0 * cal.options().max_curvature_mismatch_z);
}

TEST(CurvatureCalibration, ProtocolMisuseIsCountedNotFatal) {
  CurvatureCalibration cal;
  EXPECT_FALSE(cal.end_insertion().has_value());
  EXPECT_FALSE(cal.add_point(Eigen::Vector3d::Zero(), 0.05));
  EXPECT_FALSE(cal.in_insertion());

  std::mt19937 rng(6);
  cal.begin_insertion();
  EXPECT_TRUE(cal.in_insertion());
  EXPECT_TRUE(cal.add_point(Eigen::Vector3d(0.01, 0, 0), 0.05));
  // A second begin discards the open insertion (its end was missed).
  feed(cal, random_path(rng, kMeanR), InsertionSpec(), rng);
  auto ins = cal.end_insertion();
  ASSERT_TRUE(ins.has_value());
  EXPECT_EQ(ins->num_points_kept, 141);  // the stray point of the discarded one is gone
  EXPECT_TRUE(ins->accepted) << ins->reason;

  cal.begin_insertion();
  cal.add_point(Eigen::Vector3d(0.01, 0, 0), 0.05);
  cal.abort_insertion();
  EXPECT_FALSE(cal.in_insertion());

  CalibrationResult res = cal.result();
  EXPECT_EQ(res.num_aborted_insertions, 2);
  EXPECT_EQ(res.num_points_outside_insertion, 1);
  EXPECT_EQ(res.num_insertions, 1);
  // One insertion is below min_insertions = 2: not ok, but the single radius is reported.
  EXPECT_FALSE(res.ok);
  EXPECT_NE(res.message.find("need 2"), std::string::npos) << res.message;
  EXPECT_DOUBLE_EQ(res.mean_radius, ins->fit.radius);
  EXPECT_TRUE(std::isnan(res.radius_sd));
  EXPECT_DOUBLE_EQ(res.radius_sem, ins->radius_se);
  EXPECT_NE(res.BriefReport().find("NOT_OK"), std::string::npos);

  cal.reset();
  res = cal.result();
  EXPECT_EQ(res.num_insertions, 0);
  EXPECT_EQ(res.num_aborted_insertions, 0);
  EXPECT_TRUE(std::isnan(res.mean_radius));
}

}  // namespace
}  // namespace pliant::curvature_fit
