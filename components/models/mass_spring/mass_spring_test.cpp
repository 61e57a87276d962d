// Unit tests of the mass-spring-damper library: meshes, energy conservation without damping,
// implicit stability at the dough parameters, analytic Voigt and three-element responses,
// static condensation against a long dynamic run.
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <cmath>
#include <random>

#include "models/mass_spring/network.hpp"

namespace ms = pliant::mass_spring;

namespace {
ms::Mesh disc(double r = 0.04, std::vector<int> rings = {6, 12, 18}) {
  return ms::make_ring_mesh(ms::Boundary::Circle(r), rings);
}
double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }
double mesh_area(const ms::Mesh& m) {
  double a = 0;
  for (const auto& t : m.triangles) a += 0.5 * cross(m.nodes[t[1]] - m.nodes[t[0]], m.nodes[t[2]] - m.nodes[t[0]]);
  return a;
}
Eigen::VectorXd random_velocities(int dof, double scale, unsigned seed) {
  std::mt19937 g(seed);
  std::normal_distribution<double> n(0.0, scale);
  Eigen::VectorXd v(dof);
  for (int i = 0; i < dof; ++i) v[i] = n(g);
  return v;
}
}  // namespace

TEST(Mesh, RingMeshTopologyAndArea) {
  // Counts: 3 rings of 6, 12, 18: triangles = 6 + (6+12) + (12+18) = 54; nodes 37;
  // edges = circumferential 36 + fan 6 + zipper 18 + 30 = 90 (Euler: V - E + F = 1 + 1).
  const ms::Mesh m = disc();
  EXPECT_EQ(m.node_count(), 37);
  EXPECT_EQ(static_cast<int>(m.triangles.size()), 54);
  EXPECT_EQ(m.element_count(), 90);
  EXPECT_EQ(m.node_count() - m.element_count() + static_cast<int>(m.triangles.size()), 1);
  EXPECT_EQ(m.boundary_nodes.size(), 18u);
  for (const auto& t : m.triangles) EXPECT_GT(cross(m.nodes[t[1]] - m.nodes[t[0]], m.nodes[t[2]] - m.nodes[t[0]]), 0.0);
  // The polygon area of an inscribed 18-gon: 0.5 n r^2 sin(2 pi / n).
  EXPECT_NEAR(mesh_area(m), 0.5 * 18 * 0.04 * 0.04 * std::sin(2 * M_PI / 18), 1e-12);
  // The benchmark disc: rings 10, 19, 29 give 145 elements.
  EXPECT_EQ(disc(0.04, {10, 19, 29}).element_count(), 145);
}

TEST(Mesh, EllipseAndPolygonBoundaries) {
  const ms::Boundary e = ms::Boundary::Ellipse(0.05, 0.032);
  EXPECT_NEAR(e.radius(0.0), 0.05, 1e-15);
  EXPECT_NEAR(e.radius(M_PI / 2), 0.032, 1e-15);
  // Inner normal of the ellipse at the point (a cos t, b sin t) is -(b cos t, a sin t)/|.|.
  const double t = 0.7;
  const Eigen::Vector2d p(0.05 * std::cos(t), 0.032 * std::sin(t));
  const Eigen::Vector2d n_expected = -Eigen::Vector2d(0.032 * std::cos(t), 0.05 * std::sin(t)).normalized();
  EXPECT_LT((e.inner_normal(std::atan2(p.y(), p.x())) - n_expected).norm(), 1e-9);
  EXPECT_LT((e.point(std::atan2(p.y(), p.x())) - p).norm(), 1e-12);
  const ms::Mesh me = ms::make_ring_mesh(e, ms::uniform_rings(6, 8));
  EXPECT_NEAR(mesh_area(me), M_PI * 0.05 * 0.032, 0.02 * M_PI * 0.05 * 0.032);

  const ms::Boundary sq = ms::Boundary::Polygon({{0.05, 0}, {0, 0.05}, {-0.05, 0}, {0, -0.05}});
  EXPECT_NEAR(sq.area(), 0.005, 1e-15);
  EXPECT_NEAR(sq.radius(M_PI / 4), 0.05 / std::sqrt(2.0), 1e-12);
  EXPECT_LT((sq.inner_normal(M_PI / 4) + Eigen::Vector2d(1, 1).normalized()).norm(), 1e-9);
  const ms::Mesh msq = ms::make_ring_mesh(sq, {4, 8, 12});
  EXPECT_NEAR(mesh_area(msq), 0.005, 1e-12);  // vertices at 0/90/180/270 deg: exact
  EXPECT_THROW(ms::Boundary::Polygon({{0.05, 0}, {-0.05, 0.01}, {0, 0.05}}), std::invalid_argument);
  EXPECT_THROW(ms::make_ring_mesh(sq, {}), std::invalid_argument);
  EXPECT_THROW(ms::make_ring_mesh(sq, {8, 4}), std::invalid_argument);
}

