// Plane, Pratt and geometric circle fits on synthetic needle arcs (r = 12.1 cm, 150 mm at
// 1 mm steps: the seed-000 calibration protocol). Every tolerance on a noisy estimate is a
// multiple of a standard error (reported or derived), with fixed seeds; the multiples are
// chosen so a different seed would fail with probability < 1e-4 per assertion.
#include "estimation/curvature_fit/circle_fit.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "estimation/curvature_fit/test/synthetic_needle.hpp"

namespace pliant::curvature_fit {
namespace {

using test::NeedlePath;
using test::noisy_arc;
using test::random_path;

constexpr double kR = 0.121;  // m, the reference needle (seed 000: 12.1 cm)
constexpr double kPi = 3.14159265358979323846;

// Unsigned angle between two lines; atan2 keeps full precision near 0 where acos(1 - e)
// bottoms out at sqrt(2 * eps) = 1.5e-8.
double angle_between_normals(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), std::abs(a.dot(b)));
}

// --- options ------------------------------------------------------------------------------

TEST(CircleFitOptions, DefaultsAreValid) {
  std::string why = "untouched";
  EXPECT_TRUE(CircleFitOptions().IsValid(&why));
  EXPECT_TRUE(CircleFitOptions().IsValid(nullptr));
}

TEST(CircleFitOptions, InvalidFieldIsNamed) {
  struct Case {
    const char* field;
    void (*mutate)(CircleFitOptions&);
  };
  const Case cases[] = {
      {"loss_scale", [](CircleFitOptions& o) { o.loss_scale = 0.0; }},
      {"loss_scale", [](CircleFitOptions& o) { o.loss_scale = std::nan(""); }},
      {"min_points", [](CircleFitOptions& o) { o.min_points = 3; }},
      {"max_iterations", [](CircleFitOptions& o) { o.max_iterations = 0; }},
      {"min_curvature_significance", [](CircleFitOptions& o) { o.min_curvature_significance = -1; }},
      {"method", [](CircleFitOptions& o) { o.method = static_cast<FitMethod>(7); }},
      {"loss", [](CircleFitOptions& o) { o.loss = static_cast<RobustLoss>(9); }},
  };
  for (const auto& c : cases) {
    CircleFitOptions o;
    c.mutate(o);
    std::string why;
    EXPECT_FALSE(o.IsValid(&why)) << c.field;
    EXPECT_EQ(why.rfind(c.field, 0), 0u) << "'" << why << "' should start with " << c.field;
  }
}

TEST(CircleFit, InvalidOptionsAreReportedNotFitted) {
  std::mt19937 rng(1);
  CircleFitOptions o;
  o.loss_scale = -1.0;
  const CircleFitSummary s = fit_circle(noisy_arc(random_path(rng, kR), 0.001, rng), o);
  EXPECT_EQ(s.status, FitStatus::kSolverFailed);
  EXPECT_NE(s.message.find("loss_scale"), std::string::npos) << s.message;
  EXPECT_TRUE(std::isnan(s.radius));
}

// --- plane --------------------------------------------------------------------------------

TEST(PlaneFit, RecoversTiltedPlaneOfExactArc) {
  std::mt19937 rng(2);
  const NeedlePath path = random_path(rng, kR);
  const PlaneFit plane = fit_plane(noisy_arc(path, 0.0, rng));
  ASSERT_EQ(plane.status, FitStatus::kOk) << plane.message;
  EXPECT_EQ(plane.num_points, 151);
  EXPECT_LT(angle_between_normals(plane.normal, path.normal()), 1e-9);
  EXPECT_LT(plane.rms_out_of_plane, 1e-12);
  EXPECT_NEAR(plane.u.norm(), 1.0, 1e-12);
  EXPECT_NEAR(plane.v.norm(), 1.0, 1e-12);
  EXPECT_NEAR(plane.u.dot(plane.v), 0.0, 1e-12);
  EXPECT_LT((plane.u.cross(plane.v) - plane.normal).norm(), 1e-12);
  EXPECT_GE(plane.singular_values(0), plane.singular_values(1));
  EXPECT_GE(plane.singular_values(1), plane.singular_values(2));
}

