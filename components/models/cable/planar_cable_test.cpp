// Planar cable model: analytic arc and Euler buckling, warm start, continuation, infeasible
// ends, discretisation convergence.
#include <gtest/gtest.h>

#include <cmath>

#include "models/cable/planar_cable.hpp"

namespace pliant::cable {
namespace {

constexpr double kPi = 3.14159265358979323846;

CableOptions opts(int n = 100) {
  CableOptions o;
  o.length = 0.5;
  o.segments = n;
  o.bending_stiffness = 2e-3;
  return o;
}

TEST(PlanarCable, OptionsValidation) {
  std::string why;
  CableOptions o = opts();
  EXPECT_TRUE(o.IsValid(&why));
  o.length = -1;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("length"), std::string::npos);
  o = opts();
  o.segments = 2;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_THROW(PlanarCable{o}, std::invalid_argument);
}

// Symmetric ends on a circle: the exact solution is the circular arc, zero end force,
// energy EI Phi^2 / (2 L).
TEST(PlanarCable, SymmetricArcIsCircle) {
  const CableOptions o = opts(200);
  const double L = o.length, big_phi = 2.0;  // rad of total turning
  const double R = L / big_phi, chord = 2.0 * R * std::sin(0.5 * big_phi);
  PlanarCable cable(o);
  const SolveReport r = cable.solve_from_scratch({-0.5 * chord, 0.0, -0.5 * big_phi}, {0.5 * chord, 0.0, 0.5 * big_phi});
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_TRUE(r.stable);
  // Centre of the circle below the chord (the arc turns counter-clockwise: bulges to -y).
  const Eigen::Vector2d centre(0.0, R * std::cos(0.5 * big_phi));
  std::vector<Eigen::Vector2d> pts;
  cable.nodes(&pts);
  double worst = 0.0;
  for (const auto& p : pts) worst = std::max(worst, std::abs((p - centre).norm() - R));
  EXPECT_LT(worst, 2e-5 * L);  // O(h^2) discretisation of the chord
  EXPECT_LT(cable.end_force().norm(), 1e-3 * o.bending_stiffness / (L * L));
  EXPECT_NEAR(cable.energy(), o.bending_stiffness * big_phi * big_phi / (2.0 * L), 1e-6 * cable.energy());
}

// Ends aligned (theta1 = theta2 = 0) and pushed together slightly: clamped-clamped Euler
// buckling, force 4 pi^2 EI / L^2, shape (delta/2)(1 - cos(2 pi x / d)), delta = 2 sqrt(d dL)/pi.
TEST(PlanarCable, ClampedEulerBuckling) {
  CableOptions o = opts(200);
  o.feasibility_margin = 1e-5;
  const double L = o.length, dL = 1e-3 * L, d = L - dL;
  PlanarCable cable(o);
  const SolveReport r = cable.solve_from_scratch({-0.5 * d, 0.0, 0.0}, {0.5 * d, 0.0, 0.0});
  ASSERT_TRUE(r.ok()) << r.message;
  const double p_euler = 4.0 * kPi * kPi * o.bending_stiffness / (L * L);
  // The cable pushes the right gripper outwards (+x).
  EXPECT_NEAR(cable.end_force().x(), p_euler, 0.01 * p_euler);
  EXPECT_NEAR(cable.end_force().y(), 0.0, 1e-6 * p_euler);
  std::vector<Eigen::Vector2d> pts;
  cable.sample(101, &pts);
  const double delta = 2.0 * std::sqrt(d * dL) / kPi;
  double peak = 0.0;
  for (const auto& p : pts) peak = std::max(peak, std::abs(p.y()));
  EXPECT_NEAR(peak, delta, 0.02 * delta);
  // Shape: compare with the mode at each sample's x.
  const double sign = pts[50].y() > 0 ? 1.0 : -1.0;
  for (const auto& p : pts) {
    const double y_mode = sign * 0.5 * delta * (1.0 - std::cos(2.0 * kPi * (p.x() + 0.5 * d) / d));
    EXPECT_NEAR(p.y(), y_mode, 0.03 * delta);
  }
}

TEST(PlanarCable, EndConstraintAndSampling) {
  PlanarCable cable(opts());
  const GripperPose l{-0.15, 0.02, 0.6}, r{0.17, -0.03, -0.9};
  ASSERT_TRUE(cable.solve_from_scratch(l, r).ok());
  std::vector<Eigen::Vector2d> nodes, s;
  cable.nodes(&nodes);
  EXPECT_NEAR(nodes.front().x(), l.x, 1e-15);
  EXPECT_NEAR(nodes.back().x(), r.x, 1e-9);
  EXPECT_NEAR(nodes.back().y(), r.y, 1e-9);
  cable.sample(100, &s);
  ASSERT_EQ(s.size(), 100u);
  EXPECT_NEAR((s.front() - nodes.front()).norm(), 0.0, 1e-12);
  EXPECT_NEAR((s.back() - nodes.back()).norm(), 0.0, 1e-9);
  double len = 0.0;
  for (size_t i = 1; i < s.size(); ++i) {
    const double step = (s[i] - s[i - 1]).norm();
    EXPECT_NEAR(step, 0.5 / 99.0, 1e-4);  // chords of an arc-length-uniform sampling
    len += step;
  }
  EXPECT_NEAR(len, 0.5, 1e-3);
  EXPECT_THROW(cable.sample(1, &s), std::invalid_argument);
}

// Warm start: a 1 mm / 0.5 deg step of one gripper converges in a few iterations.
TEST(PlanarCable, WarmStartConvergesFast) {
  PlanarCable cable(opts());
  GripperPose l{-0.15, 0.0, 0.5}, r{0.15, 0.0, -0.5};
  ASSERT_TRUE(cable.solve_from_scratch(l, r).ok());
  int worst = 0;
  for (int k = 0; k < 50; ++k) {
    r.x += 0.001 * std::cos(0.1 * k);
    r.y += 0.001 * std::sin(0.13 * k);
    l.theta += 0.5 * kPi / 180.0;
    const SolveReport rep = cable.solve(l, r);
    ASSERT_TRUE(rep.ok()) << rep.message;
    worst = std::max(worst, rep.iterations);
  }
  EXPECT_LE(worst, 4);
}

TEST(PlanarCable, InfeasibleEndsRejectedStateKept) {
  PlanarCable cable(opts());
  const GripperPose l{-0.1, 0.0, 0.3}, r{0.1, 0.0, -0.3};
  ASSERT_TRUE(cable.solve_from_scratch(l, r).ok());
  const Eigen::VectorXd before = cable.angles();
  SolveReport rep = cable.solve(l, {0.45, 0.0, 0.0});  // 0.55 m apart, L = 0.5
  EXPECT_EQ(rep.status, SolveStatus::kInfeasible);
  EXPECT_NE(rep.message.find("apart"), std::string::npos);
  EXPECT_EQ(cable.angles(), before);
  EXPECT_DOUBLE_EQ(cable.right().x, 0.1);
  rep = cable.move_to(l, {0.399, 0.0, 0.0}, 10);  // 0.499 m: inside L but beyond the margin
  EXPECT_EQ(rep.status, SolveStatus::kInfeasible);
  rep = cable.solve(l, {std::nan(""), 0.0, 0.0});
  EXPECT_EQ(rep.status, SolveStatus::kInfeasible);
  PlanarCable fresh(opts());
  EXPECT_EQ(fresh.solve_from_scratch({0, 0, 0}, {0.6, 0, 0}).status, SolveStatus::kInfeasible);
  EXPECT_FALSE(fresh.has_shape());
  EXPECT_FALSE(fresh.solve({0, 0, 0}, {0.1, 0, 0}).ok());  // no shape to warm-start from
}

// A long continuation and a cold start at the same ends find the same (stable) shape.
TEST(PlanarCable, ContinuationMatchesColdStart) {
  PlanarCable a(opts()), b(opts());
  ASSERT_TRUE(a.solve_from_scratch({-0.18, 0.0, 0.5}, {0.18, 0.0, -0.5}).ok());
  const GripperPose l{-0.12, 0.05, 0.9}, r{0.2, -0.04, -0.2};
  const SolveReport ra = a.move_to(l, r, 20);
  ASSERT_TRUE(ra.ok()) << ra.message;
  EXPECT_TRUE(ra.stable);
  ASSERT_TRUE(b.solve_from_scratch(l, r).ok());
  EXPECT_LT((a.angles() - b.angles()).lpNorm<Eigen::Infinity>(), 1e-7);
}

// The discrete shape converges at second order in h.
TEST(PlanarCable, DiscretisationConvergence) {
  const GripperPose l{-0.15, 0.0, 1.0}, r{0.15, 0.05, -0.7};
  std::vector<Eigen::Vector2d> s[3];
  const int ns[3] = {50, 100, 400};
  for (int i = 0; i < 3; ++i) {
    PlanarCable c(opts(ns[i]));
    ASSERT_TRUE(c.solve_from_scratch(l, r).ok());
    c.sample(51, &s[i]);
  }
  double e50 = 0, e100 = 0;
  for (int k = 0; k < 51; ++k) {
    e50 = std::max(e50, (s[0][k] - s[2][k]).norm());
    e100 = std::max(e100, (s[1][k] - s[2][k]).norm());
  }
  EXPECT_LT(e100, 1e-4 * 0.5);
  EXPECT_GT(e50 / e100, 3.0);  // ~4 for O(h^2)
}

}  // namespace
}  // namespace pliant::cable
