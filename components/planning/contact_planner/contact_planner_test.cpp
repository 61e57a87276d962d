// Target curves and the foot-point planner (eqs. 3.7-3.9) against brute force.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>

#include "planning/contact_planner/target_curve.hpp"

namespace cp = pliant::contact_planner;

namespace {
cp::FootPoint brute_force(const cp::TargetCurve& c, const Eigen::Vector2d& p) {
  cp::FootPoint best;
  best.distance = 1e300;
  const int n = 200000;
  for (int k = 0; k < n; ++k) {
    const double d = (c.point(double(k) / n) - p).norm();
    if (d < best.distance) {
      best.distance = d;
      best.sigma = double(k) / n;
    }
  }
  return best;
}
std::string write(const std::string& name, const std::string& text) {
  const std::string path = "/tmp/contact_planner_test_" + std::to_string(::getpid()) + "_" + name;
  std::ofstream(path) << text;
  return path;
}
}  // namespace

TEST(ContactPlanner, FootPointsMatchBruteForceOnTheEllipseAndTheDiamond) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.07, 0.07);
  for (const auto& curve : {cp::TargetCurve::Ellipse(0.05, 0.032), cp::TargetCurve::Diamond(0.05)}) {
    for (int k = 0; k < 15; ++k) {
      const Eigen::Vector2d p(u(rng), u(rng));
      const auto fp = cp::foot_point(curve, p);
      const auto bf = brute_force(curve, p);
      EXPECT_LE(fp.distance, bf.distance + 1e-12) << curve.description() << " p " << p.transpose();
      EXPECT_NEAR(fp.distance, bf.distance, 1e-7) << curve.description();  // brute-force grid: ~2 um on the diamond
      EXPECT_NEAR((fp.point - p).norm(), fp.distance, 1e-15);
    }
  }
}

TEST(ContactPlanner, ContactsOnTheInitialCircleGoToTheirFootPoints) {
  // 12 contacts on the 4 cm circle: the foot point on the ellipse keeps the quadrant, and the
  // ones on the axes map to the axes (sigma = k / 4).
  const auto ellipse = cp::TargetCurve::Ellipse(0.05, 0.032);
  std::vector<Eigen::Vector2d> c;
  for (int i = 0; i < 12; ++i) c.emplace_back(0.04 * std::cos(2 * M_PI * i / 12), 0.04 * std::sin(2 * M_PI * i / 12));
  const auto plan = cp::plan_contacts(ellipse, c);
  ASSERT_EQ(plan.size(), 12u);
  for (int i : {0, 3, 6, 9}) EXPECT_NEAR(plan[i].sigma, i / 12.0, 1e-9) << i;
  EXPECT_NEAR(plan[0].distance, 0.01, 1e-12);
  EXPECT_NEAR(plan[3].distance, 0.008, 1e-12);
}

TEST(ContactPlanner, AreasOfTheSeedTargets) {
  EXPECT_NEAR(cp::TargetCurve::Diamond(0.05).area(), 0.005, 1e-15);
  EXPECT_NEAR(cp::TargetCurve::Ellipse(0.05, 0.032).area(), M_PI * 0.05 * 0.032, 1e-15);
  // The tripled-vertex B-spline is the polygon itself: an edge midpoint lies on the edge.
  const auto d = cp::TargetCurve::Diamond(0.05);
  EXPECT_NEAR(d.point(0.125).x() + d.point(0.125).y(), 0.05, 1e-15);
  EXPECT_NEAR(d.point(0.25).y(), 0.05, 1e-15);
}

TEST(ContactPlanner, SplineDerivativesMatchFiniteDifferences) {
  const auto s = cp::TargetCurve::BSpline({{0.05, 0.0}, {0.03, 0.04}, {-0.02, 0.05}, {-0.05, 0.0}, {-0.01, -0.04}, {0.03, -0.03}});
  const double h = 1e-6;
  for (double x : {0.03, 0.21, 0.5, 0.77}) {
    EXPECT_LT((s.d1(x) - (s.point(x + h) - s.point(x - h)) / (2 * h)).norm(), 1e-6);
    EXPECT_LT((s.d2(x) - (s.d1(x + h) - s.d1(x - h)) / (2 * h)).norm(), 1e-4);
  }
  const auto e = cp::TargetCurve::Ellipse(0.05, 0.032);
  EXPECT_LT((e.d1(0.3) - (e.point(0.3 + h) - e.point(0.3 - h)) / (2 * h)).norm(), 1e-8);
}

