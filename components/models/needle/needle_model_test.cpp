#include "models/needle/needle_model.hpp"

#include <gtest/gtest.h>
#include <unsupported/Eigen/MatrixFunctions>

#include <cmath>
#include <random>
#include <stdexcept>

namespace pliant::needle {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kKappa = 1.0 / 0.121;

State random_state(std::mt19937_64& g, double beta_max = 1.2) {
  std::uniform_real_distribution<double> pos(-0.1, 0.1), ang(-kPi, kPi), b(-beta_max, beta_max);
  State q;
  q << pos(g), pos(g), pos(g), ang(g), b(g), ang(g);
  return q;
}

// Angles compared modulo 2 pi; positions directly.
void expect_state_near(const State& a, const State& b, double tol) {
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(a[i], b[i], tol) << "component " << i;
  for (int i = 3; i < 6; ++i) EXPECT_NEAR(wrap_angle(a[i] - b[i]), 0.0, tol) << "component " << i;
}

TEST(NeedleModel, RotationIsRxRyRz) {
  std::mt19937_64 g(1);
  for (int k = 0; k < 20; ++k) {
    const State q = random_state(g);
    const Eigen::Matrix3d ref = (Eigen::AngleAxisd(q[3], Eigen::Vector3d::UnitX()) *
                                 Eigen::AngleAxisd(q[4], Eigen::Vector3d::UnitY()) *
                                 Eigen::AngleAxisd(q[5], Eigen::Vector3d::UnitZ()))
                                    .toRotationMatrix();
    EXPECT_LT((rotation(q) - ref).norm(), 1e-14);
    EXPECT_LT((heading(q) - ref.col(2)).norm(), 1e-14);
    EXPECT_LT((bend_direction(q) + ref.col(1)).norm(), 1e-14);
    EXPECT_EQ(tip_position(q), q.head<3>());
  }
}

// No rotation from the zero pose: a circle of radius 1/kappa in the tip's y-z plane,
// bending towards -y (the convention of V1 = [e3, kappa e1]).
TEST(NeedleModel, UnrotatedInsertionIsCircularArc) {
  for (double l : {0.001, 0.05, 0.12, 0.3, 0.7}) {
    const State q = propagate(State::Zero(), kKappa, l, 0.0);
    EXPECT_NEAR(q[0], 0.0, 1e-14);
    EXPECT_NEAR(q[1], -(1.0 - std::cos(kKappa * l)) / kKappa, 1e-12) << "l = " << l;
    EXPECT_NEAR(q[2], std::sin(kKappa * l) / kKappa, 1e-12) << "l = " << l;
    // The heading has turned by kappa l about the tip x axis.
    EXPECT_NEAR(wrap_angle(q[3] - kKappa * l), 0.0, 1e-12);
    EXPECT_NEAR(q[4], 0.0, 1e-12);
  }
}

TEST(NeedleModel, RolledInsertionBendsTheOtherWay) {
  State q0 = State::Zero();
  q0[5] = kPi;  // bevel turned by 180 deg
  const double l = 0.08;
  const State q = propagate(q0, kKappa, l, 0.0);
  EXPECT_NEAR(q[0], 0.0, 1e-12);
  EXPECT_NEAR(q[1], +(1.0 - std::cos(kKappa * l)) / kKappa, 1e-12);
  EXPECT_NEAR(q[2], std::sin(kKappa * l) / kKappa, 1e-12);
  // 90 deg: bends towards +x.
  q0[5] = 0.5 * kPi;
  const State qx = propagate(q0, kKappa, l, 0.0);
  EXPECT_NEAR(qx[0], (1.0 - std::cos(kKappa * l)) / kKappa, 1e-12);
  EXPECT_NEAR(qx[1], 0.0, 1e-12);
}

// Two arcs of opposite bevel orientation (the paper's two-curve run) end where the
// geometry says: the second arc is the first one mirrored about its end tangent.
TEST(NeedleModel, TwoCurveRunIsSymmetric) {
  const double l = 0.06;
  State q = propagate(State::Zero(), kKappa, l, 0.0);
  q = propagate(q, kKappa, 0.0, kPi);
  q = propagate(q, kKappa, l, 0.0);
  const double a = kKappa * l;
  // End point: first arc end + second arc rotated by a, mirrored: closed form.
  const Eigen::Vector3d p1(0.0, -(1.0 - std::cos(a)) / kKappa, std::sin(a) / kKappa);
  const Eigen::Vector3d t1(0.0, -std::sin(a), std::cos(a));
  const Eigen::Vector3d n1(0.0, std::cos(a), std::sin(a));  // towards the new centre (+y side)
  const Eigen::Vector3d p2 = p1 + t1 * std::sin(a) / kKappa + n1 * (1.0 - std::cos(a)) / kKappa;
  EXPECT_LT((q.head<3>() - p2).norm(), 1e-12);
  EXPECT_NEAR(wrap_angle(q[3]), 0.0, 1e-12);  // heading back to +z
  EXPECT_NEAR(q[4], 0.0, 1e-12);
}

TEST(NeedleModel, PureRotationOnlyChangesGamma) {
  std::mt19937_64 g(2);
  const State q = random_state(g);
  const State r = propagate(q, kKappa, 0.0, 0.7);
  EXPECT_LT((r.head<5>() - q.head<5>()).norm(), 1e-12);
  EXPECT_NEAR(r[5], q[5] + 0.7, 1e-12);
}

TEST(NeedleModel, GammaStaysContinuousWhenSpinning) {
  // 100 turns of 0.5 rad: gamma accumulates instead of wrapping to (-pi, pi].
  State q = State::Zero();
  for (int k = 0; k < 100; ++k) q = propagate(q, kKappa, 0.0, 0.5);
  EXPECT_NEAR(q[5], 50.0, 1e-9);
  // Spinning while inserting: gamma also drifts with -kappa cos(gamma) tan(beta), but only
  // by O(kappa dl); it must not jump by 2 pi.
  State r = State::Zero();
  r[4] = 0.3;
  for (int k = 0; k < 100; ++k) r = propagate(r, kKappa, 1e-4, 0.5);
  EXPECT_NEAR(r[5], 50.0, 0.05);
}

// The exponential of a constant twist is a one-parameter subgroup: splitting a step
// changes nothing.
TEST(NeedleModel, PropagationComposes) {
  std::mt19937_64 g(3);
  for (int k = 0; k < 20; ++k) {
    const State q = random_state(g, 0.8);
    const double u = 37.0;  // rad/m
    const State whole = propagate(q, kKappa, 0.01, 0.01 * u);
    State split = propagate(q, kKappa, 0.004, 0.004 * u);
    split = propagate(split, kKappa, 0.006, 0.006 * u);
    expect_state_near(whole, split, 1e-12);
    // Retraction undoes insertion.
    expect_state_near(propagate(whole, kKappa, -0.01, -0.01 * u), q, 1e-12);
  }
}

TEST(NeedleModel, Se3ExpMatchesMatrixExponential) {
  std::mt19937_64 g(4);
  std::normal_distribution<double> n(0.0, 1.0);
  for (double scale : {1e-7, 1e-4, 9.9e-3, 1.01e-2, 0.3, 2.0, 3.1}) {
    Twist xi;
    for (int i = 0; i < 6; ++i) xi[i] = n(g);
    xi.tail<3>() *= scale / xi.tail<3>().norm();
    Eigen::Matrix4d X = Eigen::Matrix4d::Zero();
    X.block<3, 3>(0, 0) << 0, -xi[5], xi[4], xi[5], 0, -xi[3], -xi[4], xi[3], 0;
    X.block<3, 1>(0, 3) = xi.head<3>();
    const Eigen::Matrix4d ref = X.exp();
    EXPECT_LT((se3_exp(xi).matrix() - ref).norm(), 1e-13) << "|omega| = " << scale;
  }
}

TEST(NeedleModel, G1IsTheDerivativeOfPropagate) {
  std::mt19937_64 g(5);
  const double h = 1e-6;
  for (int k = 0; k < 50; ++k) {
    const State q = random_state(g);
    const State fd = (propagate(q, kKappa, h, 0.0) - propagate(q, kKappa, -h, 0.0)) / (2.0 * h);
    EXPECT_LT((fd - g1(q, kKappa)).norm(), 1e-7) << q.transpose();
    const State fd2 = (propagate(q, kKappa, 0.0, h) - propagate(q, kKappa, 0.0, -h)) / (2.0 * h);
    EXPECT_LT((fd2 - g2()).norm(), 1e-8);
    EXPECT_LT((g1(q, kKappa).head<3>() - heading(q)).norm(), 1e-15);
  }
}

TEST(NeedleModel, StateDerivativeCombinesFields) {
  std::mt19937_64 g(6);
  const State q = random_state(g);
  const double u1 = 1.5e-3, u2 = 0.4, h = 1e-4;
  // d/dt of propagate(q, kappa, u1 t, u2 t) at t = 0.
  const State fd = (propagate(q, kKappa, u1 * h, u2 * h) - propagate(q, kKappa, -u1 * h, -u2 * h)) /
                   (2.0 * h);
  EXPECT_LT((fd - state_derivative(q, kKappa, u1, u2)).norm(), 1e-10);
}

TEST(NeedleModel, JacobianMatchesFiniteDifferences) {
  std::mt19937_64 g(7);
  const double h = 1e-6;
  for (int k = 0; k < 50; ++k) {
    const State q = random_state(g);
    const StateJacobian F = g1_jacobian(q, kKappa);
    StateJacobian fd;
    for (int j = 0; j < 6; ++j) {
      State dq = State::Zero();
      dq[j] = h;
      fd.col(j) = (g1(q + dq, kKappa) - g1(q - dq, kKappa)) / (2.0 * h);
    }
    EXPECT_LT((F - fd).norm(), 1e-7 * (1.0 + F.norm())) << q.transpose();
  }
}

TEST(NeedleModel, PoseRoundTrip) {
  std::mt19937_64 g(8);
  for (int k = 0; k < 100; ++k) {
    const State q = random_state(g, 1.5);
    const State r = state_from_pose(pose(q));
    EXPECT_LT((r - q).norm(), 1e-12) << q.transpose();
    State ref = q;
    ref[3] += 4.0 * kPi;
    ref[5] -= 2.0 * kPi;
    EXPECT_LT((state_from_pose(pose(q), ref) - ref).norm(), 1e-12);
  }
}

TEST(NeedleModel, GimbalLockKeepsTheRotation) {
  State q = State::Zero();
  q[3] = 0.3;
  q[4] = 0.5 * kPi;
  q[5] = 0.2;
  const State r = state_from_pose(pose(q));
  EXPECT_LT((rotation(r) - rotation(q)).norm(), 1e-9);
  EXPECT_EQ(r[5], 0.0);
}

TEST(NeedleModel, WrapAngle) {
  EXPECT_DOUBLE_EQ(wrap_angle(kPi), kPi);
  EXPECT_DOUBLE_EQ(wrap_angle(-kPi), kPi);
  EXPECT_NEAR(wrap_angle(3.0 * kPi + 0.1), -kPi + 0.1, 1e-12);
  EXPECT_NEAR(wrap_angle(-0.2), -0.2, 1e-15);
}

TEST(CurvatureProfile, LookupAndValidation) {
  const CurvatureProfile p({0.05, 0.10}, {1.0, 2.0, 3.0});
  EXPECT_EQ(p.kappa_at(-1.0), 1.0);
  EXPECT_EQ(p.kappa_at(0.05), 2.0);  // breaks belong to the layer above
  EXPECT_EQ(p.kappa_at(0.0999), 2.0);
  EXPECT_EQ(p.kappa_at(0.2), 3.0);
  EXPECT_EQ(CurvatureProfile(4.0).kappa_at(123.0), 4.0);
  try {
    CurvatureProfile({0.05, 0.05}, {1.0, 2.0, 3.0});
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("breaks[1]"), std::string::npos) << e.what();
  }
  EXPECT_THROW(CurvatureProfile({0.05}, {1.0}), std::invalid_argument);
}