TEST(PlaneFit, OutOfPlaneRmsMatchesNoise) {
  // Noise along the true normal only: rms_out_of_plane^2 ~ sigma^2 chi2(n-3)/n, relative SD
  // of the RMS ~ 1/sqrt(2(n-3)) = 6 % for n = 151; allow 4 of those.
  std::mt19937 rng(3);
  const NeedlePath path = random_path(rng, kR);
  std::normal_distribution<double> n01(0.0, 1.0);
  const double sigma = 0.002;
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i <= 150; ++i) pts.push_back(path.at(0.001 * i) + sigma * n01(rng) * path.normal());
  const PlaneFit plane = fit_plane(pts);
  ASSERT_EQ(plane.status, FitStatus::kOk);
  const double expected = sigma * std::sqrt(148.0 / 151.0);
  EXPECT_NEAR(plane.rms_out_of_plane, expected, 4 * 0.06 * expected);
}

TEST(PlaneFit, ProjectionRoundTrip) {
  std::mt19937 rng(4);
  const std::vector<Eigen::Vector3d> pts = noisy_arc(random_path(rng, kR), 0.0, rng);
  const PlaneFit plane = fit_plane(pts);
  const Eigen::Matrix2Xd xy = project_to_plane(plane, pts);
  ASSERT_EQ(xy.cols(), static_cast<Eigen::Index>(pts.size()));
  for (size_t i = 0; i < pts.size(); ++i) {
    EXPECT_LT((plane_to_world(plane, xy.col(static_cast<Eigen::Index>(i))) - pts[i]).norm(), 1e-12);
  }
  // The centroid projects to the origin.
  EXPECT_LT(xy.rowwise().mean().norm(), 1e-12);
}

TEST(PlaneFit, DegenerateAndTooFewAndNonFinite) {
  const std::vector<Eigen::Vector3d> two = {{0, 0, 0}, {1, 0, 0}};
  EXPECT_EQ(fit_plane(two).status, FitStatus::kTooFewPoints);

  std::vector<Eigen::Vector3d> line;
  for (int i = 0; i < 20; ++i) line.push_back(Eigen::Vector3d(0.1, 0.2, 0.3) + 0.01 * i * Eigen::Vector3d(1, 2, 2));
  EXPECT_EQ(fit_plane(line).status, FitStatus::kDegenerate);

  const std::vector<Eigen::Vector3d> same(10, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(fit_plane(same).status, FitStatus::kDegenerate);

  std::vector<Eigen::Vector3d> with_nan = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, std::nan("")},
                                           {std::numeric_limits<double>::infinity(), 0, 0}};
  const PlaneFit p = fit_plane(with_nan);
  EXPECT_EQ(p.status, FitStatus::kOk);
  EXPECT_EQ(p.num_points, 3);
  EXPECT_EQ(p.num_nonfinite_dropped, 2);
  EXPECT_LT(angle_between_normals(p.normal, Eigen::Vector3d::UnitZ()), 1e-12);
}

// --- Pratt --------------------------------------------------------------------------------

TEST(Pratt, ExactOnArcsOfAnySpanAndOffset) {
  struct Case {
    double r, a0, span;
    Eigen::Vector2d c;
  };
  const Case cases[] = {{kR, 0.3, 1.24, {0.0, 0.0}},
                        {0.05, -2.0, 2 * kPi * 0.9, {0.3, -0.1}},
                        {kR, 1.0, 0.4, {10.0, -7.0}},  // short arc far from the origin
                        {3.0, 0.0, 0.05, {0.0, 3.0}}};
  for (const auto& c : cases) {
    Eigen::Matrix2Xd xy(2, 60);
    for (int i = 0; i < 60; ++i) {
      const double a = c.a0 + c.span * i / 59.0;
      xy.col(i) = c.c + c.r * Eigen::Vector2d(std::cos(a), std::sin(a));
    }
    const AlgebraicCircle fit = fit_circle_pratt(xy);
    ASSERT_TRUE(fit.ok);
    EXPECT_NEAR(fit.radius, c.r, 1e-9 * std::max(1.0, c.c.norm())) << "r " << c.r;
    EXPECT_LT((fit.center - c.c).norm(), 1e-9 * std::max(1.0, c.c.norm())) << "r " << c.r;
    EXPECT_NEAR(fit.curvature * fit.radius, 1.0, 1e-12);
  }
}