TEST(Mesh, MirrorTriangulationIsAchiralWithTheZippersCounts) {
  // The dough bench's rings (145 masses, 72 boundary nodes). The zipper leans one way: no
  // radial line through a boundary node is a mirror axis. The mid-angle rule maps its element
  // set onto itself in every radial line at a multiple of 15 deg (the lines that map each
  // ring onto itself: ring 12's nodes every 30 deg, its edge midpoints at 15 + 30 k) and in
  // none other, with the same nodes, counts and boundary.
  const std::vector<int> rings{12, 24, 36, 72};
  const auto circle = ms::Boundary::Circle(0.04);
  const ms::Mesh z = ms::make_ring_mesh(circle, rings);
  const ms::Mesh s = ms::make_ring_mesh(circle, rings, ms::RingTriangulation::kMirror);
  EXPECT_EQ(s.node_count(), 145);
  EXPECT_EQ(s.element_count(), z.element_count());
  EXPECT_EQ(s.triangles.size(), z.triangles.size());
  EXPECT_EQ(s.node_count() - s.element_count() + static_cast<int>(s.triangles.size()), 1);
  ASSERT_EQ(s.boundary_nodes.size(), 72u);
  for (std::size_t k = 0; k < s.nodes.size(); ++k) EXPECT_EQ(s.nodes[k], z.nodes[k]);
  EXPECT_EQ(s.boundary_nodes, z.boundary_nodes);
  for (const auto& t : s.triangles) EXPECT_GT(cross(s.nodes[t[1]] - s.nodes[t[0]], s.nodes[t[2]] - s.nodes[t[0]]), 0.0);
  EXPECT_NEAR(mesh_area(s), mesh_area(z), 1e-15);
  int zipper_mirror_axes = 0;
  for (int j = 0; j < 72; ++j) {  // the radial lines through the boundary nodes, 5 deg apart
    const double axis = 2 * M_PI * j / 72;
    const int us = ms::mirror_unmatched_elements(s, axis), uz = ms::mirror_unmatched_elements(z, axis);
    if (j % 3 == 0) EXPECT_EQ(us, 0) << "axis " << 5 * j << " deg";
    else EXPECT_GT(us, 0) << "axis " << 5 * j << " deg";
    EXPECT_GT(uz, 0) << "axis " << 5 * j << " deg";
    zipper_mirror_axes += uz == 0;
  }
  EXPECT_EQ(zipper_mirror_axes, 0);
  // Every contact count that divides 72 still lands on nodes, and the whole ring set is
  // symmetric about the x axis for each of them (the contacts at 2 pi i / n map onto contacts).
  for (int n : {12, 18, 24, 36, 72}) EXPECT_EQ(72 % n, 0);
  // A band with ties (rings 36, 36: every quad is one) cut alternately: symmetric about every
  // node's radial line (even count), the zipper about none.
  const ms::Mesh st = ms::make_ring_mesh(circle, {36, 36, 72}, ms::RingTriangulation::kMirror);
  const ms::Mesh zt = ms::make_ring_mesh(circle, {36, 36, 72});
  EXPECT_EQ(st.element_count(), zt.element_count());
  for (int j = 0; j < 36; ++j) {
    EXPECT_EQ(ms::mirror_unmatched_elements(st, 2 * M_PI * j / 36), 0) << "axis " << 10 * j << " deg";
    EXPECT_GT(ms::mirror_unmatched_elements(zt, 2 * M_PI * j / 36), 0) << "axis " << 10 * j << " deg";
  }
  // uniform_rings(3, 24) = 24, 48, 72 (1:2 and 2:3 bands, no ties): symmetric about 0 and 7.5 deg.
  const ms::Mesh su = ms::make_ring_mesh(circle, ms::uniform_rings(3, 24), ms::RingTriangulation::kMirror);
  EXPECT_EQ(ms::mirror_unmatched_elements(su, 0.0), 0);
  EXPECT_EQ(ms::mirror_unmatched_elements(su, M_PI / 24), 0);
  // The check itself: a mesh is no mirror of itself about a line that maps no ring onto itself.
  EXPECT_GT(ms::mirror_unmatched_elements(s, 0.01), s.element_count() / 2);
}