TEST(ContactPlanner, RefusesSelfIntersectingAndOpenCurves) {
  EXPECT_THROW(cp::TargetCurve::Polygon({{0, 0}, {0.05, 0.05}, {0.05, 0}, {0, 0.05}}), std::invalid_argument);  // bow tie
  const std::string open = write("open.txt", "0.05 0\n0 0.05\n-0.05 0\n0 -0.05\n");
  try {
    cp::TargetCurve::FromContourFile(open);
    FAIL() << "an open contour must be refused";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("does not close"), std::string::npos) << e.what();
  }
  const std::string bad = write("bad.txt", "# x y\n0.05 0\n0 zero\n");
  try {
    cp::TargetCurve::FromContourFile(bad);
    FAIL() << "a malformed line must be refused";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(":3:"), std::string::npos) << e.what();
  }
  const std::string crossing = write("cross.txt", "0 0\n0.05 0.05\n0.05 0\n0 0.05\n0 0\n");
  EXPECT_THROW(cp::TargetCurve::FromContourFile(crossing), std::runtime_error);
  const std::string good = write("good.txt", "# diamond\n0.05 0\n0 0.05\n-0.05 0\n0 -0.05\n0.05 0\n");
  EXPECT_NEAR(cp::TargetCurve::FromContourFile(good).area(), 0.005, 1e-15);
  for (const auto& f : {open, bad, crossing, good}) std::remove(f.c_str());
}

TEST(ContactPlanner, CornersOfThePolygonTargetsOnly) {
  const auto d = cp::TargetCurve::Diamond(0.05).corners(M_PI / 6);
  ASSERT_EQ(d.size(), 4u);
  for (int k = 0; k < 4; ++k) {
    EXPECT_NEAR(d[k].sigma, k / 4.0, 1e-15);
    EXPECT_NEAR(d[k].turn, M_PI / 2, 1e-12);
  }
  EXPECT_NEAR((cp::TargetCurve::Diamond(0.05).point(d[1].sigma) - Eigen::Vector2d(0.0, 0.05)).norm(), 0.0, 1e-15);
  EXPECT_TRUE(cp::TargetCurve::Ellipse(0.05, 0.032).corners(1e-3).empty());
  EXPECT_TRUE(cp::TargetCurve::BSpline({{0.05, 0.0}, {0.0, 0.05}, {-0.05, 0.0}, {0.0, -0.05}}).corners(1e-3).empty());
  std::vector<Eigen::Vector2d> round;  // a digitised circle: 3.6 deg turns, no corner at 30 deg
  for (int k = 0; k < 100; ++k) round.emplace_back(0.04 * std::cos(2 * M_PI * k / 100), 0.04 * std::sin(2 * M_PI * k / 100));
  EXPECT_TRUE(cp::TargetCurve::Polygon(round).corners(M_PI / 6).empty());
  EXPECT_EQ(cp::TargetCurve::Polygon(round).corners(0.06).size(), 100u);
  EXPECT_THROW(cp::TargetCurve::Diamond(0.05).corners(0.0), std::invalid_argument);
}