TEST(Pratt, LineIsARegularSolution) {
  Eigen::Matrix2Xd xy(2, 30);
  for (int i = 0; i < 30; ++i) xy.col(i) = Eigen::Vector2d(0.2, -0.1) + 0.005 * i * Eigen::Vector2d(0.6, 0.8);
  const AlgebraicCircle fit = fit_circle_pratt(xy);
  ASSERT_TRUE(fit.ok);
  EXPECT_LT(fit.curvature, 1e-9);
}

TEST(Pratt, RejectsTooFewOrCoincident) {
  EXPECT_FALSE(fit_circle_pratt(Eigen::Matrix2Xd::Zero(2, 2)).ok);
  EXPECT_FALSE(fit_circle_pratt(Eigen::Matrix2Xd::Ones(2, 8)).ok);
}

// --- geometric fit ------------------------------------------------------------------------

TEST(CircleFit, ExactArcIsRecoveredExactly) {
  for (FitMethod method : {FitMethod::kPlaneThenCircle, FitMethod::kJoint3d}) {
    for (RobustLoss loss : {RobustLoss::kNone, RobustLoss::kHuber, RobustLoss::kCauchy}) {
      std::mt19937 rng(5);
      const NeedlePath path = random_path(rng, kR);
      CircleFitOptions o;
      o.method = method;
      o.loss = loss;
      const CircleFitSummary s = fit_circle(noisy_arc(path, 0.0, rng), o);
      ASSERT_EQ(s.status, FitStatus::kOk) << s.FullReport();
      EXPECT_NEAR(s.radius, kR, 1e-9);
      EXPECT_LT((s.center - path.center()).norm(), 1e-9);
      EXPECT_LT(angle_between_normals(s.normal, path.normal()), 1e-7);
      EXPECT_NEAR(s.arc_angle, 0.150 / kR, 1e-9);
      EXPECT_LT(s.rms_residual, 1e-10);
      EXPECT_LT(s.radius_se, 1e-9);
      EXPECT_EQ(s.termination_type, ceres::CONVERGENCE);
    }
  }
}

TEST(CircleFit, NoisyArcsInTiltedPlanesWithinFewSE) {
  // Per fit |r - r_true| < 4.5 SE, centre within 10 radius SEs (it moves with r along the
  // bisector), normal within 5 tilt SEs (tilt SE ~ sigma / second singular value).
  int count = 0;
  for (double sigma : {0.001, 0.003}) {
    for (FitMethod method : {FitMethod::kPlaneThenCircle, FitMethod::kJoint3d}) {
      std::mt19937 rng(100 + static_cast<int>(sigma * 1e4));
      for (int trial = 0; trial < 10; ++trial) {
        const NeedlePath path = random_path(rng, kR);
        CircleFitOptions o;
        o.method = method;
        const CircleFitSummary s = fit_circle(noisy_arc(path, sigma, rng), o);
        ASSERT_EQ(s.status, FitStatus::kOk) << s.FullReport();
        EXPECT_LT(std::abs(s.radius - kR), 4.5 * s.radius_se) << s.BriefReport();
        EXPECT_LT((s.center - path.center()).norm(), 10 * s.radius_se) << s.BriefReport();
        EXPECT_LT(angle_between_normals(s.normal, path.normal()),
                  5 * sigma / s.plane.singular_values(1));
        // The SE has the right size for this geometry (Monte Carlo: SD(r) = 1.35 sigma); per
        // fit it also moves with r-hat (SE grows ~ r^2 at fixed arc length) and sigma-hat.
        EXPECT_GT(s.radius_se / sigma, 0.7);
        EXPECT_LT(s.radius_se / sigma, 2.8);
        EXPECT_NEAR(s.sigma_hat / sigma, 1.0, 0.25);
        EXPECT_DOUBLE_EQ(s.curvature, 1.0 / s.radius);
        EXPECT_DOUBLE_EQ(s.curvature_se, s.radius_se / (s.radius * s.radius));
        EXPECT_EQ(s.num_points, 151);
        ++count;
      }
    }
  }
  EXPECT_EQ(count, 40);
}

