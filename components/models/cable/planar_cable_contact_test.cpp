// Pins and the sliding left jaw of PlanarCable against hand-computed cases:
//  - a nearly inextensible string (small EI) drawn through the open jaw of F around one pin:
//    the geometry straight - arc - straight (wrap pi/2, length 2 a + pi R / 2), tension equal
//    on both sides (frictionless), the jaw's friction at F, no penetration;
//  - the same with Coulomb friction at the pin: capstan T_M / T_F = e^{mu psi} at slip;
//  - the jaw slides only beyond its friction, a closed jaw never;
//  - pins far from the cable change nothing; a start inside a pin or overlapping pins are refused.
#include <gtest/gtest.h>

#include <cmath>

#include "models/cable/planar_cable.hpp"

namespace pliant::cable {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kR = 0.05;    // pin radius + cable radius
constexpr double kArm = 0.2;   // straight span lengths of the final configuration
constexpr double kJaw = 5.0;   // N

CableOptions string_options(double mu) {
  CableOptions o;
  o.length = 0.2;                 // active length at the start; the jaw feeds the rest
  o.max_length = 0.8;
  o.segments = 100;
  o.bending_stiffness = 1e-4;     // EI / R^2 = 0.04 N << the jaw's 5 N: a string
  o.cable_radius = 0.004;
  o.pins = {{0.0, 0.0, kR - 0.004}};
  o.pin_friction = mu;
  return o;
}

GripperPose lerp(const GripperPose& a, const GripperPose& b, double t) {
  return {a.x + t * (b.x - a.x), a.y + t * (b.y - a.y), a.theta + t * (b.theta - a.theta)};
}

// F at (-a, R) holding the cable along +x (its tangent line touches the pin's top); M drapes
// it over the pin and down its right side to (R, -a) pointing -y: straight - quarter arc -
// straight, wrapped clockwise.
void wrap_quarter(PlanarCable* c, int steps_per_leg = 30) {
  const GripperPose f{-kArm, kR, 0.0};
  const GripperPose waypoints[] = {{-0.02, kR + 0.02, 0.0},
                                   {0.12, kR + 0.03, -0.4},
                                   {0.13, -0.05, -kPi / 2},
                                   {kR, -0.15, -kPi / 2},
                                   {kR, -kArm, -kPi / 2}};
  ASSERT_TRUE(c->solve_from_scratch(f, waypoints[0]).ok());
  c->set_left_jaw(false, kJaw);
  for (int w = 1; w < 5; ++w) {
    const GripperPose a = waypoints[w - 1], b = waypoints[w];
    for (int k = 1; k <= steps_per_leg; ++k) {
      const SolveReport r = c->solve(f, lerp(a, b, static_cast<double>(k) / steps_per_leg));
      ASSERT_TRUE(r.ok()) << "leg " << w << " step " << k << ": " << r.message;
      ASSERT_GT(c->min_clearance(), -1e-4) << "leg " << w << " step " << k;
    }
  }
}

// 120 sliding steps (the open jaw's length is an unknown of the contact Newton: ~4 iterations a
// step). Tolerances: the wrap and the spans follow the string up to the bending length
// sqrt(EI / T) = 4.5 mm at each end of the arc; the tensions to 1 % (the solver's residual is
// 1e-10 L, the 1 % covers the bending's share of the axial force near the clamps).
TEST(CablePins, FrictionlessWrapMatchesTheStringAndTensionIsEqualOnBothSides) {
  PlanarCable c(string_options(0.0));
  ASSERT_NO_FATAL_FAILURE(wrap_quarter(&c));
  const auto ps = c.pin_states();
  ASSERT_EQ(ps.size(), 1u);
  EXPECT_TRUE(ps[0].touching);
  EXPECT_EQ(ps[0].side, -1);  // clockwise walking from F to M
  // The contact arc of an elastica falls short of the string's by about the bending length
  // sqrt(EI / T) / R at each end (4.5 mm / 50 mm here).
  EXPECT_NEAR(ps[0].wrap_angle, kPi / 2, 2.0 * std::sqrt(1e-4 / kJaw) / kR);
  // The string's length: two spans and the quarter arc (nodes sit outside R by <= h^2/8R).
  EXPECT_NEAR(c.active_length(), 2 * kArm + kPi * kR / 2, 1e-3);
  // The jaw holds the configurational force at its friction; the tension is the same on both
  // sides of a frictionless pin.
  EXPECT_NEAR(c.sliding_force_left(), kJaw, 1e-3 * kJaw);
  EXPECT_NEAR(c.tension_left(), kJaw, 0.01 * kJaw);
  EXPECT_NEAR(c.tension_right(), c.tension_left(), 0.01 * kJaw);
  // No penetration of the polyline (bound: 0.1 mm); the wrapped nodes hug the pin.
  EXPECT_GT(c.min_clearance(), -1e-4);
  EXPECT_LT(c.min_clearance(), 1e-3);
  // Hand-computed shape: on y = R before the pin, on x = R after it.
  std::vector<Eigen::Vector2d> p;
  c.nodes(&p);
  for (const auto& q : p) {
    if (q.x() < -0.02) {
      EXPECT_NEAR(q.y(), kR, 5e-4) << q.transpose();
    }
    if (q.y() < -0.02) {
      EXPECT_NEAR(q.x(), kR, 5e-4) << q.transpose();
    }
  }
}

// Coulomb mu = 0.3 at the pin, the cable pulled on through F's jaw: at slip the tension grows
// across the wrap as T_M = T_F e^{mu psi} (capstan). Measured (60 steps per leg): psi 86.8 deg, T_F 4.99 N, ratio
// 1.605 against e^{mu psi} = 1.575 (+1.9 %: the friction is regularised over 10 um of slip and
// lagged one step in the normal force; the bending length takes ~3 deg off the string's wrap).
TEST(CablePins, CapstanRatioAtSlip) {
  const double mu = 0.3;
  PlanarCable c(string_options(mu));
  ASSERT_NO_FATAL_FAILURE(wrap_quarter(&c));
  // Keep pulling M down: the cable slides over the pin and through F.
  const double l0 = c.active_length();
  for (int k = 1; k <= 20; ++k) ASSERT_TRUE(c.solve({-kArm, kR, 0.0}, {kR, -kArm - 0.001 * k, -kPi / 2}).ok()) << k;
  EXPECT_GT(c.active_length(), l0 + 0.015);  // it slid
  const auto ps = c.pin_states();
  ASSERT_TRUE(ps[0].touching);
  const double expected = std::exp(mu * ps[0].wrap_angle);
  EXPECT_NEAR(ps[0].wrap_angle, kPi / 2, 2.0 * std::sqrt(1e-4 / kJaw) / kR);
  EXPECT_NEAR(c.tension_left(), kJaw, 0.01 * kJaw);
  EXPECT_NEAR(c.tension_right() / c.tension_left(), expected, 0.03 * expected)
      << "T_M " << c.tension_right() << " T_F " << c.tension_left();
}

TEST(CablePins, JawSlidesOnlyBeyondItsFriction) {
  CableOptions o;  // the bench's cable, no pins
  o.bending_stiffness = 2e-3;
  o.max_length = 0.8;
  PlanarCable c(o);
  const GripperPose f{-0.17, 0.0, 0.6};
  const double jaw = 0.5;  // N
  ASSERT_TRUE(c.solve_from_scratch(f, {0.17, 0.0, -0.6}).ok());
  c.set_left_jaw(false, jaw);
  // Moved about, the cable's force at F stays below the jaw's friction: no slip.
  for (int k = 1; k <= 20; ++k) {
    ASSERT_TRUE(c.solve(f, {0.17 + 0.001 * k, 0.002 * k, -0.6 + 0.01 * k}).ok()) << k;
    EXPECT_LT(std::abs(c.sliding_force_left()), jaw) << k;
    EXPECT_EQ(c.active_length(), 0.5) << k;
  }
  // Pulled beyond its length: the cable slides in, the force at F sits at the friction.
  for (int k = 1; k <= 40; ++k) ASSERT_TRUE(c.solve(f, {0.19 + 0.004 * k, 0.0, -0.6 + 0.015 * k}).ok()) << k;
  EXPECT_GT(c.active_length(), 0.5 + 0.01);
  EXPECT_NEAR(c.sliding_force_left(), jaw, 1e-3 * jaw);
  // Closed: the length is fixed however M moves; the cable pulls harder.
  c.set_left_jaw(true);
  const double l = c.active_length(), t_open = c.tension_right();
  for (int k = 1; k <= 5; ++k) ASSERT_TRUE(c.solve(f, {0.35 + 0.0001 * k, 0.0, 0.0}).ok()) << k;
  EXPECT_EQ(c.active_length(), l);
  EXPECT_GT(c.tension_right(), t_open);
  // Open again with a high friction: still no slip.
  c.set_left_jaw(false, 1e3);
  ASSERT_TRUE(c.solve(f, {0.35, 0.0, 0.0}).ok());
  EXPECT_EQ(c.active_length(), l);
  EXPECT_THROW(c.set_left_jaw(false, -1.0), std::invalid_argument);
}

TEST(CablePins, FarPinsChangeNothing) {
  CableOptions o;
  o.bending_stiffness = 2e-3;
  PlanarCable plain(o);
  o.pins = {{0.0, 0.3, 0.01}, {0.2, -0.3, 0.02}};
  o.cable_radius = 0.004;
  PlanarCable pinned(o);
  const GripperPose l{-0.15, 0.0, 0.5};
  GripperPose r{0.15, 0.0, -0.5};
  ASSERT_TRUE(plain.solve_from_scratch(l, r).ok());
  ASSERT_TRUE(pinned.solve_from_scratch(l, r).ok());
  for (int k = 0; k < 20; ++k) {
    r.x += 0.001;
    r.theta += 0.01;
    ASSERT_TRUE(plain.solve(l, r).ok());
    ASSERT_TRUE(pinned.solve(l, r).ok());
  }
  EXPECT_LT((plain.angles() - pinned.angles()).lpNorm<Eigen::Infinity>(), 1e-8);
  EXPECT_FALSE(pinned.pin_states()[0].touching);
  EXPECT_NEAR(plain.tension_right(), pinned.tension_right(), 1e-9);
}

TEST(CablePins, StartInsideAPinAndOverlappingPinsAreRefused) {
  CableOptions o;
  o.pins = {{-0.145, 0.0, 0.01}};
  o.cable_radius = 0.004;
  PlanarCable c(o);
  const SolveReport r = c.solve_from_scratch({-0.15, 0.0, 0.0}, {0.15, 0.0, 0.0});  // clamped inside the pin
  EXPECT_EQ(r.status, SolveStatus::kInfeasible);
  EXPECT_NE(r.message.find("inside pin 0"), std::string::npos) << r.message;
  EXPECT_FALSE(c.has_shape());
  o.pins = {{0.0, 0.0, 0.01}, {0.025, 0.0, 0.01}};  // 5 mm gap < one cable diameter
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("pins 0"), std::string::npos) << why;
  EXPECT_THROW(PlanarCable{o}, std::invalid_argument);
}

}  // namespace
}  // namespace pliant::cable
