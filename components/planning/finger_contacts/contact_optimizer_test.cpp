// Contact optimiser (eqs. 5.3-5.6) against brute force, the analytic disc optimum and the
// reported optimum of Fig. 5.6(a); the inner QP against a scan of its null-space line.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <random>

#include "models/mass_spring/object.hpp"
#include "planning/finger_contacts/contact_optimizer.hpp"
#include "planning/finger_contacts/target_model.hpp"

namespace fc = pliant::finger_contacts;
namespace ms = pliant::mass_spring;

namespace {
constexpr double kDeg = M_PI / 180.0;
Eigen::Vector2d disc_normal(double t) { return -Eigen::Vector2d(std::cos(t), std::sin(t)); }
Eigen::Vector2d polar(double mag, double deg) { return mag * Eigen::Vector2d(std::cos(deg * kDeg), std::sin(deg * kDeg)); }
}  // namespace

// Three normals: the solutions of N f = w are f0 + t z (z spans the null space of N); scan t.
TEST(MinNormForces, MatchesNullSpaceScan) {
  std::mt19937 g(5);
  std::uniform_real_distribution<double> ang(0, 2 * M_PI);
  int feasible = 0;
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<Eigen::Vector2d> n = {disc_normal(ang(g)), disc_normal(ang(g)), disc_normal(ang(g))};
    const Eigen::Vector2d w = polar(1.0, ang(g) / kDeg);
    const fc::ForceSolution s = fc::min_norm_forces(n, w);
    Eigen::Matrix<double, 2, 3> N;
    for (int i = 0; i < 3; ++i) N.col(i) = n[i];
    const Eigen::Vector3d f0 = N.transpose() * (N * N.transpose()).inverse() * w;
    const Eigen::Vector3d z(N.col(1).x() * N.col(2).y() - N.col(1).y() * N.col(2).x(),
                                              N.col(2).x() * N.col(0).y() - N.col(2).y() * N.col(0).x(),
                                              N.col(0).x() * N.col(1).y() - N.col(0).y() * N.col(1).x());
    double best = std::numeric_limits<double>::infinity();
    const double zn = z.squaredNorm();
    for (double t = -50.0; t <= 50.0; t += 1e-4) {
      const Eigen::Vector3d f = f0 + t * z / std::sqrt(zn);
      if (f.minCoeff() >= -1e-12) best = std::min(best, f.squaredNorm());
    }
    if (s.feasible) {
      ++feasible;
      EXPECT_GE(s.forces.minCoeff(), 0.0);
      EXPECT_LT((N * s.forces - w).norm(), 1e-9);
      EXPECT_LE(s.cost, best + 1e-12);  // never worse than any scanned feasible point
      if (std::isfinite(best)) {
        EXPECT_NEAR(s.cost, best, 1e-3 * best) << trial;
      }
    } else {
      EXPECT_FALSE(std::isfinite(best)) << trial;  // the scan found no feasible point either
    }
  }
  EXPECT_GT(feasible, 50);
  EXPECT_THROW(fc::min_norm_forces({}, Eigen::Vector2d(1, 0)), std::invalid_argument);
}

// On a disc the optimum loads two fingers whose normals straddle w at +-min_separation / 2:
// cost |w|^2 / (2 cos^2 20 deg). The gaps <= 175 deg (force closure) put the third finger
// 145..175 deg from the pair, where its normal points away from w: unloaded. Among those
// cost-equal places the tie-break takes the middle (gaps 160, 160, 40).
TEST(OptimiseContacts, DiscAnalyticOptimum) {
  for (double dir : {45.0, 0.0, 137.0, 300.0}) {
    const Eigen::Vector2d w = polar(0.8, dir);
    const fc::ContactPlan p = fc::optimise_contacts(disc_normal, w);
    ASSERT_TRUE(p.feasible);
    EXPECT_TRUE(p.global);
    const double expect = w.squaredNorm() / (2.0 * std::pow(std::cos(20.0 * kDeg), 2));
    EXPECT_NEAR(p.cost, expect, 1e-6 * expect) << dir;
    Eigen::Vector2d r = Eigen::Vector2d::Zero();
    int loaded = 0;
    for (int i = 0; i < 3; ++i) {
      r += p.forces[i] * p.normals[i];
      if (p.forces[i] > 1e-6) {
        ++loaded;
        // Loaded finger normals at dir +- 20 deg: finger angles at dir + 180 -+ 20.
        const double d = std::remainder(p.angles[i] / kDeg - (dir + 180.0), 360.0);
        EXPECT_NEAR(std::abs(d), 20.0, 1e-3) << dir;
      }
    }
    EXPECT_EQ(loaded, 2);
    EXPECT_NEAR(fc::smallest_gap(p.angles) / kDeg, 40.0, 1e-3);
    std::vector<double> s = p.angles;
    std::sort(s.begin(), s.end());
    const double g0 = (s[1] - s[0]) / kDeg, g1 = (s[2] - s[1]) / kDeg, g2 = 360.0 - g0 - g1;
    EXPECT_NEAR(std::max({g0, g1, g2}), 160.0, 1e-3) << dir;
    EXPECT_LT((r - w).norm(), 1e-9);
    EXPECT_TRUE(fc::admissible(p.angles, fc::ContactOptions{}));
  }
}