TEST(Mesh, ZipperShearsUnderARadialLoadAndTheMirrorMeshDoesNot) {
  // The handedness as a response: a radial force on one boundary node of a linear elastic
  // disc (k 460 N/m, a 1 N/m table tie), the rest in static equilibrium. The tangential
  // displacement per radial one, C_tr / C_rr in the node's polar frame: the zipper shears
  // every node the same way by ~9 % (clockwise); the mirror mesh not at all on its mirror axes
  // and by < 0.5 % off them, with both signs, summing to zero over the ring.
  auto shear = [](ms::RingTriangulation t, std::vector<double>* out) {
    ms::ElementParams p;
    p.k = 460.0;
    p.c = 0.0;
    ms::NetworkOptions o;
    o.ground_stiffness = 1.0;
    const ms::Network net(ms::make_ring_mesh(ms::Boundary::Circle(0.04), {12, 24, 36, 72}, t), {0.006}, {p}, o);
    for (int j = 0; j < 72; ++j) {
      ms::MaterialPoint mp;
      mp.nodes = {net.mesh().boundary_nodes[j], 0, 0};
      const double a = 2 * M_PI * j / 72;
      Eigen::Matrix2d r;
      r << std::cos(a), -std::sin(a), std::sin(a), std::cos(a);
      const Eigen::Matrix2d c = (r.transpose() * net.point_stiffness(mp) * r).inverse();
      out->push_back(c(1, 0) / c(0, 0));
    }
  };
  std::vector<double> z, m;
  shear(ms::RingTriangulation::kZipper, &z);
  shear(ms::RingTriangulation::kMirror, &m);
  double sum_m = 0;
  for (int j = 0; j < 72; ++j) {
    EXPECT_LT(z[j], -0.085) << "node " << j;
    EXPECT_GT(z[j], -0.100) << "node " << j;
    EXPECT_LT(std::abs(m[j]), j % 3 == 0 ? 1e-9 : 0.005) << "node " << j;
    sum_m += m[j];
  }
  EXPECT_LT(std::abs(sum_m), 1e-9);
}

TEST(Mesh, LocateAndBoundaryPoints) {
  const ms::Mesh m = disc();
  const Eigen::Vector2d q(0.011, -0.007);
  const ms::MaterialPoint mp = m.locate(q);
  EXPECT_LT((ms::reference_position(m, mp) - q).norm(), 1e-14);
  const ms::MaterialPoint b = m.boundary_point(M_PI / 18 * 3.5);  // between nodes 1 and 2 (20 deg pitch)
  EXPECT_NEAR(b.weights[0] + b.weights[1], 1.0, 1e-15);
  EXPECT_EQ(b.nodes[0], m.boundary_nodes[1]);
  EXPECT_NEAR(b.weights[1], 0.75, 1e-12);
}

// Without damping and support, implicit midpoint conserves energy to O(h^2) and linear
// momentum exactly (internal forces come in pairs).
TEST(Network, EnergyAndMomentumConservedWithoutDamping) {
  ms::ElementParams p;
  p.k = 10.0;
  p.c = 0.0;
  ms::NetworkOptions o;
  o.integrator = ms::Integrator::kImplicitMidpoint;
  ms::Network net(disc(), {0.006}, {p}, o);
  const Eigen::VectorXd v0 = random_velocities(net.dof(), 0.05, 1);
  net.set_state(net.positions(), v0);
  const double e0 = net.kinetic_energy() + net.potential_energy();
  const Eigen::Vector2d p0 = net.momentum();
  double max_dev = 0.0, max_pot = 0.0;
  for (int k = 0; k < 2000; ++k) {
    const auto rep = net.step(1e-3);
    ASSERT_TRUE(rep.converged) << "step " << k;
    max_dev = std::max(max_dev, std::abs(net.kinetic_energy() + net.potential_energy() - e0));
    max_pot = std::max(max_pot, net.potential_energy());
  }
  EXPECT_GT(max_pot, 0.1 * e0);  // energy really moved between kinetic and potential
  EXPECT_LT(max_dev, 2e-3 * e0);
  EXPECT_LT((net.momentum() - p0).norm(), 1e-12);

  // Backward Euler on the same system: dissipative, energy decays monotonically.
  o.integrator = ms::Integrator::kBackwardEuler;
  ms::Network be(disc(), {0.006}, {p}, o);
  be.set_state(be.positions(), v0);
  double prev = be.kinetic_energy() + be.potential_energy();
  for (int k = 0; k < 500; ++k) {
    be.step(1e-3);
    const double e = be.kinetic_energy() + be.potential_energy();
    ASSERT_LE(e, prev * (1 + 1e-12)) << "step " << k;
    prev = e;
  }
  EXPECT_LT(prev, 0.9 * e0);
  EXPECT_LT((be.momentum() - p0).norm(), 1e-12);
}

