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
