#include <gtest/gtest.h>

#include <random>

#include "sensing/force_observer/wrench_observer.hpp"

using namespace pliant::force_observer;

namespace {
// A hand payload (rigid body with inertia, which the model neglects in the torque) swung
// through orientations; returns motions and noisy measured wrenches.
struct Synthetic {
  std::vector<SensorMotion> motions;
  std::vector<Vector6d> wrenches;
};
Synthetic swing(double mass, const Eigen::Vector3d& com, const Vector6d& bias, double noise, double tilt_rad,
                int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, noise);
  const Eigen::Matrix3d I = Eigen::Vector3d(0.01, 0.012, 0.006).asDiagonal();
  Synthetic s;
  const Eigen::Vector3d gravity_b(0, 0, -9.81);
  for (int i = 0; i < n; ++i) {
    const double t = 0.002 * i;
    const double a = tilt_rad * std::sin(0.7 * t), b = tilt_rad * std::sin(0.45 * t + 1.0);
    const double da = tilt_rad * 0.7 * std::cos(0.7 * t), db = tilt_rad * 0.45 * std::cos(0.45 * t + 1.0);
    const double dda = -tilt_rad * 0.49 * std::sin(0.7 * t), ddb = -tilt_rad * 0.2025 * std::sin(0.45 * t + 1.0);
    const Eigen::Matrix3d R = (Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()) *
                               Eigen::AngleAxisd(b, Eigen::Vector3d::UnitY())).toRotationMatrix();
    SensorMotion m;
    // Approximate body rates (small coupling terms are irrelevant to the test: the same motion
    // generates and is given to the identifier).
    m.omega = Eigen::Vector3d(da, db, 0.0);
    m.alpha = Eigen::Vector3d(dda, ddb, 0.0);
    const Eigen::Vector3d lin_acc_s(0.05 * std::sin(2.0 * t), 0.03 * std::cos(1.3 * t), 0.0);
    m.specific_force = lin_acc_s - R.transpose() * gravity_b;
    const Eigen::Vector3d f_com = m.specific_force + m.alpha.cross(com) + m.omega.cross(m.omega.cross(com));
    Vector6d w;
    w.head<3>() = -mass * f_com;
    w.tail<3>() = com.cross(-mass * f_com) - I * m.alpha - m.omega.cross(I * m.omega);
    w += bias;
    for (int k = 0; k < 6; ++k) w(k) += g(rng) * (k < 3 ? 1.0 : 0.05);
    s.motions.push_back(m);
    s.wrenches.push_back(w);
  }
  return s;
}
}  // namespace

TEST(PayloadIdentification, RecoversMassComAndBiasFromANoisySwing) {
  const double mass = 4.3;
  const Eigen::Vector3d com(0.012, -0.006, -0.14);
  Vector6d bias;
  bias << 1.5, -0.8, 3.0, 0.05, -0.02, 0.01;
  const auto s = swing(mass, com, bias, 0.05, 0.8, 10000, 3);
  PayloadIdentifier id;
  for (std::size_t i = 0; i < s.motions.size(); ++i) id.add(s.motions[i], s.wrenches[i]);
  const Payload p = id.solve();
  EXPECT_NEAR(p.mass, mass, 2e-3);
  EXPECT_NEAR((p.com - com).norm(), 0.0, 1e-3);
  EXPECT_NEAR((p.bias.head<3>() - bias.head<3>()).norm(), 0.0, 0.02);
  EXPECT_NEAR(p.residual_force_rms, 0.05, 0.005);
  // The standard error it reports is of the size of the actual error (within 5 sigma).
  EXPECT_LT(std::abs(p.mass - mass), 5.0 * std::sqrt(p.covariance(0, 0)) + 1e-4);
  // Compensation on a fresh motion leaves the noise only: contact force error << 0.05 N.
  const auto fresh = swing(mass, com, bias, 0.0, 0.7, 2000, 9);
  double worst = 0.0;
  for (std::size_t i = 0; i < fresh.motions.size(); ++i) {
    const Vector6d c = fresh.wrenches[i] - p.bias - p.wrench(fresh.motions[i]);
    worst = std::max(worst, c.head<3>().norm());
  }
  EXPECT_LT(worst, 0.02);
}

TEST(PayloadIdentification, RefusesAMotionThatDoesNotTiltGravity) {
  Vector6d bias = Vector6d::Zero();
  const auto s = swing(4.3, Eigen::Vector3d(0, 0, -0.1), bias, 0.05, 0.02, 1000, 4);
  PayloadIdentifier id;
  for (std::size_t i = 0; i < s.motions.size(); ++i) id.add(s.motions[i], s.wrenches[i]);
  try {
    id.solve();
    FAIL() << "a motion without tilt must be refused";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("tilts gravity"), std::string::npos) << e.what();
  }
  PayloadIdentifier few;
  few.add(s.motions[0], s.wrenches[0]);
  EXPECT_THROW(few.solve(), std::runtime_error);
}

TEST(WrenchObserver, AdjointTransposeMovesTorqueReference) {
  // A pure force along x at the sensor origin, sensor at (0, 0, 1) in o: torque about o is
  // p x F = (0,0,1) x (1,0,0) = (0,1,0).
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(0, 0, 1);
  Vector6d w;
  w << 1, 0, 0, 0, 0, 0;
  const Vector6d o = wrench_adjoint_transpose(T) * w;
  EXPECT_NEAR((o.tail<3>() - Eigen::Vector3d(0, 1, 0)).norm(), 0.0, 1e-12);
  // Rotated frame: force rotates with R.
  T.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Vector6d r = wrench_adjoint_transpose(T) * w;
  EXPECT_NEAR((r.head<3>() - Eigen::Vector3d(0, 1, 0)).norm(), 0.0, 1e-12);
}

TEST(WrenchObserver, MovingAverageAndTimedBuffer) {
  MovingAverage ma(50);
  for (int i = 0; i < 120; ++i) ma.push(Vector6d::Constant(i));
  EXPECT_TRUE(ma.full());
  EXPECT_NEAR(ma.mean()(0), (70 + 119) / 2.0, 1e-12);
  TimedBuffer tb(1.0);
  Eigen::VectorXd x(1), out;
  x << 0.0;
  EXPECT_TRUE(tb.push(0.0, x));
  x << 2.0;
  EXPECT_TRUE(tb.push(0.002, x));
  EXPECT_FALSE(tb.push(0.001, x));  // out of order: counted
  EXPECT_EQ(tb.rejected(), 1u);
  ASSERT_TRUE(tb.at(0.0015, &out));
  EXPECT_NEAR(out(0), 1.5, 1e-12);
  EXPECT_FALSE(tb.at(0.003, &out));
}