// Monte Carlo of the reported SE: the empirical SD of r-hat over 200 independent insertions
// (new tilt, new noise) against the mean reported SE. The SD estimate itself has a relative
// SE of 1/sqrt(2 * 199) = 5 %, so +-25 % is a 5-sigma band.
struct McResult {
  double mean_r, sd_r, mean_se;
};
McResult monte_carlo(double sigma, const CircleFitOptions& o, unsigned seed, int n = 200) {
  std::mt19937 rng(seed);
  double s1 = 0, s2 = 0, se = 0;
  for (int k = 0; k < n; ++k) {
    const CircleFitSummary f = fit_circle(noisy_arc(random_path(rng, kR), sigma, rng), o);
    EXPECT_EQ(f.status, FitStatus::kOk) << f.BriefReport();
    s1 += f.radius;
    s2 += f.radius * f.radius;
    se += f.radius_se;
  }
  const double mean = s1 / n;
  return {mean, std::sqrt((s2 - n * mean * mean) / (n - 1)), se / n};
}

TEST(CircleFit, ReportedStandardErrorIsHonest) {
  struct Case {
    const char* name;
    double sigma;
    RobustLoss loss;
    FitMethod method;
  };
  const Case cases[] = {
      {"least squares, 1 mm", 0.001, RobustLoss::kNone, FitMethod::kPlaneThenCircle},
      {"least squares, 3 mm", 0.003, RobustLoss::kNone, FitMethod::kPlaneThenCircle},
      {"Cauchy (default), 1 mm", 0.001, RobustLoss::kCauchy, FitMethod::kPlaneThenCircle},
      {"Cauchy (default), 3 mm", 0.003, RobustLoss::kCauchy, FitMethod::kPlaneThenCircle},
      {"Huber, 3 mm", 0.003, RobustLoss::kHuber, FitMethod::kPlaneThenCircle},
      {"Cauchy joint 3-D, 3 mm", 0.003, RobustLoss::kCauchy, FitMethod::kJoint3d},
  };
  unsigned seed = 1000;
  for (const auto& c : cases) {
    CircleFitOptions o;
    o.loss = c.loss;
    o.method = c.method;
    const McResult mc = monte_carlo(c.sigma, o, seed++);
    const double ratio = mc.sd_r / mc.mean_se;
    std::printf("[ SE honesty ] %-24s mean r %.5f m, SD(r) %.3f mm, mean SE %.3f mm, ratio %.3f\n",
                c.name, mc.mean_r, mc.sd_r * 1e3, mc.mean_se * 1e3, ratio);
    EXPECT_GT(ratio, 0.75) << c.name;
    EXPECT_LT(ratio, 1.25) << c.name;
    // No bias beyond the Monte Carlo resolution (4 SE of the mean of 200).
    EXPECT_LT(std::abs(mc.mean_r - kR), 4 * mc.sd_r / std::sqrt(200.0)) << c.name;
  }
}

// --- outliers -----------------------------------------------------------------------------

// 5 % of the 151 points (8) moved 20 mm: either at random points towards the centre of the
// arc, or as a burst at the deepest points (a tracker disturbance near the end).
std::vector<Eigen::Vector3d> with_outliers(const NeedlePath& path, double sigma, bool burst,
                                           std::mt19937& rng) {
  std::vector<Eigen::Vector3d> pts = noisy_arc(path, sigma, rng);
  std::vector<int> idx(pts.size());
  for (size_t i = 0; i < idx.size(); ++i) idx[i] = static_cast<int>(i);
  std::shuffle(idx.begin(), idx.end(), rng);
  for (int k = 0; k < 8; ++k) {
    const int i = burst ? static_cast<int>(pts.size()) - 1 - k : idx[static_cast<size_t>(k)];
    pts[static_cast<size_t>(i)] += 0.020 * path.inward(0.001 * i);
  }
  return pts;
}