// The seed's case: n contacts on the initial 4 cm circle, the diamond target. Unconstrained,
// no foot point comes within 7.07 mm of a corner (a convex corner is a local maximum of the
// distance along the curve): the cause of the cut corners. With the corner constraint each
// corner is some contact's sigma_i, the other contacts keep their foot points, and the choice
// is the constrained minimum of Pi: brute force over every injective corner -> contact map.
TEST(ContactPlanner, EveryDiamondCornerGetsTheContactThatRaisesPiLeastAgainstBruteForce) {
  const auto diamond = cp::TargetCurve::Diamond(0.05);
  const auto corners = diamond.corners(cp::PlanOptions{}.corner_angle);
  ASSERT_EQ(corners.size(), 4u);
  for (int n : {12, 18, 24, 36}) {
    std::vector<Eigen::Vector2d> c;
    for (int i = 0; i < n; ++i) c.emplace_back(0.04 * std::cos(2 * M_PI * i / n), 0.04 * std::sin(2 * M_PI * i / n));
    cp::PlanOptions seed_pi;
    seed_pi.corners = false;
    const auto free_plan = cp::plan_contacts(diamond, c, seed_pi);
    const auto plan = cp::plan_contacts(diamond, c);
    ASSERT_EQ(plan.size(), std::size_t(n));
    double nearest = 1e300;
    for (const auto& fp : free_plan)
      for (const auto& k : corners) nearest = std::min(nearest, (fp.point - diamond.point(k.sigma)).norm());
    EXPECT_NEAR(nearest, 0.005 * std::sqrt(2.0), 1e-6) << n;
    // Brute force: the injective map corners -> contacts with the least total increase of Pi.
    std::vector<double> inc(4 * n);
    for (int k = 0; k < 4; ++k)
      for (int i = 0; i < n; ++i)
        inc[k * n + i] = (c[i] - diamond.point(corners[k].sigma)).squaredNorm() - std::pow(free_plan[i].distance, 2);
    double best = 1e300;
    for (int a = 0; a < n; ++a)
      for (int b = 0; b < n; ++b)
        for (int d = 0; d < n; ++d)
          for (int e = 0; e < n; ++e) {
            if (a == b || a == d || a == e || b == d || b == e || d == e) continue;
            best = std::min(best, inc[a] + inc[n + b] + inc[2 * n + d] + inc[3 * n + e]);
          }
    double pi = 0.0, pi_free = 0.0;
    int at_corners = 0;
    for (int i = 0; i < n; ++i) {
      pi += std::pow(plan[i].distance, 2);
      pi_free += std::pow(free_plan[i].distance, 2);
      EXPECT_NEAR((plan[i].point - c[i]).norm(), plan[i].distance, 1e-15);
      bool corner = false;
      for (const auto& k : corners) corner |= std::abs(plan[i].sigma - k.sigma) < 1e-15;
      if (corner) ++at_corners;
      else EXPECT_EQ(plan[i].sigma, free_plan[i].sigma) << n << " contact " << i;  // the rest keep their foot points
    }
    EXPECT_EQ(at_corners, 4) << n;
    EXPECT_NEAR(pi - pi_free, best, 1e-15) << n;
    // The contacts on the axes take the corners when there are any (12, 24, 36: i = k n / 4);
    // for 18 the corners at 90 / 270 deg go to the lower of the two equidistant contacts (80 / 260 deg).
    if (n % 4 == 0)
      for (int k = 0; k < 4; ++k) EXPECT_EQ(plan[k * n / 4].sigma, corners[k].sigma) << n;
    else {
      EXPECT_EQ(plan[0].sigma, 0.0);
      EXPECT_EQ(plan[4].sigma, 0.25);
      EXPECT_EQ(plan[9].sigma, 0.5);
      EXPECT_EQ(plan[13].sigma, 0.75);
    }
  }
  // More corners than contacts: the constraint cannot hold, the foot points stay.
  const std::vector<Eigen::Vector2d> three{{0.04, 0.0}, {-0.02, 0.03}, {-0.02, -0.03}};
  const auto p3 = cp::plan_contacts(diamond, three), f3 = cp::plan_contacts(diamond, three, [] {
    cp::PlanOptions o;
    o.corners = false;
    return o;
  }());
  for (int i = 0; i < 3; ++i) EXPECT_EQ(p3[i].sigma, f3[i].sigma);
  cp::PlanOptions bad;
  bad.corner_angle = 0.0;
  EXPECT_THROW(cp::plan_contacts(diamond, three, bad), std::invalid_argument);
}

TEST(ContactPlanner, TheEllipseHasNoCornersAndKeepsItsFootPoints) {
  const auto ellipse = cp::TargetCurve::Ellipse(0.05, 0.032);
  std::vector<Eigen::Vector2d> c;
  for (int i = 0; i < 36; ++i) c.emplace_back(0.04 * std::cos(2 * M_PI * i / 36), 0.04 * std::sin(2 * M_PI * i / 36));
  cp::PlanOptions off;
  off.corners = false;
  const auto a = cp::plan_contacts(ellipse, c), b = cp::plan_contacts(ellipse, c, off);
  for (int i = 0; i < 36; ++i) EXPECT_EQ(a[i].sigma, b[i].sigma);
}