// Fig. 5.6(a) reports (59.98, 204.9, 244.9) deg: two fingers 40 deg apart straddling a w at
// 44.9 deg. The loaded pair is reproduced; the unloaded third finger is a tie (cost-neutral)
// that the paper's solver left at a bound (175 deg from finger 3), ours spreads to 44.9 deg.
TEST(OptimiseContacts, ReproducesFigure56aLoadedPair) {
  const fc::ContactPlan p = fc::optimise_contacts(disc_normal, polar(1.0, 44.9));
  ASSERT_TRUE(p.feasible);
  std::vector<double> loaded;
  for (int i = 0; i < 3; ++i)
    if (p.forces[i] > 1e-6) loaded.push_back(p.angles[i] / kDeg);
  ASSERT_EQ(loaded.size(), 2u);
  EXPECT_NEAR(loaded[0], 204.9, 1e-3);
  EXPECT_NEAR(loaded[1], 244.9, 1e-3);
  // The paper's angle set satisfies the constraints and costs the same.
  const std::vector<double> paper = {59.98 * kDeg, 204.9 * kDeg, 244.9 * kDeg};
  fc::ContactOptions loose;  // printed to 0.01-0.1 deg: the 175 deg gap reads 175.08
  loose.max_separation = 175.2 * kDeg;
  EXPECT_TRUE(fc::admissible(paper, loose));
  std::vector<Eigen::Vector2d> pn;
  for (double a : paper) pn.push_back(disc_normal(a));
  EXPECT_NEAR(fc::min_norm_forces(pn, polar(1.0, 44.9)).cost, p.cost, 1e-9);
}

// Global optimum against exhaustive search on a 1 deg grid, for discs, ellipses and
// restricted angle ranges (where the optimum sits on a bound): the optimiser is never worse
// than brute force, and brute force is within its grid error of the optimiser.
TEST(OptimiseContacts, GlobalAgainstBruteForce) {
  const ms::Boundary ell = ms::Boundary::Ellipse(0.05, 0.025);
  auto ell_normal = [&](double t) { return ell.inner_normal(t); };
  struct Case {
    fc::NormalFunction normal;
    Eigen::Vector2d w;
    double low, high;
  };
  const std::vector<Case> cases = {
      {disc_normal, polar(1.0, 45.0), 0.0, 2 * M_PI},        {disc_normal, polar(0.3, 200.0), 0.0, 2 * M_PI},
      {ell_normal, polar(1.0, 45.0), 0.0, 2 * M_PI},         {ell_normal, polar(2.0, 100.0), 0.0, 2 * M_PI},
      {disc_normal, polar(1.0, 45.0), 90 * kDeg, 300 * kDeg}, {ell_normal, polar(1.0, 10.0), 0.0, 250 * kDeg},
      {disc_normal, polar(1.0, 90.0), 100 * kDeg, 330 * kDeg}};
  int k = 0;
  for (const auto& c : cases) {
    SCOPED_TRACE("case " + std::to_string(k++));
    fc::ContactOptions o;
    o.theta_low = c.low;
    o.theta_high = c.high;
    const fc::ContactPlan opt = fc::optimise_contacts(c.normal, c.w, o);
    const fc::ContactPlan bf = fc::brute_force_contacts(c.normal, c.w, o, 1.0 * kDeg);
    ASSERT_EQ(opt.feasible, bf.feasible);
    if (!opt.feasible) continue;
    EXPECT_LE(opt.cost, bf.cost * (1 + 1e-9));
    EXPECT_GE(opt.cost, bf.cost * (1 - 0.02));  // a 1 deg grid is within ~1 % of the optimum
    EXPECT_TRUE(fc::admissible(opt.angles, o));
    Eigen::Vector2d r = Eigen::Vector2d::Zero();
    for (int i = 0; i < 3; ++i) {
      EXPECT_GE(opt.forces[i], 0.0);
      r += opt.forces[i] * opt.normals[i];
    }
    EXPECT_LT((r - c.w).norm(), 1e-9 * c.w.norm());
  }
}