double rms_radius_error(RobustLoss loss, bool burst, double sigma, unsigned seed, double* mean_se) {
  std::mt19937 rng(seed);
  CircleFitOptions o;
  o.loss = loss;
  double sse = 0.0, se = 0.0;
  const int n = 50;
  for (int k = 0; k < n; ++k) {
    const NeedlePath path = random_path(rng, kR);
    const CircleFitSummary f = fit_circle(with_outliers(path, sigma, burst, rng), o);
    EXPECT_EQ(f.status, FitStatus::kOk) << f.BriefReport();
    sse += (f.radius - kR) * (f.radius - kR);
    se += f.radius_se;
  }
  if (mean_se != nullptr) *mean_se = se / n;
  return std::sqrt(sse / n);
}

TEST(CircleFit, RobustLossResistsGrossOutliers) {
  const double sigma = 0.001;
  // Clean-data precision at this noise: SE 1.35 mm (see ReportedStandardErrorIsHonest).
  const double clean_se = 1.35e-3;
  for (bool burst : {false, true}) {
    double se_ls = 0, se_huber = 0, se_cauchy = 0;
    const double ls = rms_radius_error(RobustLoss::kNone, burst, sigma, 77, &se_ls);
    const double huber = rms_radius_error(RobustLoss::kHuber, burst, sigma, 77, &se_huber);
    const double cauchy = rms_radius_error(RobustLoss::kCauchy, burst, sigma, 77, &se_cauchy);
    std::printf("[ outliers   ] %s: RMS error of r: least squares %.2f mm, Huber %.2f mm, "
                "Cauchy %.2f mm (mean SE %.2f / %.2f / %.2f mm)\n",
                burst ? "burst of 8 at the tip end" : "8 random points       ", ls * 1e3,
                huber * 1e3, cauchy * 1e3, se_ls * 1e3, se_huber * 1e3, se_cauchy * 1e3);
    // Least squares is visibly dragged; Huber helps; Cauchy nearly ignores the outliers.
    EXPECT_GT(ls, 3 * clean_se);
    EXPECT_LT(huber, 0.6 * ls);
    EXPECT_LT(cauchy, 0.4 * ls);
    if (!burst) {
      EXPECT_LT(cauchy, 1.5 * clean_se);
      // For scattered outliers the robust SE stays honest (RMS error ~ mean SE).
      EXPECT_NEAR(cauchy / se_cauchy, 1.0, 0.3);
    }
  }
}

TEST(CircleFit, JointFitResistsOutOfPlaneOutliers) {
  // Outliers along the normal tilt the SVD plane; the joint fit's robust loss ignores them.
  // 8 random points (5 %) moved 20 mm along the normal.
  std::mt19937 rng(31);
  const double sigma = 0.001;
  double tilt_two_stage = 0, tilt_joint = 0, tilt_se = 0;
  const int n = 20;
  for (int k = 0; k < n; ++k) {
    const NeedlePath path = random_path(rng, kR);
    std::vector<Eigen::Vector3d> pts = noisy_arc(path, sigma, rng);
    std::vector<size_t> idx(pts.size());
    for (size_t i = 0; i < idx.size(); ++i) idx[i] = i;
    std::shuffle(idx.begin(), idx.end(), rng);
    for (int j = 0; j < 8; ++j) pts[idx[static_cast<size_t>(j)]] += 0.020 * path.normal();
    CircleFitOptions o;
    const CircleFitSummary a = fit_circle(pts, o);
    o.method = FitMethod::kJoint3d;
    const CircleFitSummary b = fit_circle(pts, o);
    ASSERT_TRUE(a.ok() && b.ok()) << a.BriefReport() << "\n" << b.BriefReport();
    tilt_se += sigma / a.plane.singular_values(1) / n;  // clean-data tilt SE per axis
    tilt_two_stage += std::pow(angle_between_normals(a.normal, path.normal()), 2);
    tilt_joint += std::pow(angle_between_normals(b.normal, path.normal()), 2);
    EXPECT_LT(std::abs(b.radius - kR), 4.5 * b.radius_se);
  }
  tilt_two_stage = std::sqrt(tilt_two_stage / n);
  tilt_joint = std::sqrt(tilt_joint / n);
  std::printf("[ joint 3-D  ] RMS normal error with 20 mm out-of-plane outliers: two-stage %.2f "
              "deg, joint %.2f deg\n",
              tilt_two_stage * 180 / kPi, tilt_joint * 180 / kPi);
  EXPECT_LT(tilt_joint, 0.3 * tilt_two_stage);
  // Close to what clean data would give (two axes: RMS ~ sqrt(2) tilt SE).
  EXPECT_LT(tilt_joint, 2.5 * tilt_se);
}

