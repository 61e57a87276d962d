// Unit and statistical tests of the needle EKF. The Monte Carlo tests simulate the
// truth with the model's exact SE(3) arc plus white process noise drawn from the same Q
// the filter assumes, and tracker samples drawn from the same R: under those conditions
// a correct filter must be consistent (NEES/NIS chi-square tests, Bar-Shalom et al.,
// "Estimation with Applications to Tracking and Navigation", sec. 5.4), and a
// deliberately mistuned one must fail the same test.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Eigenvalues>

#include "estimation/needle_ekf/chi_square.hpp"
#include "estimation/needle_ekf/ekf.hpp"
#include "estimation/needle_ekf/malloc_counter.hpp"
#include "models/needle/needle_model.hpp"

namespace pliant::estimation {
namespace {

namespace nm = pliant::needle;

constexpr double kPi = 3.14159265358979323846;
constexpr double kKappa = 1.0 / 0.121;  // dissertation's identified curvature, 1/m
constexpr double kDt = 0.025;           // Aurora update period (~40 Hz), s

// Stochastic tests use fixed seeds (deterministic CI); PLIANT_TEST_SEED=<n> shifts them
// all, to check that an assertion is not tuned to one lucky draw.
std::uint64_t seed(std::uint64_t base) {
  const char* env = std::getenv("PLIANT_TEST_SEED");
  return base + (env ? 1000003ull * std::strtoull(env, nullptr, 10) : 0ull);
}

State make_state(double x, double y, double z, double a, double b, double g) {
  State q;
  q << x, y, z, a, b, g;
  return q;
}

// Experiment start pose of ch. VI: (0, 0, 0, 3 deg, 5 deg, 5 deg).
State start_pose() { return make_state(0, 0, 0, 3 * kDegToRad, 5 * kDegToRad, 5 * kDegToRad); }

// Pose distance that is blind to the Euler representation: |dp| + rotation angle.
double pose_distance(const State& a, const State& b) {
  const Eigen::Matrix3d dR = nm::rotation(a).transpose() * nm::rotation(b);
  return (a.head<3>() - b.head<3>()).norm() + Eigen::AngleAxisd(dR).angle();
}

Covariance random_spd(std::mt19937_64& rng, double scale) {
  std::normal_distribution<double> n(0.0, 1.0);
  Covariance A;
  for (int i = 0; i < 36; ++i) A(i) = n(rng);
  return scale * (A * A.transpose() + 0.5 * Covariance::Identity());
}

// ---------------------------------------------------------------- statistics helpers

TEST(ChiSquare, NormalQuantileMatchesTable) {
  EXPECT_NEAR(normal_quantile(0.5), 0.0, 1e-15);
  EXPECT_NEAR(normal_quantile(0.975), 1.959963984540054, 1e-12);
  EXPECT_NEAR(normal_quantile(0.025), -1.959963984540054, 1e-12);
  EXPECT_NEAR(normal_quantile(0.9999), 3.719016485455681, 1e-11);
  EXPECT_NEAR(normal_quantile(1e-10), -6.361340902404056, 1e-9);
  EXPECT_TRUE(std::isnan(normal_quantile(0.0)));
  EXPECT_TRUE(std::isnan(normal_quantile(1.0)));
}

TEST(ChiSquare, QuantileMatchesTableAndInvertsCdf) {
  struct Row {
    double p;
    int dof;
    double x;
  };
  // Reference values from the exact regularised incomplete gamma (mpmath, 15 digits).
  const Row rows[] = {{0.95, 5, 11.0704976935164},   {0.9999, 5, 25.7448319590561},
                      {0.001, 5, 0.210212602629219}, {0.95, 6, 12.591587243744},
                      {0.9999, 6, 27.8563412360142}, {0.975, 1, 5.02388618731489},
                      {0.025, 250, 208.097798145},   {0.975, 250, 295.688628178786},
                      {0.025, 300, 253.91232260249}, {0.975, 300, 349.874468829915}};
  for (const Row& r : rows) {
    const double x = chi_square_quantile(r.p, r.dof);
    EXPECT_NEAR(x, r.x, 1e-9 * r.x) << "p=" << r.p << " dof=" << r.dof;
    EXPECT_NEAR(chi_square_cdf(x, r.dof), r.p, 1e-10) << "p=" << r.p << " dof=" << r.dof;
  }
  // Wilson-Hilferty alone is fine at high dof but not for a chi2(5) gate.
  EXPECT_NEAR(chi_square_quantile_wilson_hilferty(0.975, 300), 349.874469, 0.01);
  EXPECT_GT(std::abs(chi_square_quantile_wilson_hilferty(0.9999, 5) - 25.744832), 0.3);
  EXPECT_TRUE(std::isnan(chi_square_quantile(1.0, 5)));
  EXPECT_TRUE(std::isnan(chi_square_quantile(0.5, 0)));
}

// ---------------------------------------------------------------- options

TEST(Options, DefaultsAreValidAndMatchTheAuroraSpec) {
  NeedleEkf::Options o;
  std::string why;
  EXPECT_TRUE(o.IsValid(&why)) << why;
  EXPECT_DOUBLE_EQ(o.position_sigma_m, 1e-3);
  EXPECT_NEAR(o.axis_sigma_rad, 0.5 * kPi / 180.0, 1e-15);
}

TEST(Options, EachBadFieldIsNamed) {
  struct Case {
    const char* field;
    void (*spoil)(NeedleEkf::Options&);
  };
  const Case cases[] = {
      {"q_diag[2]", [](NeedleEkf::Options& o) { o.q_diag[2] = -1.0; }},
      {"q_diag[5]", [](NeedleEkf::Options& o) { o.q_diag[5] = std::nan(""); }},
      {"p0_diag[4]", [](NeedleEkf::Options& o) { o.p0_diag[4] = 0.0; }},
      {"position_sigma_m", [](NeedleEkf::Options& o) { o.position_sigma_m = 0.0; }},
      {"axis_sigma_rad", [](NeedleEkf::Options& o) { o.axis_sigma_rad = 2.0; }},
      {"angle_sigma_rad", [](NeedleEkf::Options& o) { o.angle_sigma_rad = -1.0; }},
      {"gate_probability", [](NeedleEkf::Options& o) { o.gate_probability = 1.0; }},
      {"max_step_s", [](NeedleEkf::Options& o) { o.max_step_s = std::nan(""); }},
      {"max_prediction_s", [](NeedleEkf::Options& o) { o.max_prediction_s = 1e-3; }},
      {"min_cos_beta", [](NeedleEkf::Options& o) { o.min_cos_beta = 0.0; }},
      {"axis_norm_tolerance", [](NeedleEkf::Options& o) { o.axis_norm_tolerance = 1.5; }},
  };
  for (const Case& c : cases) {
    NeedleEkf::Options o;
    c.spoil(o);
    std::string why;
    EXPECT_FALSE(o.IsValid(&why)) << c.field;
    EXPECT_NE(why.find(c.field), std::string::npos) << c.field << ": " << why;
    EXPECT_FALSE(o.IsValid(nullptr));
    try {
      NeedleEkf ekf(o);
      ADD_FAILURE() << "constructor accepted bad " << c.field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(c.field), std::string::npos) << e.what();
    }
  }
  NeedleEkf::Options o;
  o.gate_enabled = false;
  o.gate_probability = 7.0;  // irrelevant with the gate off
  EXPECT_TRUE(o.IsValid(nullptr));
}

// ---------------------------------------------------------------- Jacobians

TEST(Jacobians, ModelFMatchesCentralDifferences) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> ang(-3.0, 3.0), beta(-1.2, 1.2), pos(-0.1, 0.1);
  const double h = 1e-6;
  for (int trial = 0; trial < 50; ++trial) {
    const State q = make_state(pos(rng), pos(rng), pos(rng), ang(rng), beta(rng), ang(rng));
    const nm::StateJacobian F = nm::g1_jacobian(q, kKappa);
    nm::StateJacobian Ffd;
    for (int j = 0; j < 6; ++j) {
      State dq = State::Zero();
      dq[j] = h;
      Ffd.col(j) = (nm::g1(q + dq, kKappa) - nm::g1(q - dq, kKappa)) / (2 * h);
    }
    EXPECT_LT((F - Ffd).cwiseAbs().maxCoeff(), 1e-7 * (1.0 + F.cwiseAbs().maxCoeff()))
        << "q = " << q.transpose() << "\nF =\n"
        << F << "\nFD =\n"
        << Ffd;
  }
}