TEST(OptimiseContacts, InfeasibleAndDegenerate) {
  // Force closure needs gaps <= 175 deg: with all fingers confined to 170..260 deg, no
  // admissible set exists at all.
  fc::ContactOptions o;
  o.theta_low = 170 * kDeg;
  o.theta_high = 260 * kDeg;
  const fc::ContactPlan p = fc::optimise_contacts(disc_normal, polar(1.0, 200.0), o);
  EXPECT_FALSE(p.feasible);
  // The paper's reported optima all satisfy the neighbour-gap constraints.
  for (const auto& a : std::vector<std::vector<double>>{{59.98, 204.9, 244.9}, {14.96, 159.9, 199.9},
                                                         {7.54, 182.54, 327.54}, {48.59, 88.59, 234.39},
                                                         {0, 170, 253.8},        {29.07, 116.93, 233.86},
                                                         {0, 175, 320},          {76.93, 116.93, 261.94},
                                                         {25.18, 199.48, 262.22}, {0, 175, 262.62},
                                                         {141.05, 303.66, 343.66}, {96.37, 169.35, 288.29}}) {
    fc::ContactOptions loose;  // the printed angles are rounded to 0.01-0.1 deg
    loose.min_separation = 39.9 * kDeg;
    loose.max_separation = 175.2 * kDeg;
    EXPECT_TRUE(fc::admissible({a[0] * kDeg, a[1] * kDeg, a[2] * kDeg}, loose)) << a[0] << " " << a[1] << " " << a[2];
  }
  // w = 0: zero forces, feasible.
  const fc::ContactPlan z = fc::optimise_contacts(disc_normal, Eigen::Vector2d::Zero());
  EXPECT_TRUE(z.feasible);
  EXPECT_EQ(z.cost, 0.0);
  // Bad input.
  EXPECT_THROW(fc::optimise_contacts(disc_normal, Eigen::Vector2d(std::nan(""), 0)), std::invalid_argument);
  fc::ContactOptions bad;
  bad.min_separation = 3.5;
  EXPECT_THROW(fc::optimise_contacts(disc_normal, polar(1, 0), bad), std::invalid_argument);
}

// w from the planner's model: the condensed stiffness at the centre of a supported disc is
// isotropic by symmetry (rings of 6k nodes), and w scales linearly with the displacement.
TEST(TargetModel, ResultantFromCondensedStiffness) {
  ms::ObjectOptions o;
  o.rings = {6, 12, 18};
  const ms::Network net = ms::make_object(o);
  const ms::MaterialPoint centre = net.mesh().locate({0, 0});
  const Eigen::Vector2d d(0.005, 0.005);
  const Eigen::Vector2d w = fc::required_resultant(net, centre, d);
  EXPECT_NEAR(std::atan2(w.y(), w.x()), M_PI / 4, 1e-6);
  EXPECT_LT((fc::required_resultant(net, centre, 2 * d) - 2 * w).norm(), 1e-12);
  const Eigen::Matrix2d K = net.point_stiffness(centre);
  EXPECT_NEAR(K(0, 0), K(1, 1), 1e-6 * K(0, 0));
  EXPECT_GT(K(0, 0), 0.0);
  EXPECT_THROW(fc::required_resultant(net, centre, Eigen::Vector2d(std::nan(""), 0)), std::invalid_argument);
}