TEST(CircleFit, LargeArcBeyondAHalfCircle) {
  std::mt19937 rng(8);
  const NeedlePath path = random_path(rng, 0.05);
  const auto pts = test::positions(test::sample_path(path, 0.05 * 4.7, 0.001, 0.0005, rng));
  const CircleFitSummary s = fit_circle(pts);
  ASSERT_TRUE(s.ok()) << s.FullReport();
  EXPECT_LT(std::abs(s.radius - 0.05), 4.5 * s.radius_se);
  // Each end's angle carries noise sigma / r = 0.01 rad; 5 SE of their difference.
  EXPECT_NEAR(s.arc_angle, 4.7, 5 * std::sqrt(2.0) * 0.0005 / 0.05);
}

TEST(CircleFit, InAGivenPlane) {
  std::mt19937 rng(13);
  const NeedlePath path = random_path(rng, kR);
  const auto pts = noisy_arc(path, 0.001, rng);
  // In the plane fitted to the same points it is exactly the two-stage fit.
  const CircleFitSummary two_stage = fit_circle(pts);
  const CircleFitSummary in_plane = fit_circle_in_plane(fit_plane(pts), pts);
  ASSERT_TRUE(two_stage.ok() && in_plane.ok());
  EXPECT_DOUBLE_EQ(in_plane.radius, two_stage.radius);
  EXPECT_DOUBLE_EQ(in_plane.radius_se, two_stage.radius_se);

  // A 40 mm stretch fitted in the whole record's plane, vs. on its own (own SVD plane).
  const std::vector<Eigen::Vector3d> stretch(pts.begin() + 100, pts.begin() + 141);
  const CircleFitSummary piece = fit_circle_in_plane(two_stage.plane, stretch);
  EXPECT_EQ(piece.num_points, 41);
  EXPECT_EQ(piece.plane.centroid, two_stage.plane.centroid);
  if (piece.ok()) {
    EXPECT_LT(std::abs(piece.radius - kR), 4.5 * piece.radius_se);
  } else {
    EXPECT_EQ(piece.status, FitStatus::kDegenerate) << piece.BriefReport();
  }

  PlaneFit bad;  // default: kTooFewPoints
  EXPECT_EQ(fit_circle_in_plane(bad, pts).status, FitStatus::kDegenerate);
}

// --- degenerate and bad input -------------------------------------------------------------

TEST(CircleFit, ExactlyCollinearIsDegenerateWithZeroCurvature) {
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i <= 150; ++i) pts.push_back(Eigen::Vector3d(0.01, 0.02, 0.03) + 0.001 * i * Eigen::Vector3d(0, 0.6, 0.8));
  const CircleFitSummary s = fit_circle(pts);
  EXPECT_EQ(s.status, FitStatus::kDegenerate);
  EXPECT_EQ(s.curvature, 0.0);
  EXPECT_TRUE(std::isinf(s.radius));
  EXPECT_NE(s.message.find("collinear"), std::string::npos) << s.message;
}

TEST(CircleFit, NoisyStraightNeedleIsDegenerateNotGarbage) {
  // 50 straight insertions per noise level: none may come out as a confident circle, and
  // whenever a curvature is reported it is within the significance bound.
  for (double sigma : {0.001, 0.003}) {
    std::mt19937 rng(200 + static_cast<int>(sigma * 1e4));
    int degenerate = 0;
    for (int k = 0; k < 50; ++k) {
      const NeedlePath path = random_path(rng, std::numeric_limits<double>::infinity());
      const CircleFitSummary s = fit_circle(noisy_arc(path, sigma, rng));
      EXPECT_EQ(s.status, FitStatus::kDegenerate) << s.BriefReport();
      if (s.status == FitStatus::kDegenerate) ++degenerate;
      if (std::isfinite(s.curvature_se)) {
        EXPECT_LT(s.curvature, 4.0 * s.curvature_se);
      }
    }
    EXPECT_EQ(degenerate, 50);
  }
}