TEST(Jacobians, FiveDofMeasurementJacobianMatchesCentralDifferences) {
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> ang(-3.0, 3.0), beta(-1.5, 1.5), pos(-0.1, 0.1);
  const double h = 1e-6;
  for (int trial = 0; trial < 100; ++trial) {
    const State q0 = make_state(pos(rng), pos(rng), pos(rng), ang(rng), beta(rng), ang(rng));
    const Eigen::Vector3d a0 = nm::heading(q0);
    const TangentBasis B = tangent_basis(a0);
    auto h5 = [&](const State& q) {
      Eigen::Matrix<double, 5, 1> y;
      y.head<3>() = q.head<3>();
      y.tail<2>() = axis_residual(a0, B, nm::heading(q));
      return y;
    };
    const Jacobian5 H = position_axis_jacobian(q0, B);
    Jacobian5 Hfd;
    for (int j = 0; j < 6; ++j) {
      State dq = State::Zero();
      dq[j] = h;
      Hfd.col(j) = (h5(q0 + dq) - h5(q0 - dq)) / (2 * h);
    }
    EXPECT_LT((H - Hfd).cwiseAbs().maxCoeff(), 1e-8) << "H =\n" << H << "\nFD =\n" << Hfd;
    // Roll is invisible to the coil: the gamma column must vanish.
    EXPECT_EQ(H.col(5).cwiseAbs().maxCoeff(), 0.0);
  }
}

TEST(Jacobians, CurvatureColumnOfFMatchesCentralDifferences) {
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> ang(-3.0, 3.0), beta(-1.2, 1.2), pos(-0.1, 0.1), delta(-0.2, 0.2);
  const double h = 1e-6;
  for (int trial = 0; trial < 50; ++trial) {
    const State q = make_state(pos(rng), pos(rng), pos(rng), ang(rng), beta(rng), ang(rng));
    const double d = delta(rng);  // the column does not depend on where delta is
    const State fd = (nm::g1(q, kKappa * (1.0 + d + h)) - nm::g1(q, kKappa * (1.0 + d - h))) / (2 * h);
    const State col = g1_curvature_derivative(q, kKappa);
    EXPECT_LT((col - fd).cwiseAbs().maxCoeff(), 1e-7 * (1.0 + col.cwiseAbs().maxCoeff())) << col.transpose();
    EXPECT_EQ(col.head<3>().cwiseAbs().maxCoeff(), 0.0);
  }
}

// Phi = d propagate(q0, kKappa (1 + delta), u1 T, u2 T) / d (q0, delta) at delta = 0: central
// differences of the exact arc (6 x 7; the last column is the curvature error's).
Eigen::Matrix<double, 6, 7> arc_transition(const State& q0, double u1, double u2, double T) {
  Eigen::Matrix<double, 6, 7> Phi;
  const double h = 1e-6;
  for (int j = 0; j < 7; ++j) {
    State dq = State::Zero();
    double dd = 0.0;
    (j < 6 ? dq[j] : dd) = h;
    Phi.col(j) = state_error(nm::propagate(q0 + dq, kKappa * (1.0 + dd), u1 * T, u2 * T),
                             nm::propagate(q0 - dq, kKappa * (1.0 - dd), u1 * T, u2 * T)) /
                 (2 * h);
  }
  return Phi;
}

TEST(Propagation, AugmentedCovarianceFollowsTheLinearisedTransition) {
  // The 7-state filter with Q = 0: P(T) = Phi P0 Phi^T with Phi = d (propagate(q0, kappa
  // (1 + delta)), delta) / d (q0, delta), central differences of the exact arc. Pins the
  // curvature column of F and its coupling into every pose state.
  const State q0 = make_state(2e-3, 1e-3, -1e-3, 0.3, -0.4, 0.7);
  const double u1 = 4e-3, u2 = 0.8, T = 2.0;
  std::mt19937_64 rng(16);
  const Covariance P0 = random_spd(rng, 1e-4);
  NeedleEkf::Options o;
  o.q_diag.setZero();
  o.estimate_curvature = true;
  o.curvature_sd = 0.05;
  NeedleEkf ekf(o);
  ASSERT_TRUE(ekf.reset(q0, P0));
  EXPECT_EQ(ekf.curvature_scale(), 1.0);
  EXPECT_NEAR(ekf.curvature_scale_variance(), 0.05 * 0.05, 1e-18);
  ASSERT_EQ(ekf.predict(u1, u2, kKappa, T), PredictStatus::kOk);
  FullCovariance Phi = FullCovariance::Zero();
  Phi.topRows<6>() = arc_transition(q0, u1, u2, T);
  Phi(6, 6) = 1.0;
  FullCovariance P0full = FullCovariance::Zero();
  P0full.topLeftCorner<6, 6>() = P0;
  P0full(6, 6) = 0.05 * 0.05;
  const FullCovariance expected = Phi * P0full * Phi.transpose();
  EXPECT_LT((ekf.full_covariance() - expected).norm(), 1e-6 * expected.norm()) << "P =\n"
                                                                               << ekf.full_covariance()
                                                                               << "\nexpected =\n"
                                                                               << expected;
  // The marginal pose block is what covariance() and nees() use.
  EXPECT_EQ(ekf.covariance(), Covariance(ekf.full_covariance().topLeftCorner<6, 6>()));
}

TEST(Options, CurvatureStateFieldsAreValidated) {
  NeedleEkf::Options o;
  o.curvature_sd = 0.0;
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("curvature_sd"), std::string::npos) << why;
  o.curvature_sd = 0.03;
  o.curvature_psd = -1.0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("curvature_psd"), std::string::npos) << why;
  o.curvature_psd = std::nan("");
  EXPECT_FALSE(o.IsValid(nullptr));
  o.curvature_psd = 0.01;
  EXPECT_TRUE(o.IsValid(nullptr));
}