// Dough parameters (ch. III, digest section 2): m = 0.006 kg, k1 = 460 N/m, c1 = 2452 N*s/m,
// c2 = 4904 N*s/m: c/m ~ 4e5 1/s. Explicit Euler is unstable above h ~ m / (2 c) ~ 1 us;
// backward Euler at 1 ms and 10 ms stays bounded and comes to rest, for both element laws.
TEST(Network, ImplicitStableAtDoughStiffness) {
  for (ms::ElementLaw law : {ms::ElementLaw::kVoigt, ms::ElementLaw::kThreeElement}) {
    for (double h : {1e-3, 1e-2}) {
      ms::ElementParams p;
      p.law = law;
      p.k = 460.0;
      p.c = 2452.0;
      p.c2 = 4904.0;
      ms::Network net(ms::make_ring_mesh(ms::Boundary::Circle(0.04), {10, 19, 29}), {0.006}, {p});
      // Two pins remove the rigid-body modes (they would keep moving undamped).
      net.pin(0);
      net.pin(net.mesh().boundary_nodes[0]);
      net.set_state(net.positions(), random_velocities(net.dof(), 0.1, 2));
      const double e0 = net.kinetic_energy() + net.potential_energy();
      double emax = 0.0;
      for (int k = 0; k < 200; ++k) {
        const auto rep = net.step(h);
        ASSERT_TRUE(rep.converged) << "h " << h << " step " << k;
        ASSERT_TRUE(net.positions().allFinite());
        emax = std::max(emax, net.kinetic_energy() + net.potential_energy());
      }
      EXPECT_LE(emax, e0 * (1 + 1e-9));
      // The stiff (damper-dominated) modes are gone; what is left creeps at k/c ~ 0.2 1/s.
      EXPECT_LT(net.velocities().lpNorm<Eigen::Infinity>(), 1e-4 * 0.1) << "h " << h;
    }
  }
  // The contrast: one explicit Euler step of the stiffest relative mode (two equal masses,
  // relative coordinate: mass m/2, damping c) amplifies by |1 - 2 h c / m| = 816 at 1 ms.
  EXPECT_GT(std::abs(1.0 - 2.0 * 1e-3 * 2452.0 / 0.006), 800.0);
}

// Two nodes, one pinned: m x'' + c x' + k x = 0 along the element (underdamped choice),
// against the analytic solution; both integrators converge at their order.
TEST(Network, VoigtElementMatchesAnalyticOscillator) {
  ms::Mesh m;
  m.nodes = {{0, 0}, {0.01, 0}};
  m.elements = {{0, 1}};
  m.boundary_nodes = {0, 1};
  const double mass = 0.006, k = 10.0, c = 0.05, x0 = 1e-3;
  const double wn = std::sqrt(k / mass), zeta = c / (2 * std::sqrt(k * mass)), wd = wn * std::sqrt(1 - zeta * zeta);
  auto exact = [&](double t) {
    return x0 * std::exp(-zeta * wn * t) * (std::cos(wd * t) + zeta * wn / wd * std::sin(wd * t));
  };
  for (auto integ : {ms::Integrator::kBackwardEuler, ms::Integrator::kImplicitMidpoint}) {
    double err[2];
    int idx = 0;
    for (double h : {1e-4, 5e-5}) {
      ms::ElementParams p;
      p.k = k;
      p.c = c;
      ms::NetworkOptions o;
      o.integrator = integ;
      ms::Network net(m, {mass}, {p}, o);
      net.pin(0);
      Eigen::VectorXd x = net.positions();
      x[2] += x0;
      net.set_state(x, Eigen::VectorXd::Zero(4));
      const int steps = static_cast<int>(std::round(0.1 / h));
      for (int s = 0; s < steps; ++s) net.step(h);
      err[idx++] = std::abs(net.positions()[2] - 0.01 - exact(0.1));
    }
    const double order = std::log2(err[0] / err[1]);
    if (integ == ms::Integrator::kBackwardEuler) {
      EXPECT_NEAR(order, 1.0, 0.15);
      EXPECT_LT(err[1], 0.05 * x0);
    } else {
      EXPECT_NEAR(order, 2.0, 0.2);
      EXPECT_LT(err[1], 1e-3 * x0);
    }
  }
}