TEST(CircleFit, BarelyBentIsStraightButStronglyBentIsNot) {
  std::mt19937 rng(9);
  // r = 20 m: sagitta over 150 mm is 0.14 mm, invisible under 1 mm noise.
  const CircleFitSummary flat = fit_circle(noisy_arc(random_path(rng, 20.0), 0.001, rng));
  EXPECT_EQ(flat.status, FitStatus::kDegenerate) << flat.BriefReport();
  // The same bend under 0.01 mm noise is resolvable.
  const CircleFitSummary fine = fit_circle(noisy_arc(random_path(rng, 20.0), 0.00001, rng));
  ASSERT_EQ(fine.status, FitStatus::kOk) << fine.BriefReport();
  EXPECT_LT(std::abs(fine.radius - 20.0), 4.5 * fine.radius_se);
}

TEST(CircleFit, TooFewPoints) {
  std::mt19937 rng(10);
  auto pts = noisy_arc(random_path(rng, kR), 0.001, rng);
  pts.resize(9);
  CircleFitSummary s = fit_circle(pts);  // default min_points = 10
  EXPECT_EQ(s.status, FitStatus::kTooFewPoints);
  EXPECT_EQ(s.num_points, 9);

  pts = noisy_arc(random_path(rng, kR), 0.001, rng);
  pts.resize(12);
  for (int i = 0; i < 4; ++i) pts[static_cast<size_t>(3 * i)].y() = std::nan("");
  s = fit_circle(pts);
  EXPECT_EQ(s.status, FitStatus::kTooFewPoints);
  EXPECT_EQ(s.num_points, 8);
  EXPECT_EQ(s.num_nonfinite_dropped, 4);
}

TEST(CircleFit, NonFinitePointsAreDroppedAndCounted) {
  std::mt19937 rng(11);
  const auto clean = noisy_arc(random_path(rng, kR), 0.001, rng);
  auto dirty = clean;
  dirty.insert(dirty.begin() + 40, Eigen::Vector3d(std::nan(""), 0, 0));
  dirty.insert(dirty.begin() + 90, Eigen::Vector3d(0, std::numeric_limits<double>::infinity(), 0));
  dirty.push_back(Eigen::Vector3d::Constant(std::nan("")));
  const CircleFitSummary a = fit_circle(clean);
  const CircleFitSummary b = fit_circle(dirty);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(b.num_nonfinite_dropped, 3);
  EXPECT_EQ(b.num_points, a.num_points);
  EXPECT_DOUBLE_EQ(b.radius, a.radius);
  EXPECT_DOUBLE_EQ(b.radius_se, a.radius_se);
}

TEST(CircleFit, Reports) {
  std::mt19937 rng(12);
  const CircleFitSummary s = fit_circle(noisy_arc(random_path(rng, kR), 0.001, rng));
  ASSERT_TRUE(s.ok());
  const std::string brief = s.BriefReport();
  EXPECT_NE(brief.find("OK"), std::string::npos) << brief;
  EXPECT_NE(brief.find("CONVERGENCE"), std::string::npos) << brief;
  EXPECT_EQ(brief.find('\n'), std::string::npos);
  const std::string full = s.FullReport();
  for (const char* key : {"radius SE", "curvature", "CAUCHY", "PLANE_THEN_CIRCLE", "RMS out-of-plane", "iterations"}) {
    EXPECT_NE(full.find(key), std::string::npos) << key << "\n" << full;
  }
  std::vector<Eigen::Vector3d> line;
  for (int i = 0; i < 20; ++i) line.push_back(Eigen::Vector3d(0.001 * i, 0, 0));
  EXPECT_NE(fit_circle(line).BriefReport().find("DEGENERATE"), std::string::npos);
}

}  // namespace
}  // namespace pliant::curvature_fit