TEST(SensorModel, CurvatureDerivativeOfTheCoilOffsetMatchesCentralDifferences) {
  // d (m, a0) / d scale from sensor_offset(scale, &d) against central differences of the
  // composed shaft, first without rotation, then with the shaft spun while inserting
  // (second order in each sub-step's twist).
  for (const bool rotating : {false, true}) {
    NeedleEkf::Options o;
    o.coil_offset = 0.005;
    o.q_diag.setZero();
    NeedleEkf f(o);
    ASSERT_TRUE(f.reset(make_state(0.0, 0.0, 0.0, 0.05, 0.08, 0.1)));
    for (int k = 0; k < 400; ++k)
      ASSERT_EQ(f.predict(1e-3, rotating ? 1.5 * std::sin(0.37 * k) : 0.0, kKappa, 0.025), PredictStatus::kOk);
    SensorOffset d;
    const double s0 = 1.03, h = 1e-5;
    const SensorOffset at = f.sensor_offset(s0, &d);
    const SensorOffset plus = f.sensor_offset(s0 + h, nullptr), minus = f.sensor_offset(s0 - h, nullptr);
    const Eigen::Vector3d fd_m = (plus.m - minus.m) / (2 * h), fd_a = (plus.a0 - minus.a0) / (2 * h);
    const double tol = rotating ? 1e-2 : 1e-4;
    EXPECT_LT((d.m - fd_m).norm(), tol * fd_m.norm()) << "rotating " << rotating << ": " << d.m.transpose()
                                                      << " vs " << fd_m.transpose();
    EXPECT_LT((d.a0 - fd_a).norm(), tol * fd_a.norm()) << "rotating " << rotating << ": " << d.a0.transpose()
                                                       << " vs " << fd_a.transpose();
    // The derivative is the coil lag's: about kappa d per unit scale for a planar shaft.
    if (!rotating) {
      EXPECT_NEAR(fd_a.norm(), kKappa * o.coil_offset, 0.05 * kKappa * o.coil_offset);
    }
    // The default-argument overload is the current estimate (scale 1 here).
    EXPECT_LT((f.sensor_offset().a0 - f.sensor_offset(1.0, nullptr).a0).norm(), 1e-15);
    EXPECT_LT((at.a0 - at.a0.normalized()).norm(), 1e-12);
  }
}

TEST(SensorModel, CoilBehindTipMatchesExactArcAndDriverExtrapolation) {
  // The coil d behind the tip is where the exact model was d of insertion earlier
  // (no rotation); the driver reports coil + d * coil axis.
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> ang(-3.0, 3.0), beta(-1.2, 1.2), pos(-0.1, 0.1);
  const double d = 0.005;
  for (int trial = 0; trial < 50; ++trial) {
    const State q = make_state(pos(rng), pos(rng), pos(rng), ang(rng), beta(rng), ang(rng));
    const State coil = nm::propagate(q, kKappa, -d, 0.0);
    const SensorModel m = sensor_model(q, arc_sensor_offset(kKappa, d));
    EXPECT_LT((m.axis - nm::heading(coil)).norm(), 1e-12);
    EXPECT_LT((m.position - (coil.head<3>() + d * nm::heading(coil))).norm(), 1e-12);
    // The lag the model exists for: kappa d of axis tilt.
    EXPECT_NEAR(std::acos(std::clamp(m.axis.dot(nm::heading(q)), -1.0, 1.0)), kKappa * d, 1e-9);
  }
  // kappa -> 0 and d = 0 are the straight / at-the-tip limits.
  const State q = make_state(0.01, 0.02, 0.03, 0.3, -0.2, 0.7);
  EXPECT_LT((sensor_model(q, arc_sensor_offset(0.0, d)).position - q.head<3>()).norm(), 1e-15);
  EXPECT_LT((sensor_model(q, arc_sensor_offset(kKappa, 0.0)).axis - nm::heading(q)).norm(), 1e-15);
}