TEST(CurvatureProfile, ArcLengthLayersSplitExactly) {
  const CurvatureProfile p({0.03, 0.05}, {kKappa, 0.5 * kKappa, 2.0 * kKappa});
  const State q0 = State::Zero();
  const double u = 10.0;
  // From s0 = 0.02 to 0.07: pieces of 0.01 / 0.02 / 0.02 with the three curvatures.
  const State got = propagate(q0, p, ProfileAxis::kArcLength, 0.02, 0.05, 0.05 * u);
  State ref = propagate(q0, kKappa, 0.01, 0.01 * u);
  ref = propagate(ref, 0.5 * kKappa, 0.02, 0.02 * u);
  ref = propagate(ref, 2.0 * kKappa, 0.02, 0.02 * u);
  expect_state_near(got, ref, 1e-13);
}

TEST(CurvatureProfile, DepthLayersLocateTheCrossing) {
  // Tissue with a stiffer layer from 4 cm depth; one 5 cm step through the boundary must
  // equal many small steps that each take the curvature at their start (those cross the
  // boundary to within their own length, an O(dl^2) position error).
  const CurvatureProfile p({0.04}, {kKappa, 0.3 * kKappa});
  State q0 = State::Zero();
  q0[5] = 0.4;
  const State big = propagate(q0, p, ProfileAxis::kDepth, 0.0, 0.05, 0.05 * 3.0);
  State fine = q0;
  const int n = 200000;
  const double dl = 0.05 / n;
  for (int k = 0; k < n; ++k) fine = propagate(fine, p.kappa_at(fine[2]), dl, dl * 3.0);
  EXPECT_LT((big.head<3>() - fine.head<3>()).norm(), 5e-8);
  // Differs clearly from ignoring the layer.
  const State single = propagate(q0, kKappa, 0.05, 0.05 * 3.0);
  EXPECT_GT((big.head<3>() - single.head<3>()).norm(), 1e-4);
}

}  // namespace
}  // namespace pliant::needle