// Three-element law under a constant pull F: the Voigt part settles at R1 - L1 = F / k1 and
// the series damper creeps at F / c2; released, the element keeps a residual elongation.
TEST(Network, ThreeElementCreepAndResidualDeformation) {
  ms::Mesh m;
  m.nodes = {{0, 0}, {0.01, 0}};
  m.elements = {{0, 1}};
  m.boundary_nodes = {0, 1};
  ms::ElementParams p;
  p.law = ms::ElementLaw::kThreeElement;
  p.k = 10.0;
  p.c = 2.0;
  p.c2 = 20.0;
  ms::Network net(m, {0.006}, {p});
  net.pin(0);
  const double F = 0.05;
  net.external_forces()[2] = F;
  // Voigt time constant (c1 + c2) / k1 = 2.2 s: after 20 s it is settled.
  for (int s = 0; s < 20000; ++s) ASSERT_TRUE(net.step(1e-3).converged);
  EXPECT_NEAR(net.velocities()[2], F / p.c2, 1e-6 * F / p.c2 + 1e-9);
  EXPECT_NEAR(net.potential_energy(), 0.5 * F * F / p.k, 1e-3 * 0.5 * F * F / p.k);
  net.clear_external_forces();
  for (int s = 0; s < 30000; ++s) net.step(1e-3);
  const double elongation = net.positions()[2] - 0.01;
  // Released: the spring unloads through both dampers; the series damper keeps part of the
  // flow. Residual elongation is at least the creep of 20 s minus the recovered F / k1.
  EXPECT_GT(elongation, 20.0 * F / p.c2 - F / p.k - 1e-6);
  EXPECT_LT(std::abs(net.velocities()[2]), 1e-8);
  EXPECT_LT(net.potential_energy(), 1e-8);
}

// Static condensation at a material point against a long backward-Euler run under the
// same small force (linear regime), on a heterogeneous, table-supported disc.
TEST(Network, PointStiffnessMatchesStaticResponse) {
  const ms::Mesh m = disc();
  std::vector<ms::ElementParams> params(m.element_count());
  std::mt19937 g(3);
  std::uniform_real_distribution<double> u(0.7, 1.3);
  for (auto& p : params) {
    p.k = 10.0 * u(g);
    p.c = 5.0 * u(g);
  }
  ms::NetworkOptions o;
  o.ground_stiffness = 2.0;
  o.ground_damping = 0.5;
  ms::Network net(m, {0.006}, params, o);
  const ms::MaterialPoint target = m.locate({0.003, 0.002});
  const Eigen::Matrix2d K = net.point_stiffness(target);
  EXPECT_LT((K - K.transpose()).norm(), 1e-9 * K.norm());
  const Eigen::Vector2d f(1e-3, -2e-3);
  net.add_force(target, f);
  for (int s = 0; s < 4000; ++s) net.step(5e-3);
  const Eigen::Vector2d disp = net.position(target) - ms::reference_position(m, target);
  const Eigen::Vector2d expect = K.inverse() * f;
  EXPECT_LT((disp - expect).norm(), 1e-3 * expect.norm());

  // Unsupported network: no ground springs and no pins.
  ms::Network free(m, {0.006}, params);
  EXPECT_THROW(free.point_stiffness(target), std::runtime_error);
}

TEST(Network, RejectsBadInput) {
  const ms::Mesh m = disc();
  ms::ElementParams bad;
  bad.k = -1;
  EXPECT_THROW(ms::Network(m, {0.006}, {bad}), std::invalid_argument);
  EXPECT_THROW(ms::Network(m, {0.006, 0.006}, {ms::ElementParams{}}), std::invalid_argument);
  EXPECT_THROW(ms::Network(m, {0.0}, {ms::ElementParams{}}), std::invalid_argument);
  ms::ElementParams three;
  three.law = ms::ElementLaw::kThreeElement;  // c2 = 0
  EXPECT_THROW(ms::Network(m, {0.006}, {three}), std::invalid_argument);
  ms::Network net(m, {0.006}, {ms::ElementParams{}});
  EXPECT_THROW(net.step(0.0), std::invalid_argument);
  EXPECT_THROW(net.step(std::nan("")), std::invalid_argument);
  EXPECT_THROW(net.pin(1000), std::out_of_range);
  EXPECT_THROW(net.set_state(Eigen::VectorXd::Zero(3), Eigen::VectorXd::Zero(3)), std::invalid_argument);
}
