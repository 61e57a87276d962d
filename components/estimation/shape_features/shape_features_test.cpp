// Unit tests of the Fourier (eqs. 4.2-4.7) and learned (ch. 5, PCA) shape features.
#include "estimation/shape_features/contour.hpp"
#include "estimation/shape_features/fourier_features.hpp"
#include "estimation/shape_features/learned_features.hpp"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <Eigen/QR>
#include <Eigen/SVD>

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <random>

namespace pliant::dlo {
namespace {

Eigen::VectorXd random_coefficients(int N, std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::VectorXd s(4 * N + 2);
  for (int j = 0; j < 2 * N; ++j) {
    s(j) = 200.0 * n(rng) / (1 + j / 2);          // u: a_j, b_j decaying with j
    s(2 * N + 1 + j) = 150.0 * n(rng) / (1 + j / 2);  // v: c_j, d_j
  }
  s(2 * N) = 968.0;   // e: image centre u
  s(4 * N + 1) = 728.0;  // f: image centre v
  return s;
}

TEST(ContourTest, StackIsInterleavedAndInvertible) {
  Contour c(3, 2);
  c << 1, 2, 3, 4, 5, 6;
  const Eigen::VectorXd s = stack(c);
  ASSERT_EQ(s.size(), 6);
  EXPECT_EQ(s(0), 1);
  EXPECT_EQ(s(1), 2);
  EXPECT_EQ(s(2), 3);
  EXPECT_EQ(s(5), 6);
  EXPECT_EQ(unstack(s), c);
  EXPECT_THROW(unstack(Eigen::VectorXd::Zero(5)), std::invalid_argument);
}

TEST(ContourTest, AverageShapeErrorIsMeanPointDistance) {
  Contour a = Contour::Zero(4, 2), b = Contour::Zero(4, 2);
  b(0, 0) = 3;
  b(0, 1) = 4;  // 5 px
  b(3, 1) = 1;  // 1 px
  EXPECT_DOUBLE_EQ(average_shape_error(a, b), 1.5);
  EXPECT_DOUBLE_EQ(rms_point_distance(a, b), std::sqrt(26.0 / 4.0));
  EXPECT_THROW(average_shape_error(a, Contour::Zero(3, 2)), std::invalid_argument);
  b(1, 0) = NAN;
  EXPECT_THROW(average_shape_error(a, b), std::invalid_argument);
}

TEST(ContourTest, ArcLengthResamplingRemovesParametrisationError) {
  // The same quarter circle sampled unequally (as a perspective projection of equally spaced
  // world points would be) and equally: the point-to-point error vanishes after resampling.
  const int K = 100;
  Contour uneven(K, 2), even(K, 2);
  for (int i = 0; i < K; ++i) {
    const double t = static_cast<double>(i) / (K - 1);
    const double a_uneven = 0.5 * M_PI * t * t, a_even = 0.5 * M_PI * t;
    uneven.row(i) << 500 * std::cos(a_uneven), 500 * std::sin(a_uneven);
    even.row(i) << 500 * std::cos(a_even), 500 * std::sin(a_even);
  }
  EXPECT_GT(average_shape_error(uneven, even), 50.0);
  const Contour r = resample_arc_length(uneven, K);
  EXPECT_LT(average_shape_error(r, even), 0.05);
  EXPECT_LT((r.row(0) - even.row(0)).norm(), 1e-9);
  EXPECT_LT((r.row(K - 1) - even.row(K - 1)).norm(), 1e-9);
  EXPECT_EQ(resample_arc_length(even, 7).rows(), 7);
  EXPECT_THROW(resample_arc_length(Contour::Zero(1, 2), 5), std::invalid_argument);
}

TEST(FourierFeaturesTest, FitReproducesCurveFromKnownCoefficients) {
  std::mt19937 rng(4);
  for (int N : {1, 3, 6, 10}) {
    FourierOptions o;
    o.order = N;
    FourierFeatures ff(o);
    const Eigen::VectorXd s_true = random_coefficients(N, rng);
    const int K = 100;
    const Contour curve = ff.reconstruct(s_true, K);
    // The curve is the model of eq. 4.2 evaluated at rho_i = (i-1) pi / K: check one point by hand.
    const double rho = M_PI * 7 / K;
    double u7 = s_true(2 * N);
    for (int j = 1; j <= N; ++j) u7 += s_true(2 * (j - 1)) * std::cos(j * rho) + s_true(2 * (j - 1) + 1) * std::sin(j * rho);
    EXPECT_NEAR(curve(7, 0), u7, 1e-9);
    const FourierFit fit = ff.fit(curve);
    ASSERT_EQ(fit.s.size(), 4 * N + 2);
    // The half-period basis is ill-conditioned (cond(F) ~ 5.7^N, README section 2): allow the
    // rounding that conditioning implies, i.e. a few eps * cond * |s|.
    const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXd>(ff.regressor(K)).singularValues();
    const double tol = 1e-13 * sv(0) / sv(sv.size() - 1) * s_true.norm();
    EXPECT_LT((fit.s - s_true).cwiseAbs().maxCoeff(), tol) << "N = " << N;
    EXPECT_LT(fit.reconstruction_error_px, 1e-9);
    // Same solution as the stacked G^+ C' of eq. 4.6.
    const Eigen::MatrixXd G = ff.stacked_regressor(K);
    const Eigen::VectorXd s_g = G.colPivHouseholderQr().solve(stack(curve));
    EXPECT_LT((s_g - fit.s).cwiseAbs().maxCoeff(), tol);
    Eigen::FullPivLU<Eigen::MatrixXd> lu(G);
    EXPECT_EQ(lu.rank(), 4 * N + 2);
  }
}

TEST(FourierFeaturesTest, NoisyCurveReconstructionErrorMatchesNoise) {
  std::mt19937 rng(7);
  FourierFeatures ff({4, 1e-8});
  const Eigen::VectorXd s_true = random_coefficients(4, rng);
  Contour c = ff.reconstruct(s_true, 200);
  std::normal_distribution<double> noise(0.0, 0.5);
  for (Eigen::Index i = 0; i < c.rows(); ++i) {
    c(i, 0) += noise(rng);
    c(i, 1) += noise(rng);
  }
  const FourierFit fit = ff.fit(c);
  // Residual RMS of a LS fit with p = 9 parameters per coordinate: sigma sqrt(2 (K - p) / K).
  EXPECT_NEAR(fit.reconstruction_error_px, 0.5 * std::sqrt(2.0 * (200 - 9) / 200.0), 0.06);
  // The fitted curve is close to the true one (error ~ sigma sqrt(2 p / K) = 0.15 px) ...
  EXPECT_LT(rms_point_distance(ff.reconstruct(fit.s, 200), ff.reconstruct(s_true, 200)), 0.25);
  // ... but single coefficients are not: their noise is up to sigma / sigma_min(F), ~19 px at
  // N = 4, K = 200 (the conditioning of eq. 4.2 on a half period; README section 2).
  const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXd>(ff.regressor(200)).singularValues();
  EXPECT_LT((fit.s - s_true).cwiseAbs().maxCoeff(), 4.0 * 0.5 / sv(sv.size() - 1));
  EXPECT_GT((fit.s - s_true).cwiseAbs().maxCoeff(), 0.5);
}

TEST(FourierFeaturesTest, RankDeficientInputIsRefusedWithReason) {
  FourierFeatures ff({6, 1e-8});  // needs K >= 13
  std::string why;
  EXPECT_FALSE(ff.CheckRank(12, &why));
  EXPECT_NE(why.find("2N+1 = 13"), std::string::npos) << why;
  EXPECT_TRUE(ff.CheckRank(13, &why));
  Contour small = Contour::Random(12, 2);
  try {
    ff.fit(small);
    ADD_FAILURE() << "fit of 12 points with N = 6 must throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("rank(G) < 4N+2"), std::string::npos) << e.what();
  }
  // Exactly 2N+1 points: interpolation, zero residual.
  std::mt19937 rng(1);
  const Eigen::VectorXd s = random_coefficients(6, rng);
  const FourierFit fit = ff.fit(ff.reconstruct(s, 13));
  EXPECT_LT((fit.s - s).cwiseAbs().maxCoeff(), 1e-6);
  // A refusal does not poison the cache: a good K still works after a bad one.
  EXPECT_THROW(ff.fit(Contour::Random(5, 2)), std::invalid_argument);
  EXPECT_NO_THROW(ff.fit(ff.reconstruct(s, 100)));
  // Numerical rank: a very demanding min_rcond rejects even K >= 2N+1.
  FourierFeatures strict({6, 0.9});
  EXPECT_FALSE(strict.CheckRank(13, &why));
  EXPECT_NE(why.find("numerically"), std::string::npos) << why;
  Contour bad = ff.reconstruct(s, 100);
  bad(3, 1) = INFINITY;
  EXPECT_THROW(ff.fit(bad), std::invalid_argument);
  EXPECT_THROW(FourierFeatures({0, 1e-8}), std::invalid_argument);
}

TEST(FourierFeaturesTest, OrthonormalCoordinatesSameFitWhiteNoise) {
  std::mt19937 rng(9);
  FourierOptions o;
  o.order = 6;
  FourierFeatures raw(o);
  o.orthonormal = true;
  FourierFeatures ortho(o);
  const Eigen::VectorXd s_true = random_coefficients(6, rng);
  const Contour curve = raw.reconstruct(s_true, 100);
  const FourierFit a = raw.fit(curve), b = ortho.fit(curve);
  // Same fitted curve, coordinates related by R: |s_ortho| = |fitted curve| per coordinate.
  EXPECT_LT(rms_point_distance(ortho.reconstruct(b.s, 100), curve), 1e-8);
  EXPECT_LT(b.reconstruction_error_px, 1e-8);
  const Eigen::MatrixXd Q = ortho.basis(100);
  EXPECT_LT((Q.transpose() * Q - Eigen::MatrixXd::Identity(13, 13)).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR(b.s.head(13).norm(), curve.col(0).norm(), 1e-6 * curve.col(0).norm());
  // Pixel noise sigma gives feature noise sigma (not sigma / sigma_min(F)).
  std::normal_distribution<double> n(0.0, 0.5);
  double acc_raw = 0, acc_ortho = 0;
  for (int trial = 0; trial < 200; ++trial) {
    Contour c = curve;
    for (Eigen::Index i = 0; i < c.rows(); ++i) {
      c(i, 0) += n(rng);
      c(i, 1) += n(rng);
    }
    acc_ortho += (ortho.fit(c).s - b.s).squaredNorm();
    acc_raw += (raw.fit(c).s - a.s).squaredNorm();
  }
  const double rms_ortho = std::sqrt(acc_ortho / (200 * 26)), rms_raw = std::sqrt(acc_raw / (200 * 26));
  EXPECT_NEAR(rms_ortho, 0.5, 0.03);
  EXPECT_GT(rms_raw, 20 * rms_ortho);
}

// Synthetic deformable contours: c = c0 + B A r with B a 2K x 3 basis of deformations and A a
// 3 x 6 map from the gripper pose, plus pixel noise: the local contour changes span 3 dims.
struct SyntheticSubspace {
  int K = 100;
  Eigen::VectorXd c0;
  Eigen::MatrixXd B;
  Eigen::Matrix<double, 3, 6> A;
  SyntheticSubspace() {
    c0.resize(2 * K);
    B.resize(2 * K, 3);
    for (int i = 0; i < K; ++i) {
      const double t = static_cast<double>(i) / (K - 1);
      c0(2 * i) = 400 + 800 * t;
      c0(2 * i + 1) = 700 + 150 * std::sin(M_PI * t);
      B(2 * i, 0) = 1.0;  // translation in u
      B(2 * i + 1, 0) = 0.0;
      B(2 * i, 1) = 0.0;
      B(2 * i + 1, 1) = std::sin(M_PI * t);  // sag
      B(2 * i, 2) = std::sin(2 * M_PI * t);  // S-bend
      B(2 * i + 1, 2) = std::cos(2 * M_PI * t);
    }
    A << 1500, 0, 50, 1500, 0, -50,  //
        0, 800, 100, 0, 800, 100,     //
        0, 0, 200, 300, 0, -200;
  }
  Contour sample(const LearnedFeatures::Pose& r, double noise, std::mt19937& rng) const {
    std::normal_distribution<double> n(0.0, noise > 0 ? noise : 1.0);
    Eigen::VectorXd c = c0 + B * (A * r);
    if (noise > 0)
      for (Eigen::Index j = 0; j < c.size(); ++j) c(j) += n(rng);
    return unstack(c);
  }
  static LearnedFeatures::Pose random_pose(std::mt19937& rng) {
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    LearnedFeatures::Pose r;
    r << 0.025 * u(rng), 0.025 * u(rng), 0.087 * u(rng), 0.025 * u(rng), 0.025 * u(rng), 0.087 * u(rng);
    return r;
  }
};

double subspace_distance(const Eigen::MatrixXd& P /* k x d rows orthonormal */, const Eigen::MatrixXd& B) {
  // Largest sine of the principal angles between span(B) and span(P^T).
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(B);
  const Eigen::MatrixXd Q = qr.householderQ() * Eigen::MatrixXd::Identity(B.rows(), B.cols());
  const Eigen::MatrixXd resid = Q - P.transpose() * (P * Q);
  return Eigen::JacobiSVD<Eigen::MatrixXd>(resid).singularValues()(0);
}

TEST(LearnedFeaturesTest, DimensionByExplainedVariance) {
  Eigen::VectorXd e(4);
  e << 4, 3, 2, 1;
  EXPECT_EQ(dimension_by_explained_variance(e, 0.7, 1, 6), 2);  // (4+3)/10 = 0.7
  EXPECT_EQ(dimension_by_explained_variance(e, 0.71, 1, 6), 3);
  EXPECT_EQ(dimension_by_explained_variance(e, 1.0, 1, 6), 4);
  EXPECT_EQ(dimension_by_explained_variance(e, 1.0, 1, 2), 2);   // clamped by kmax
  EXPECT_EQ(dimension_by_explained_variance(e, 0.1, 3, 6), 3);   // raised to kmin
  Eigen::VectorXd r(3);
  r << 5, 1e-30, 0;
  EXPECT_EQ(dimension_by_explained_variance(r, 1.0, 2, 6), 1);  // clamped to the numerical rank
  EXPECT_EQ(dimension_by_explained_variance(Eigen::VectorXd::Zero(3), 0.9, 1, 6), 0);
  EXPECT_THROW(dimension_by_explained_variance(e, 0.0, 1, 6), std::invalid_argument);
}

TEST(LearnedFeaturesTest, LearnsTheSubspaceOfSyntheticDeformations) {
  std::mt19937 rng(11);
  SyntheticSubspace sub;
  LearnedOptions o;
  o.explained_variance = 0.99;  // 3 true directions + noise: 0.99 must keep exactly the 3
  LearnedFeatures lf(o);
  int learned = 0;
  for (int j = 0; j <= 10; ++j) {  // start + 10 random motions (Fig. 5.4's protocol)
    const auto r = SyntheticSubspace::random_pose(rng);
    learned += lf.add_sample(sub.sample(r, 0.3, rng), r) ? 1 : 0;
  }
  ASSERT_TRUE(lf.ready());
  EXPECT_EQ(learned, 10 - o.min_pairs + 1);  // first learn at min_pairs pairs, then adapt on each
  EXPECT_EQ(lf.dimension(), 3);
  EXPECT_GT(lf.explained_variance(), 0.99);
  EXPECT_EQ(lf.window_used(), 10);
  EXPECT_LT(subspace_distance(lf.basis(), sub.B), 0.04);  // 0.3 px noise over 10 small motions
  // Rows of P orthonormal.
  EXPECT_LT((lf.basis() * lf.basis().transpose() - Eigen::MatrixXd::Identity(3, 3)).cwiseAbs().maxCoeff(), 1e-10);
  // A new (noise-free) shape of the family is reconstructed from its 3 features to well under 1 px.
  const Contour c = sub.sample(SyntheticSubspace::random_pose(rng), 0.0, rng);
  EXPECT_LT(lf.reconstruction_error(c), 0.6);
  // Feature differences = projection of contour differences (s* - s = P (c* - c)).
  const Contour c2 = sub.sample(SyntheticSubspace::random_pose(rng), 0.0, rng);
  const Eigen::VectorXd ds = lf.project(c2) - lf.project(c);
  EXPECT_LT((ds - lf.basis() * (stack(c2) - stack(c))).norm(), 1e-9);
}

TEST(LearnedFeaturesTest, SmallControllableDirectionsSurviveALongPath) {
  // A long straight path (large variance along one direction) followed by the window: the
  // motion-normalised differences keep all 3 controllable directions.
  std::mt19937 rng(12);
  SyntheticSubspace sub;
  LearnedFeatures lf;
  LearnedFeatures::Pose r = LearnedFeatures::Pose::Zero();
  for (int j = 0; j <= 10; ++j) {
    const auto p = SyntheticSubspace::random_pose(rng);
    lf.add_sample(sub.sample(p, 0.0, rng), p);
    r = p;
  }
  for (int j = 0; j < 6; ++j) {  // servo-like steps along one direction: not exciting
    r(0) += 0.01;
    lf.add_sample(sub.sample(r, 0.0, rng), r);
  }
  ASSERT_TRUE(lf.ready());
  EXPECT_EQ(lf.dimension(), 3);
  EXPECT_GT(lf.window_used(), 10);  // extended back to exciting pairs
  EXPECT_LT(subspace_distance(lf.basis(), sub.B), 1e-6);
}

TEST(LearnedFeaturesTest, AdaptationTransitionMapsOldDifferencesIntoNewModel) {
  std::mt19937 rng(5);
  SyntheticSubspace sub;
  LearnedFeatures lf;
  for (int j = 0; j < 8; ++j) {
    const auto r = SyntheticSubspace::random_pose(rng);
    lf.add_sample(sub.sample(r, 0.0, rng), r);
  }
  ASSERT_TRUE(lf.ready());
  const Eigen::MatrixXd P_old = lf.basis();
  const auto v_old = lf.version();
  const Contour a = sub.sample(SyntheticSubspace::random_pose(rng), 0.0, rng);
  const Contour b = sub.sample(SyntheticSubspace::random_pose(rng), 0.0, rng);
  const Eigen::VectorXd d_old = lf.project(b) - lf.project(a);
  const auto r = SyntheticSubspace::random_pose(rng);
  ASSERT_TRUE(lf.add_sample(sub.sample(r, 0.0, rng), r));
  EXPECT_EQ(lf.version(), v_old + 1);
  EXPECT_EQ(lf.previous_version(), v_old);
  ASSERT_EQ(lf.transition().rows(), lf.dimension());
  ASSERT_EQ(lf.transition().cols(), P_old.rows());
  const Eigen::VectorXd d_new = lf.project(b) - lf.project(a);
  EXPECT_LT((lf.transition() * d_old - d_new).norm(), 1e-8 * d_new.norm());
  // Sign alignment keeps the transition close to the identity when the subspace is unchanged.
  EXPECT_GT(lf.transition().diagonal().minCoeff(), 0.0);
}

TEST(LearnedFeaturesTest, DegenerateAndBadInputs) {
  std::mt19937 rng(3);
  SyntheticSubspace sub;
  LearnedFeatures lf;
  const auto r = SyntheticSubspace::random_pose(rng);
  const Contour c = sub.sample(r, 0.0, rng);
  for (int j = 0; j < 10; ++j) EXPECT_FALSE(lf.add_sample(c, r));  // no motion: nothing to learn
  EXPECT_FALSE(lf.ready());
  EXPECT_EQ(lf.samples(), 1u);
  EXPECT_NE(lf.last_reason().find("min_motion"), std::string::npos) << lf.last_reason();
  EXPECT_THROW(lf.project(c), std::logic_error);
  EXPECT_THROW(lf.add_sample(Contour::Zero(50, 2), r), std::invalid_argument);  // K mismatch
  Contour nan = c;
  nan(0, 0) = NAN;
  EXPECT_THROW(lf.add_sample(nan, r), std::invalid_argument);
  // Motions that do not change the contour: no model.
  LearnedFeatures still;
  for (int j = 0; j < 10; ++j) still.add_sample(c, SyntheticSubspace::random_pose(rng));
  EXPECT_FALSE(still.ready());
  EXPECT_NE(still.last_reason().find("did not change"), std::string::npos) << still.last_reason();
  lf.reset();
  EXPECT_NO_THROW(lf.add_sample(Contour::Zero(50, 2), r));  // new K after reset
  LearnedOptions bad;
  bad.window = 3;
  EXPECT_THROW(LearnedFeatures{bad}, std::invalid_argument);
}

}  // namespace
}  // namespace pliant::dlo

TEST(ContourFile, RoundTripAndFormats) {
  const std::string path = ::testing::TempDir() + "contour_file_test.txt";
  pliant::dlo::Contour c(3, 2);
  c << 1.5, 2.25, 100.0, -3.0, 1935.125, 1455.5;
  pliant::dlo::write_contour_file(path, c);
  const pliant::dlo::Contour r = pliant::dlo::read_contour_file(path);
  ASSERT_EQ(r.rows(), 3);
  EXPECT_LT((r - c).cwiseAbs().maxCoeff(), 1e-6);
  auto write = [&](const std::string& text) {
    std::FILE* f = std::fopen(path.c_str(), "w");
    std::fputs(text.c_str(), f);
    std::fclose(f);
  };
  write("u_px,v_px\n# a comment\n\n10,20\r\n 30 ; 40 \n");  // header, CSV, CRLF, semicolons
  const pliant::dlo::Contour h = pliant::dlo::read_contour_file(path);
  ASSERT_EQ(h.rows(), 2);
  EXPECT_EQ(h(1, 0), 30.0);
  EXPECT_EQ(h(1, 1), 40.0);
  auto message = [&](const std::string& text) {
    write(text);
    try {
      pliant::dlo::read_contour_file(path);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("no throw");
  };
  EXPECT_NE(message("1 2\n3 x\n").find("line 2: not a number"), std::string::npos) << message("1 2\n3 x\n");
  EXPECT_NE(message("1 2\n3 4 5\n").find("line 2: expected 2 values"), std::string::npos);
  EXPECT_NE(message("1 2\nnan 4\n").find("line 2: non-finite"), std::string::npos);
  EXPECT_NE(message("# only\n1 2\n").find("1 point(s), needs at least 2"), std::string::npos);
  EXPECT_NE(message("").find("0 point(s)"), std::string::npos);
  std::remove(path.c_str());
  EXPECT_THROW(pliant::dlo::read_contour_file(path), std::runtime_error);  // missing
  EXPECT_THROW(pliant::dlo::write_contour_file("/nonexistent-dir/x.txt", c), std::runtime_error);
}