TEST(Jacobians, CoilOffsetSensorJacobianMatchesCentralDifferences) {
  std::mt19937_64 rng(22);
  std::uniform_real_distribution<double> ang(-3.0, 3.0), beta(-1.4, 1.4), pos(-0.1, 0.1);
  const double h = 1e-6, d = 0.005;
  for (int trial = 0; trial < 100; ++trial) {
    const State q0 = make_state(pos(rng), pos(rng), pos(rng), ang(rng), beta(rng), ang(rng));
    const SensorOffset off = arc_sensor_offset(kKappa, d);
    const SensorModel m0 = sensor_model(q0, off);
    const TangentBasis B = tangent_basis(m0.axis);
    auto h5 = [&](const State& q) {
      const SensorModel m = sensor_model(q, arc_sensor_offset(kKappa, d));
      Eigen::Matrix<double, 5, 1> y;
      y.head<3>() = m.position;
      y.tail<2>() = axis_residual(m0.axis, B, m.axis);
      return y;
    };
    const Jacobian5 H = sensor_jacobian(q0, off, B);
    Jacobian5 Hfd;
    for (int j = 0; j < 6; ++j) {
      State dq = State::Zero();
      dq[j] = h;
      Hfd.col(j) = (h5(q0 + dq) - h5(q0 - dq)) / (2 * h);
    }
    EXPECT_LT((H - Hfd).cwiseAbs().maxCoeff(), 1e-8) << "H =\n" << H << "\nFD =\n" << Hfd;
    // Behind a bent tip the coil axis depends on the bending plane: roll is observed.
    EXPECT_GT(H.col(5).tail<2>().norm(), 0.5 * kKappa * d);
  }
  // With the sensor at the tip the model is the original one.
  const State q = make_state(0.01, 0.02, 0.03, 0.3, -0.2, 0.7);
  const TangentBasis B = tangent_basis(nm::heading(q));
  EXPECT_LT((sensor_jacobian(q, SensorOffset{}, B) - position_axis_jacobian(q, B)).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(SensorModel, ShaftHistoryGivesTheCoilWhereTheTipWasCoilOffsetAgo) {
  // Insert with changing rotation; the filter's own state d of insertion ago (its coil
  // pose) must be what sensor_offset() reconstructs from the recorded increments.
  NeedleEkf::Options o;
  o.coil_offset = 0.005;
  o.q_diag.setZero();
  NeedleEkf f(o);
  ASSERT_TRUE(f.reset(make_state(0.0, 0.0, 0.0, 0.05, 0.08, 0.1)));
  std::vector<std::pair<double, State>> history;  // (depth, state)
  double depth = 0.0;
  const double dt = 0.025, u1 = 1e-3;
  for (int k = 0; k < 800; ++k) {
    history.emplace_back(depth, f.state());
    const double u2 = 1.5 * std::sin(0.37 * k) + (k % 97 == 0 ? 3.0 : 0.0);
    ASSERT_EQ(f.predict(k % 50 == 7 ? 0.0 : u1, u2, kKappa, dt), PredictStatus::kOk);
    if (k % 50 != 7) depth += u1 * dt;
    if (k < 300 || k % 40 != 0) continue;
    // The recorded state at depth - d (sub-steps are 25 ms = 25 um: pick the exact one).
    const double want = depth - o.coil_offset;
    const auto it = std::find_if(history.rbegin(), history.rend(),
                                 [&](const auto& h) { return std::abs(h.first - want) < 1e-9; });
    if (it == history.rend()) continue;
    const Eigen::Isometry3d T_coil = nm::pose(it->second);
    const SensorModel m = sensor_model(f.state(), f.sensor_offset());
    const Eigen::Vector3d axis = T_coil.linear().col(2);
    EXPECT_LT((m.axis - axis).norm(), 1e-7) << "k = " << k;
    EXPECT_LT((m.position - (T_coil.translation() + o.coil_offset * axis)).norm(), 1e-9) << "k = " << k;
  }
  // Right after a reset the shaft behind the tip is straight.
  ASSERT_TRUE(f.reset(make_state(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)));
  EXPECT_LT((f.sensor_offset().a0 - Eigen::Vector3d::UnitZ()).norm(), 1e-15);
}

TEST(Options, CoilOffsetIsValidated) {
  NeedleEkf::Options o;
  o.coil_offset = -1e-3;
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("coil_offset"), std::string::npos) << why;
  o.coil_offset = 0.005;
  EXPECT_TRUE(o.IsValid(nullptr));
}

TEST(Jacobians, SixDofInnovationIsIdentityWithWrapping) {
  // 6-DOF h(q) = q, so H = I; what needs pinning is that the wrapped innovation is the
  // derivative-consistent one across the +-pi seam.
  NeedleEkf::Options o;
  o.p0_diag.setConstant(1.0);
  o.gate_enabled = false;
  NeedleEkf ekf(o);
  ASSERT_TRUE(ekf.reset(make_state(0, 0, 0, kPi - 0.01, 0.1, -kPi + 0.01)));
  const Eigen::Vector3d angles(-kPi + 0.01, 0.1, kPi - 0.01);  // 0.02 rad away on each
  const UpdateResult r = ekf.update(Measurement::PositionEuler(Eigen::Vector3d::Zero(), angles));
  ASSERT_TRUE(r.accepted);
  EXPECT_EQ(r.dof, 6);
  // Large prior, tiny R: the estimate snaps to the measurement (mod 2 pi), not 2 pi away.
  EXPECT_NEAR(nm::wrap_angle(ekf.state()[3] - angles[0]), 0.0, 1e-4);
  EXPECT_NEAR(nm::wrap_angle(ekf.state()[5] - angles[2]), 0.0, 1e-4);
  EXPECT_LT(r.nis, 0.02 * 0.02 * 2 / 1.0 + 1e-3);
}

TEST(AxisParameterisation, LogAndExpAreInverseAndMeasureTheAngle) {
  std::mt19937_64 rng(13);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<Eigen::Vector3d> axes = {Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitY(),
                                       Eigen::Vector3d::UnitZ(),
                                       Eigen::Vector3d(1, 1, 1e-9).normalized()};
  for (int i = 0; i < 50; ++i)
    axes.emplace_back(Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized());
  for (const Eigen::Vector3d& a : axes) {
    const TangentBasis B = tangent_basis(a);
    Eigen::Matrix3d frame;
    frame << B.col(0), B.col(1), a;
    EXPECT_LT((frame.transpose() * frame - Eigen::Matrix3d::Identity()).norm(), 1e-14);
    EXPECT_NEAR(frame.determinant(), 1.0, 1e-14);
    for (int k = 0; k < 5; ++k) {
      const Eigen::Vector2d r = Eigen::Vector2d(n(rng), n(rng)).normalized() * (0.9 * kPi * k / 4);
      const Eigen::Vector3d b = axis_exp(a, B, r);
      EXPECT_NEAR(b.norm(), 1.0, 1e-14);
      EXPECT_LT((axis_residual(a, B, b) - r).norm(), 1e-12);
      EXPECT_NEAR(axis_residual(a, B, b).norm(), std::acos(std::clamp(a.dot(b), -1.0, 1.0)), 1e-7);
    }
  }
}

// ---------------------------------------------------------------- propagation

TEST(Propagation, Rk4ConvergesToExactArcAtFourthOrder) {
  const State q0 = make_state(1e-3, -2e-3, 3e-3, 0.2, -0.3, 0.5);
  const double u1 = 10e-3, u2 = 1.5, T = 4.0;
  const State exact = nm::propagate(q0, kKappa, u1 * T, u2 * T);
  std::vector<double> err;
  for (double h : {0.4, 0.2, 0.1, 0.05}) {
    NeedleEkf::Options o;
    o.max_step_s = h;
    NeedleEkf ekf(o);
    ASSERT_TRUE(ekf.reset(q0));
    ASSERT_EQ(ekf.predict(u1, u2, kKappa, T), PredictStatus::kOk);
    err.push_back(pose_distance(ekf.state(), exact));
  }
  std::printf("RK4 pose error vs exact arc, h = 0.4/0.2/0.1/0.05 s: %.3e %.3e %.3e %.3e\n", err[0],
              err[1], err[2], err[3]);
  EXPECT_LT(err.back(), 1e-8);
  for (size_t i = 1; i < err.size(); ++i) {
    EXPECT_GT(err[i - 1] / err[i], 12.0) << "halving h should cut the error ~16x";
  }
}

TEST(Propagation, LongGapIsSplitIntoMaxSteps) {
  const State q0 = make_state(0, 0, 0, 0.1, 0.2, 0.3);
  const double u1 = 5e-3, u2 = 2.0;
  NeedleEkf::Options o;  // max_step_s = 0.025
  NeedleEkf split(o), manual(o);
  o.max_step_s = 1.0;
  NeedleEkf coarse(o);
  for (NeedleEkf* f : {&split, &manual, &coarse}) ASSERT_TRUE(f->reset(q0));
  ASSERT_EQ(split.predict(u1, u2, kKappa, 1.0), PredictStatus::kOk);
  ASSERT_EQ(coarse.predict(u1, u2, kKappa, 1.0), PredictStatus::kOk);
  for (int i = 0; i < 40; ++i) ASSERT_EQ(manual.predict(u1, u2, kKappa, 0.025), PredictStatus::kOk);
  EXPECT_LT(state_error(split.state(), manual.state()).cwiseAbs().maxCoeff(), 1e-13);
  EXPECT_LT((split.covariance() - manual.covariance()).cwiseAbs().maxCoeff(),
            1e-14 * manual.covariance().cwiseAbs().maxCoeff());
  const State exact = nm::propagate(q0, kKappa, u1, u2);
  EXPECT_LT(pose_distance(split.state(), exact), 1e-3 * pose_distance(coarse.state(), exact));
}

TEST(Propagation, CovarianceFollowsTheLinearisedTransition) {
  // With Q = 0, P(T) = Phi P0 Phi^T, Phi = d propagate / d q0 along the trajectory:
  // pins F (including its u1 factor and the gamma drift from u2) against the exact arc.
  const State q0 = make_state(2e-3, 1e-3, -1e-3, 0.3, -0.4, 0.7);
  const double u1 = 4e-3, u2 = 0.8, T = 2.0;
  std::mt19937_64 rng(14);
  const Covariance P0 = random_spd(rng, 1e-4);
  NeedleEkf::Options o;
  o.q_diag.setZero();
  NeedleEkf ekf(o);
  ASSERT_TRUE(ekf.reset(q0, P0));
  ASSERT_EQ(ekf.predict(u1, u2, kKappa, T), PredictStatus::kOk);
  const Covariance Phi = arc_transition(q0, u1, u2, T).leftCols<6>();
  const Covariance expected = Phi * P0 * Phi.transpose();
  EXPECT_LT((ekf.covariance() - expected).norm(), 1e-6 * expected.norm())
      << "P =\n"
      << ekf.covariance() << "\nexpected =\n"
      << expected;
}

TEST(Propagation, ProcessNoiseIsASpectralDensityPerSecond) {
  // u1 = 0 makes F = 0 (g2 is constant), so P must grow by exactly Q T whatever u2 is.
  std::mt19937_64 rng(15);
  const Covariance P0 = random_spd(rng, 1e-5);
  NeedleEkf ekf;
  ASSERT_TRUE(ekf.reset(make_state(0, 0, 0, 0.1, 0.2, 0.3), P0));
  ASSERT_EQ(ekf.predict(0.0, 1.5, kKappa, 2.5), PredictStatus::kOk);
  const Covariance expected = P0 + Covariance(ekf.options().q_diag.asDiagonal()) * 2.5;
  EXPECT_LT((ekf.covariance() - expected).cwiseAbs().maxCoeff(), 1e-18);
  EXPECT_NEAR(ekf.state()[5], 0.3 + 1.5 * 2.5 - 2 * kPi, 1e-12);  // gamma advanced, wrapped
}

TEST(Propagation, InvalidInputsAreRefusedAndCounted) {
  NeedleEkf ekf;
  ASSERT_TRUE(ekf.reset(start_pose()));
  const State q = ekf.state();
  const Covariance P = ekf.covariance();
  EXPECT_EQ(ekf.predict(std::nan(""), 0, kKappa, kDt), PredictStatus::kInvalidInput);
  EXPECT_EQ(ekf.predict(1e-3, INFINITY, kKappa, kDt), PredictStatus::kInvalidInput);
  EXPECT_EQ(ekf.predict(1e-3, 0, kKappa, -kDt), PredictStatus::kInvalidInput);
  EXPECT_EQ(ekf.predict(1e-3, 0, kKappa, 1e9), PredictStatus::kInvalidInput);
  EXPECT_EQ(ekf.counters().predict_rejected, 4u);
  EXPECT_EQ(ekf.counters().predictions, 0u);
  EXPECT_EQ(ekf.state(), q);
  EXPECT_EQ(ekf.covariance(), P);
  EXPECT_EQ(ekf.predict(1e-3, 0, kKappa, 0.0), PredictStatus::kOk);
  EXPECT_EQ(ekf.state(), q);
}

TEST(Propagation, StopsAtTheEulerSingularity) {
  NeedleEkf ekf;
  ASSERT_TRUE(ekf.reset(make_state(0, 0, 0, 0.0, kPi / 2 - 1e-4, 0.0)));
  const State q = ekf.state();
  EXPECT_EQ(ekf.predict(1e-3, 0.0, kKappa, kDt), PredictStatus::kNearSingularity);
  EXPECT_EQ(ekf.counters().predict_singular, 1u);
  EXPECT_EQ(ekf.state(), q);
  EXPECT_TRUE(ekf.covariance().allFinite());
}

// ---------------------------------------------------------------- truth simulator

// Truth: exact arc per step plus white process noise of PSD q_diag (so each dt step adds
// N(0, Q dt)); tracker: position N(0, sigma_p^2 I), axis rotated by a tangent-plane
// N(0, sigma_a^2 I2) deviation, or Euler angles with N(0, sigma_ang^2 I3).
class Truth {
 public:
  Truth(const State& q0, const NeedleEkf::Options& noise, std::uint64_t seed)
      : q_(q0), noise_(noise), rng_(seed) {}
  void step(double u1, double u2, double kappa, double dt) {
    q_ = nm::propagate(q_, kappa, u1 * dt, u2 * dt);
    for (int i = 0; i < 6; ++i) q_[i] += std::sqrt(noise_.q_diag[i] * dt) * n_(rng_);
    q_[3] = nm::wrap_angle(q_[3]);
    q_[5] = nm::wrap_angle(q_[5]);
  }
  Measurement measure(MeasurementType type) {
    Eigen::Vector3d p = q_.head<3>();
    for (int i = 0; i < 3; ++i) p[i] += noise_.position_sigma_m * n_(rng_);
    if (type == MeasurementType::kPositionAxis5Dof) {
      const Eigen::Vector3d a = nm::heading(q_);
      const Eigen::Vector2d r(noise_.axis_sigma_rad * n_(rng_), noise_.axis_sigma_rad * n_(rng_));
      return Measurement::PositionAxis(p, axis_exp(a, tangent_basis(a), r));
    }
    Eigen::Vector3d ang = q_.tail<3>();
    for (int i = 0; i < 3; ++i) ang[i] = nm::wrap_angle(ang[i] + noise_.angle_sigma_rad * n_(rng_));
    return Measurement::PositionEuler(p, ang);
  }
  const State& state() const { return q_; }
  std::mt19937_64& rng() { return rng_; }
  double normal() { return n_(rng_); }

 private:
  State q_;
  NeedleEkf::Options noise_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> n_{0.0, 1.0};
};

// Two-curve insertion of ch. VI: 1 mm/s throughout, bevel turned 180 deg over 1 s at 30 s.
constexpr double kInsertionSpeed = 1e-3;
double rotation_speed_at(double t) { return (t >= 30.0 && t < 31.0) ? kPi : 0.0; }

struct MonteCarloResult {
  int runs = 0;
  int steps = 0;
  int meas_dof = 0;
  std::vector<double> nees_mean;  // ensemble mean per step (after the update)
  std::vector<double> nis_mean;   // ensemble mean per step, accepted updates
  double nees_grand = 0, nis_grand = 0;
  double nees_lo = 0, nees_hi = 0, nis_lo = 0, nis_hi = 0;
  double nees_in_bounds = 0, nis_in_bounds = 0;  // fraction of steps inside the bounds
  double nis_time_lo = 0, nis_time_hi = 0;       // bounds for the grand NIS mean
  double final_roll_rms_deg = 0;
  std::uint64_t rejected = 0;
};

// kappa_sd > 0: each run's needle has curvature kKappa (1 + delta), delta ~ N(0, kappa_sd^2)
// (the bench's trial-to-trial draw); the filter is always told kKappa.
MonteCarloResult run_monte_carlo(MeasurementType type, int runs, double duration,
                                 const NeedleEkf::Options& truth_noise,
                                 const NeedleEkf::Options& filter_options, std::uint64_t seed,
                                 double kappa_sd = 0.0) {
  MonteCarloResult mc;
  mc.runs = runs;
  mc.steps = static_cast<int>(std::lround(duration / kDt));
  mc.meas_dof = type == MeasurementType::kPositionAxis5Dof ? 5 : 6;
  mc.nees_mean.assign(mc.steps, 0.0);
  mc.nis_mean.assign(mc.steps, 0.0);
  std::vector<int> nis_count(mc.steps, 0);
  double roll_sq = 0;
  const Eigen::Matrix<double, 6, 6> L0 =
      Covariance(filter_options.p0_diag.asDiagonal()).llt().matrixL();
  for (int run = 0; run < runs; ++run) {
    Truth truth(start_pose(), truth_noise, seed + 7919 * run);
    // Initial estimate drawn around the truth from the filter's own P0.
    State z0;
    for (int i = 0; i < 6; ++i) z0[i] = truth.normal();
    const double kappa_true = kKappa * (1.0 + kappa_sd * truth.normal());
    NeedleEkf ekf(filter_options);
    EXPECT_TRUE(ekf.reset(truth.state() + L0 * z0));
    for (int k = 0; k < mc.steps; ++k) {
      const double u2 = rotation_speed_at(k * kDt);
      truth.step(kInsertionSpeed, u2, kappa_true, kDt);
      EXPECT_EQ(ekf.predict(kInsertionSpeed, u2, kKappa, kDt), PredictStatus::kOk);
      const UpdateResult r = ekf.update(truth.measure(type));
      if (r.accepted) {
        mc.nis_mean[k] += r.nis;
        ++nis_count[k];
      }
      mc.nees_mean[k] += ekf.nees(truth.state());
    }
    const double roll_err = state_error(truth.state(), ekf.state())[5];
    roll_sq += roll_err * roll_err;
    mc.rejected += ekf.counters().rejected_total();
  }
  const auto bounds = [runs](int dof, double p) {
    return chi_square_quantile(p, runs * dof) / runs;
  };
  mc.nees_lo = bounds(6, 0.025);
  mc.nees_hi = bounds(6, 0.975);
  mc.nis_lo = bounds(mc.meas_dof, 0.025);
  mc.nis_hi = bounds(mc.meas_dof, 0.975);
  int nees_in = 0, nis_in = 0, nis_total = 0;
  for (int k = 0; k < mc.steps; ++k) {
    mc.nees_mean[k] /= runs;
    mc.nees_grand += mc.nees_mean[k] / mc.steps;
    nees_in += (mc.nees_mean[k] >= mc.nees_lo && mc.nees_mean[k] <= mc.nees_hi);
    nis_total += nis_count[k];
    mc.nis_grand += mc.nis_mean[k];
    mc.nis_mean[k] /= std::max(1, nis_count[k]);
    nis_in += (mc.nis_mean[k] >= mc.nis_lo && mc.nis_mean[k] <= mc.nis_hi);
  }
  mc.nis_grand /= nis_total;
  mc.nees_in_bounds = static_cast<double>(nees_in) / mc.steps;
  mc.nis_in_bounds = static_cast<double>(nis_in) / mc.steps;
  // Innovations of a consistent filter are white, so the grand NIS sum is chi2 with
  // (all samples x dof) degrees of freedom; NEES is correlated in time, no such bound.
  // This bound is ~40x tighter than the per-step one, so it is taken two-sided at
  // 99.9 % rather than 95 %: a fixed-seed test should not sit on a 1-in-20 coin.
  const int nis_dof = nis_total * mc.meas_dof;
  mc.nis_time_lo = chi_square_quantile(0.0005, nis_dof) / nis_total;
  mc.nis_time_hi = chi_square_quantile(0.9995, nis_dof) / nis_total;
  mc.final_roll_rms_deg = std::sqrt(roll_sq / runs) / kDegToRad;
  std::printf(
      "MC %d-DOF, %d runs x %d steps: NEES mean %.3f [%.3f, %.3f], %.1f%% of steps inside; "
      "NIS mean %.4f [%.3f, %.3f] per step (%.1f%% inside), [%.4f, %.4f] time-averaged; "
      "final roll RMS %.2f deg; %llu rejected\n",
      mc.meas_dof, runs, mc.steps, mc.nees_grand, mc.nees_lo, mc.nees_hi, 100 * mc.nees_in_bounds,
      mc.nis_grand, mc.nis_lo, mc.nis_hi, 100 * mc.nis_in_bounds, mc.nis_time_lo, mc.nis_time_hi,
      mc.final_roll_rms_deg, static_cast<unsigned long long>(mc.rejected));
  return mc;
}

void expect_consistent(const MonteCarloResult& mc) {
  EXPECT_GT(mc.nees_grand, mc.nees_lo);
  EXPECT_LT(mc.nees_grand, mc.nees_hi);
  EXPECT_GT(mc.nis_grand, mc.nis_time_lo);
  EXPECT_LT(mc.nis_grand, mc.nis_time_hi);
  // 95 % bounds: about 95 % of the per-step ensemble means should fall inside. NEES is
  // strongly correlated in time, so allow a wide margin; NIS is white, so a tight one.
  EXPECT_GT(mc.nees_in_bounds, 0.80);
  EXPECT_GT(mc.nis_in_bounds, 0.90);
}

// ---------------------------------------------------------------- consistency

TEST(MonteCarlo, FiveDofFilterIsConsistent) {
  const NeedleEkf::Options o;
  const MonteCarloResult mc =
      run_monte_carlo(MeasurementType::kPositionAxis5Dof, 50, 60.0, o, o, seed(1000));
  expect_consistent(mc);
}

TEST(MonteCarlo, SixDofFilterIsConsistent) {
  const NeedleEkf::Options o;
  const MonteCarloResult mc =
      run_monte_carlo(MeasurementType::kPositionEuler6Dof, 50, 60.0, o, o, seed(2000));
  expect_consistent(mc);
}

TEST(MonteCarlo, ConsistencyTestCatchesAMistunedFilter) {
  // The same test must fail for a filter that trusts the tracker too much (R / 4) ...
  const NeedleEkf::Options truth;
  NeedleEkf::Options overconfident = truth;
  overconfident.position_sigma_m *= 0.5;
  overconfident.axis_sigma_rad *= 0.5;
  overconfident.gate_enabled = false;
  const MonteCarloResult a = run_monte_carlo(MeasurementType::kPositionAxis5Dof, 20, 20.0, truth,
                                             overconfident, seed(3000));
  EXPECT_GT(a.nis_grand, a.nis_time_hi);
  EXPECT_GT(a.nees_grand, a.nees_hi);
  // ... or the process too much (Q / 100): the estimate lags the truth's random walk.
  NeedleEkf::Options stiff = truth;
  stiff.q_diag /= 100.0;
  stiff.gate_enabled = false;
  const MonteCarloResult b =
      run_monte_carlo(MeasurementType::kPositionAxis5Dof, 20, 20.0, truth, stiff, seed(4000));
  EXPECT_GT(b.nees_grand, b.nees_hi);
}

TEST(MonteCarlo, CurvatureStateIsConsistentWhenEachNeedleIsCurvedDifferently) {
  // The bench's process: every insertion has its own curvature, 2.9 % SD around the
  // nominal one, constant along it; small white noise on top. The 6-state filter with the
  // same Q cannot describe an error that is constant per run (its NEES grows with depth);
  // the curvature state does, with the prior SD of the draw.
  NeedleEkf::Options truth;
  truth.q_diag << 1e-12, 1e-12, 1e-12, 1e-9, 1e-9, 1e-8;
  const double kappa_sd = 0.0035 / 0.121;
  NeedleEkf::Options augmented = truth;
  augmented.estimate_curvature = true;
  augmented.curvature_sd = kappa_sd;
  const MonteCarloResult a = run_monte_carlo(MeasurementType::kPositionAxis5Dof, 50, 60.0, truth, augmented,
                                             seed(1500), kappa_sd);
  expect_consistent(a);
  const MonteCarloResult b =
      run_monte_carlo(MeasurementType::kPositionAxis5Dof, 50, 60.0, truth, truth, seed(1500), kappa_sd);
  EXPECT_GT(b.nees_grand, 2.0 * b.nees_hi);
  EXPECT_LT(b.nees_in_bounds, 0.5);
}

TEST(MonteCarlo, RollConvergesFromFiveDofMeasurements) {
  // Roll is never measured; it must come out of the bending direction. Start 20 deg off
  // (the filter is told sigma = 20 deg), insert 60 mm at 1 mm/s with a 180 deg bevel turn
  // at 30 mm; truth and filter share Q, so what remains is the roll the data can give.
  NeedleEkf::Options o;
  o.p0_diag[5] = std::pow(20.0 * kDegToRad, 2);
  constexpr int kRuns = 20;
  const int steps = static_cast<int>(std::lround(60.0 / kDt));
  std::vector<double> sq_err(steps, 0.0), var(steps, 0.0);
  for (int run = 0; run < kRuns; ++run) {
    Truth truth(start_pose(), o, seed(5000) + run);
    State q0 = truth.state();
    q0[5] += (run % 2 ? 20.0 : -20.0) * kDegToRad;
    NeedleEkf ekf(o);
    ASSERT_TRUE(ekf.reset(q0));
    for (int k = 0; k < steps; ++k) {
      const double u2 = rotation_speed_at(k * kDt);
      truth.step(kInsertionSpeed, u2, kKappa, kDt);
      ASSERT_EQ(ekf.predict(kInsertionSpeed, u2, kKappa, kDt), PredictStatus::kOk);
      ekf.update(truth.measure(MeasurementType::kPositionAxis5Dof));
      const double err = state_error(truth.state(), ekf.state())[5];
      sq_err[k] += err * err / kRuns;
      var[k] += ekf.covariance()(5, 5) / kRuns;
    }
  }
  auto rms_deg = [&](double depth_mm) {
    return std::sqrt(sq_err[std::lround(depth_mm / 1e3 / kInsertionSpeed / kDt) - 1]) / kDegToRad;
  };
  auto sigma_deg = [&](double depth_mm) {
    return std::sqrt(var[std::lround(depth_mm / 1e3 / kInsertionSpeed / kDt) - 1]) / kDegToRad;
  };
  double worst_after_20mm = 0.0;
  for (int k = std::lround(20.0 / kDt); k < steps; ++k)
    worst_after_20mm = std::max(worst_after_20mm, std::sqrt(sq_err[k]) / kDegToRad);
  std::printf(
      "roll from 5-DOF (%d runs, start 20 deg off): RMS error %.2f / %.2f / %.2f / %.2f deg "
      "at 5 / 20 / 40 / 60 mm (filter sigma %.2f / %.2f / %.2f / %.2f); "
      "worst RMS after 20 mm %.2f deg\n",
      kRuns, rms_deg(5), rms_deg(20), rms_deg(40), rms_deg(60), sigma_deg(5), sigma_deg(20),
      sigma_deg(40), sigma_deg(60), worst_after_20mm);
  EXPECT_LT(worst_after_20mm, 4.0);
  EXPECT_LT(rms_deg(60), 2.5);
  EXPECT_LT(rms_deg(60), rms_deg(5));
  // The filter knows how well it knows roll: if consistent, kRuns * (RMS / sigma)^2 is
  // chi2(kRuns); check the ratio against the two-sided 99.9 % range of that.
  const double lo = std::sqrt(chi_square_quantile(0.0005, kRuns) / kRuns);
  const double hi = std::sqrt(chi_square_quantile(0.9995, kRuns) / kRuns);
  for (double d : {20.0, 40.0, 60.0}) {
    EXPECT_LT(rms_deg(d), hi * sigma_deg(d)) << d << " mm";
    EXPECT_GT(rms_deg(d), lo * sigma_deg(d)) << d << " mm";
  }
}

// ---------------------------------------------------------------- covariance health

TEST(Propagation, SixStateModeKeepsTheCurvatureRowZero) {
  NeedleEkf ekf;  // estimate_curvature = false: the dissertation's filter
  ASSERT_TRUE(ekf.reset(start_pose()));
  Truth truth(start_pose(), NeedleEkf::Options(), seed(17));
  for (int k = 0; k < 100; ++k) {
    truth.step(kInsertionSpeed, 0.5, kKappa, kDt);
    ASSERT_EQ(ekf.predict(kInsertionSpeed, 0.5, kKappa, kDt), PredictStatus::kOk);
    ekf.update(truth.measure(k % 2 ? MeasurementType::kPositionAxis5Dof : MeasurementType::kPositionEuler6Dof));
  }
  EXPECT_EQ(ekf.full_covariance().row(6).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(ekf.full_covariance().col(6).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(ekf.curvature_scale(), 1.0);
}

TEST(Covariance, StaysSymmetricPositiveDefinite) {
  for (double sigma_p : {1e-3, 1e-7}) {  // the second is a near-perfect sensor
    NeedleEkf::Options o;
    o.position_sigma_m = sigma_p;
    o.gate_enabled = false;
    Truth truth(start_pose(), NeedleEkf::Options(), seed(77));
    NeedleEkf ekf(o);
    ASSERT_TRUE(ekf.reset(start_pose()));
    std::uniform_real_distribution<double> u2(-3.0, 3.0), dt(0.001, 0.2);
    for (int k = 0; k < 2000; ++k) {
      const double w = u2(truth.rng()), h = dt(truth.rng());
      truth.step(kInsertionSpeed, w, kKappa, h);
      ASSERT_EQ(ekf.predict(kInsertionSpeed, w, kKappa, h), PredictStatus::kOk);
      const auto type =
          k % 3 ? MeasurementType::kPositionAxis5Dof : MeasurementType::kPositionEuler6Dof;
      ekf.update(truth.measure(type));
      const Covariance& P = ekf.covariance();
      ASSERT_EQ((P - P.transpose()).cwiseAbs().maxCoeff(), 0.0) << "step " << k;
      const double min_eig = Eigen::SelfAdjointEigenSolver<Covariance>(P).eigenvalues().minCoeff();
      ASSERT_GT(min_eig, 0.0) << "step " << k << " sigma_p " << sigma_p;
    }
  }
}

// ---------------------------------------------------------------- bad measurements

class ConvergedFilter : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(ekf_.reset(start_pose()));
    Truth truth(start_pose(), NeedleEkf::Options(), seed(99));
    int accepted = 0;
    for (int k = 0; k < 400; ++k) {
      truth.step(kInsertionSpeed, 0.0, kKappa, kDt);
      ASSERT_EQ(ekf_.predict(kInsertionSpeed, 0.0, kKappa, kDt), PredictStatus::kOk);
      accepted += ekf_.update(truth.measure(MeasurementType::kPositionAxis5Dof)).accepted;
    }
    ASSERT_GE(accepted, 397);  // the 0.9999 gate may drop an honest sample now and then
    truth_ = truth.state();
    base_ = ekf_.counters();
  }
  Measurement exact5() const {
    return Measurement::PositionAxis(truth_.head<3>(), nm::heading(truth_));
  }
  NeedleEkf ekf_;
  State truth_;
  NeedleEkfCounters base_;  // counters after warm-up
};

TEST_F(ConvergedFilter, NonFiniteMeasurementIsRejectedAndCounted) {
  const State q = ekf_.state();
  const Covariance P = ekf_.covariance();
  Measurement z = exact5();
  z.position.x() = std::nan("");
  UpdateResult r = ekf_.update(z);
  EXPECT_FALSE(r.accepted);
  EXPECT_EQ(r.reason, UpdateReason::kNonFinite);
  z = exact5();
  z.axis.z() = INFINITY;
  EXPECT_EQ(ekf_.update(z).reason, UpdateReason::kNonFinite);
  Measurement z6 = Measurement::PositionEuler(truth_.head<3>(), truth_.tail<3>());
  z6.angles[1] = std::nan("");
  EXPECT_EQ(ekf_.update(z6).reason, UpdateReason::kNonFinite);
  EXPECT_EQ(ekf_.counters().rejected_non_finite - base_.rejected_non_finite, 3u);
  EXPECT_EQ(ekf_.counters().consecutive_rejections, base_.consecutive_rejections + 3);
  EXPECT_EQ(ekf_.state(), q);
  EXPECT_EQ(ekf_.covariance(), P);
  // Fields the measurement type does not use are not read.
  z = exact5();
  z.angles.setConstant(std::nan(""));
  EXPECT_TRUE(ekf_.update(z).accepted);
  EXPECT_EQ(ekf_.counters().consecutive_rejections, 0u);
}

TEST_F(ConvergedFilter, GateRejectsAnOutlier) {
  const State q = ekf_.state();
  Measurement z = exact5();
  z.position.y() += 0.02;  // 20 mm jump: field distortion or a swapped coil
  const UpdateResult r = ekf_.update(z);
  EXPECT_FALSE(r.accepted);
  EXPECT_EQ(r.reason, UpdateReason::kGated);
  EXPECT_GT(r.nis, ekf_.gate_threshold(5));
  EXPECT_EQ(ekf_.counters().rejected_gated - base_.rejected_gated, 1u);
  EXPECT_EQ(ekf_.state(), q);
  // A rotated axis alone (10 deg) trips the gate too.
  z = exact5();
  z.axis = axis_exp(z.axis, tangent_basis(z.axis), Eigen::Vector2d(10 * kDegToRad, 0));
  EXPECT_EQ(ekf_.update(z).reason, UpdateReason::kGated);
  // An ordinary sample passes.
  EXPECT_TRUE(ekf_.update(exact5()).accepted);
  // Same outlier with the gate off: accepted, and it drags the estimate.
  NeedleEkf::Options o;
  o.gate_enabled = false;
  NeedleEkf open(o);
  ASSERT_TRUE(open.reset(ekf_.state(), ekf_.covariance()));
  z = exact5();
  z.position.y() += 0.02;
  EXPECT_TRUE(open.update(z).accepted);
  // With the converged P (~0.1 mm) a 20 mm jump moves the estimate by tens of um.
  EXPECT_GT(open.state()[1] - ekf_.state()[1], 2e-5);
}

TEST_F(ConvergedFilter, GarbledAxisIsRejected) {
  Measurement z = exact5();
  z.axis.setZero();
  EXPECT_EQ(ekf_.update(z).reason, UpdateReason::kBadAxis);
  z.axis = 1.2 * nm::heading(truth_);
  EXPECT_EQ(ekf_.update(z).reason, UpdateReason::kBadAxis);
  EXPECT_EQ(ekf_.counters().rejected_bad_axis - base_.rejected_bad_axis, 2u);
  z.axis = 1.01 * nm::heading(truth_);  // within tolerance: renormalised and used
  EXPECT_TRUE(ekf_.update(z).accepted);
}

TEST(Reset, RejectsNonSpdCovarianceAndNonFiniteState) {
  NeedleEkf ekf;
  ASSERT_TRUE(ekf.reset(start_pose()));
  const State q = ekf.state();
  Covariance bad = Covariance::Identity();
  bad(2, 2) = -1.0;
  EXPECT_FALSE(ekf.reset(start_pose(), bad));
  bad = Covariance::Identity();
  bad(0, 1) = 0.5;  // asymmetric
  EXPECT_FALSE(ekf.reset(start_pose(), bad));
  EXPECT_FALSE(ekf.reset(start_pose(), Covariance::Constant(std::nan(""))));
  State nan_q = start_pose();
  nan_q[2] = std::nan("");
  EXPECT_FALSE(ekf.reset(nan_q));
  EXPECT_EQ(ekf.state(), q);
  // Angles come back wrapped.
  ASSERT_TRUE(ekf.reset(make_state(0, 0, 0, 3 * kPi + 0.5, 0, -3 * kPi - 0.5)));
  EXPECT_NEAR(ekf.state()[3], -kPi + 0.5, 1e-12);
  EXPECT_NEAR(ekf.state()[5], kPi - 0.5, 1e-12);
}

TEST(Nees, WrapsAnglesAndWeighsByTheCovariance) {
  NeedleEkf ekf;
  Covariance P = Covariance::Zero();
  P.diagonal() << 1, 2, 3, 4, 5, 6;
  ASSERT_TRUE(ekf.reset(make_state(0, 0, 0, -kPi + 0.1, 0, 0), P));
  const State truth = make_state(1, 2, 0, kPi - 0.1, 0, 0);
  // e = (1, 2, 0, -0.2, 0, 0): 1/1 + 4/2 + 0.04/4.
  EXPECT_NEAR(ekf.nees(truth), 1.0 + 2.0 + 0.01, 1e-12);
}

// ---------------------------------------------------------------- real-time contract

class RealTime : public ::testing::TestWithParam<bool> {};

TEST_P(RealTime, PredictAndUpdateDoNotAllocate) {
  if (!pliant::test::heap_counting_works()) GTEST_SKIP() << "allocator not replaceable here";
  NeedleEkf::Options o;
  o.max_step_s = 0.01;  // every predict below is split into three RK4 sub-steps
  o.estimate_curvature = GetParam();
  o.coil_offset = 0.005;  // and the 5-DOF update composes the shaft behind the tip
  NeedleEkf ekf(o);
  ASSERT_TRUE(ekf.reset(start_pose()));
  Truth truth(start_pose(), NeedleEkf::Options(), seed(123));
  std::vector<Measurement> zs;
  zs.reserve(300);
  for (int k = 0; k < 100; ++k) {
    truth.step(kInsertionSpeed, 0.5, kKappa, kDt);
    zs.push_back(truth.measure(MeasurementType::kPositionAxis5Dof));
    zs.push_back(truth.measure(MeasurementType::kPositionEuler6Dof));
    Measurement bad = zs.back();
    bad.position.x() += (k % 2) ? 1.0 : std::nan("");  // gated / non-finite paths
    zs.push_back(bad);
  }
  int accepted = 0;
  const std::uint64_t before = pliant::test::heap_allocation_calls();
  for (int k = 0; k < 100; ++k) {
    ekf.predict(kInsertionSpeed, 0.5, kKappa, kDt);
    for (int j = 0; j < 3; ++j) accepted += ekf.update(zs[3 * k + j]).accepted;
    accepted += std::isfinite(ekf.nees(truth.state()));
  }
  const std::uint64_t after = pliant::test::heap_allocation_calls();
  EXPECT_EQ(after - before, 0u);
  EXPECT_GT(accepted, 200);
}
INSTANTIATE_TEST_SUITE_P(SixAndSevenStates, RealTime, ::testing::Bool());

}  // namespace
}  // namespace pliant::estimation
