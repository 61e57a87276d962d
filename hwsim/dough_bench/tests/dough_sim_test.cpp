// Dough bench physics: the three-element element law against its closed form (creep,
// relaxation at fixed length, residual deformation), energy dissipation, the implicit step at
// large steps, the 145-mass disc and the rigid arm attachment.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <random>

#include "hwsim/dough_bench/dough_sim.hpp"

namespace ms = pliant::mass_spring;
using pliant::hwsim::DoughMaterial;
using pliant::hwsim::DoughSim;
using pliant::hwsim::DoughSimOptions;

namespace {
constexpr double kK1 = 460.0, kC1 = 2452.0, kC2 = 4904.0;

// One three-element element of rest length L between a pinned node 0 and a free node 1.
std::unique_ptr<ms::Network> element(double L = 0.01) {
  ms::Mesh mesh;
  mesh.nodes = {Eigen::Vector2d(0, 0), Eigen::Vector2d(L, 0)};
  mesh.elements = {{0, 1}};
  ms::ElementParams p;
  p.law = ms::ElementLaw::kThreeElement;
  p.k = kK1;
  p.c = kC1;
  p.c2 = kC2;
  ms::NetworkOptions o;
  o.velocity_tolerance = 1e-13;
  auto n = std::make_unique<ms::Network>(mesh, std::vector<double>{0.006}, std::vector<ms::ElementParams>{p}, o);
  n->pin(0);
  return n;
}

// Creep compliance of the three-element model: J(t) = (1 - exp(-k1 t / c1)) / k1 + t / c2.
double creep(double F, double t) { return F * ((1.0 - std::exp(-kK1 * t / kC1)) / kK1 + t / kC2); }
}  // namespace

TEST(DoughElement, CreepFollowsTheClosedForm) {
  auto holder = element();
  auto& n = *holder;
  const double F = 2.0, h = 1e-3;
  n.external_forces()[2] = F;
  double worst = 0.0;
  for (int k = 1; k <= 10000; ++k) {  // 10 s, ~2 Voigt time constants c1/k1 = 5.3 s
    n.step(h);
    const double t = k * h;
    if (t > 0.05) worst = std::max(worst, std::abs((n.node_position(1).x() - 0.01) - creep(F, t)) / creep(F, t));
  }
  EXPECT_LT(worst, 2e-3);  // backward Euler at 1 ms on a 5.3 s time constant
}

TEST(DoughElement, RelaxesAtFixedLengthWithTimeConstantC1PlusC2OverK1) {
  auto holder = element();
  auto& n = *holder;
  n.external_forces()[2] = 2.0;
  for (int k = 0; k < 3000; ++k) n.step(1e-3);
  n.clear_external_forces();
  n.pin(1);  // the length is held from here on
  const double s0 = n.element_tension(0);
  ASSERT_GT(s0, 0.1);
  const double tau = (kC1 + kC2) / kK1;  // 16 s
  for (int k = 1; k <= 20000; ++k) {
    n.step(1e-3);
    if (k % 5000 == 0) {
      const double t = k * 1e-3;
      EXPECT_NEAR(n.element_tension(0), s0 * std::exp(-t / tau), 2e-3 * s0) << "t = " << t;
    }
  }
}

TEST(DoughElement, KeepsTheDashpotsStrainAsResidualDeformation) {
  auto holder = element();
  auto& n = *holder;
  const double F = 2.0, T = 4.0;
  n.external_forces()[2] = F;
  for (int k = 0; k < 4000; ++k) n.step(1e-3);
  n.clear_external_forces();
  for (int k = 0; k < 60000; ++k) n.step(1e-3);  // 60 s: 11 Voigt time constants
  const double residual = n.node_position(1).x() - 0.01;
  EXPECT_NEAR(residual, F * T / kC2, 0.01 * F * T / kC2);
  // The Voigt part is back at its natural length; the series part carries the strain.
  const double voigt = F / kK1 * (1.0 - std::exp(-kK1 * T / kC1)) * std::exp(-kK1 * 60.0 / kC1);
  EXPECT_NEAR(n.element_r1(0) - 0.5 * 0.01, voigt, 0.05 * voigt + 1e-10);
}

TEST(DoughDisc, Has145MassesAnd72BoundaryNodes) {
  DoughSimOptions o;
  const auto net = pliant::hwsim::make_dough_network(o);
  EXPECT_EQ(net.mesh().node_count(), 145);
  EXPECT_EQ(net.mesh().boundary_nodes.size(), 72u);
  for (int n : {12, 18, 24, 36}) {
    o.arms = n;
    EXPECT_TRUE(o.IsValid()) << n;
  }
  o.arms = 10;
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("divide"), std::string::npos) << why;
  DoughSim sim(DoughSimOptions{});
  EXPECT_NEAR(sim.area(), M_PI * 0.04 * 0.04, 0.01 * M_PI * 0.04 * 0.04);  // 72-gon
}

TEST(DoughDisc, MeshTriangulationIsAnOptionTheBenchKeepsTheZipper) {
  // docs/dough.md "Mesh handedness": the bench's mesh leans one way (no mirror axis), the
  // kMirror option has the same masses, elements and boundary and maps onto itself about x.
  namespace ms = pliant::mass_spring;
  DoughSimOptions o;
  EXPECT_EQ(o.triangulation, ms::RingTriangulation::kZipper);
  const auto zipper = pliant::hwsim::make_dough_network(o);
  o.triangulation = ms::RingTriangulation::kMirror;
  const auto mirror = pliant::hwsim::make_dough_network(o);
  EXPECT_EQ(mirror.mesh().node_count(), 145);
  EXPECT_EQ(mirror.mesh().element_count(), zipper.mesh().element_count());
  EXPECT_EQ(mirror.mesh().boundary_nodes, zipper.mesh().boundary_nodes);
  EXPECT_EQ(ms::mirror_unmatched_elements(mirror.mesh(), 0.0), 0);
  EXPECT_EQ(ms::mirror_unmatched_elements(zipper.mesh(), 0.0), 96);  // every band diagonal
  for (int n : {12, 18, 24, 36}) {
    o.arms = n;
    DoughSim sim(o);
    for (int i = 0; i < n; ++i) EXPECT_EQ(sim.contact_node(i), mirror.mesh().boundary_nodes[72 / n * i]);
  }
}

TEST(DoughDisc, PerturbedPlantIsTask2) {
  const auto p = DoughMaterial::Perturbed();
  EXPECT_DOUBLE_EQ(p.node_mass, 0.0075);
  EXPECT_DOUBLE_EQ(p.k1, 575.0);
  EXPECT_DOUBLE_EQ(p.c1, 3065.0);
  EXPECT_DOUBLE_EQ(p.c2, 9000.0);
}

TEST(DoughDisc, EnergyNeverGrowsWithoutInput) {
  DoughSimOptions o;
  auto net = pliant::hwsim::make_dough_network(o);
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0.0, 0.05);
  Eigen::VectorXd v(net.dof());
  for (int i = 0; i < v.size(); ++i) v[i] = g(rng);
  net.set_state(net.positions(), v);
  double e = net.kinetic_energy() + net.potential_energy();
  const double e0 = e;
  for (int k = 0; k < 300; ++k) {
    const auto r = net.step(2e-3);
    ASSERT_TRUE(r.converged);
    const double en = net.kinetic_energy() + net.potential_energy();
    EXPECT_LE(en, e * (1.0 + 1e-9) + 1e-15) << "step " << k;  // dissipation >= 0
    e = en;
  }
  EXPECT_LT(e, 0.5 * e0);
}

namespace {
// Radial tip forces a cos(2 theta_i) on every arm, along the contact's current direction from
// the centre (no net force, no moment: the disc neither drifts nor spins without a table), as
// joint torques.
void squeeze(DoughSim& sim, double a) {
  for (int i = 0; i < sim.arms(); ++i) {
    const double th = sim.contact_angle(i);
    const Eigen::Vector2d f = a * std::cos(2 * th) * sim.contact_position(i).normalized();
    sim.set_torque(i, pliant::planar_arm::jacobian(sim.arm(i), sim.joint_positions(i)).transpose() * f);
  }
}
}  // namespace

TEST(DoughDisc, ImplicitStepIsStableAtLargeSteps) {
  // c/m ~ 4e5 1/s: an explicit step of 10 ms would amplify the stiff modes by ~4e3 per step.
  std::vector<double> x_at_4s;
  for (double h : {0.005, 0.01, 0.02}) {
    DoughSimOptions o;
    o.arms = 36;
    DoughSim sim(o);
    for (int k = 0; k < std::lround(4.0 / h); ++k) {
      squeeze(sim, 0.5);
      sim.step(h);
    }
    EXPECT_TRUE(sim.network().positions().allFinite()) << h;
    EXPECT_LT(sim.network().velocities().lpNorm<Eigen::Infinity>(), 2e-3) << h;  // creep speed
    EXPECT_EQ(sim.counters().newton_failures, 0u) << h;
    EXPECT_EQ(sim.counters().ik_failures, 0u) << h;
    x_at_4s.push_back(sim.contact_position(0).x());
  }
  // The slow creep under the squeeze is step-size independent to first order.
  EXPECT_GT(x_at_4s[0] - 0.04, 1e-3);
  EXPECT_NEAR(x_at_4s[1], x_at_4s[0], 0.05 * (x_at_4s[0] - 0.04));
  EXPECT_NEAR(x_at_4s[2], x_at_4s[0], 0.10 * (x_at_4s[0] - 0.04));
}

TEST(DoughDisc, ArmsStayRigidlyAttachedAndPushAndPull) {
  DoughSimOptions o;
  DoughSim sim(o);
  // Arm 0 (contact at angle 0) pulls outward along +x, arm 6 (at 180 deg) pushes inward.
  auto tip_force_torque = [&](int i, const Eigen::Vector2d& f) {
    return Eigen::Vector2d(pliant::planar_arm::jacobian(sim.arm(i), sim.joint_positions(i)).transpose() * f);
  };
  const Eigen::Vector2d start0 = sim.contact_position(0), start3 = sim.contact_position(3);
  for (int k = 0; k < 200; ++k) {
    squeeze(sim, 1.0);  // pulls at 0 and 180 deg, pushes at 90 and 270 deg
    sim.step(0.01);
    for (int i = 0; i < sim.arms(); ++i)
      ASSERT_LT((pliant::planar_arm::forward(sim.arm(i), sim.joint_positions(i)) - sim.contact_position(i)).norm(), 1e-12);
  }
  EXPECT_GT(sim.contact_position(0).x() - start0.x(), 1e-4);  // pulled out
  EXPECT_LT(sim.contact_position(3).y() - start3.y(), -1e-4);  // pushed in
  // Quasi-static: the tip force is the commanded one (the arm's inertia is not accelerating).
  EXPECT_NEAR(sim.contact_force(0).x(), 1.0, 0.02);
  EXPECT_NEAR(sim.contact_force(3).y(), -1.0, 0.02);
  // Out-of-range commands are clamped and counted, non-finite ones zeroed and counted.
  sim.set_torque(1, Eigen::Vector2d(100.0, std::nan("")));
  EXPECT_EQ(sim.torque(1), Eigen::Vector2d(o.max_torque, 0.0));
  EXPECT_EQ(sim.counters().saturated_commands, 1u);
  EXPECT_EQ(sim.counters().non_finite_commands, 1u);
}

// Set 2's gripper: three unpowered fingers under the closing force squeeze the disc along
// their rails (inward, radially) and the rails hold them across; the distortion measure
// ignores rigid motion.
TEST(DoughGripper, ClosingForceSqueezesAlongTheRailsWhichHoldAcross) {
  DoughSimOptions o;
  o.arms = 3;
  o.gripper.closing_force = 1.78;
  DoughSim sim(o);
  std::vector<Eigen::Vector2d> start;
  for (int i = 0; i < 3; ++i) start.push_back(sim.contact_position(i));
  const auto b0 = sim.boundary();
  // Finger 0 is also pushed across its rail with 0.5 N (its drive's command).
  const Eigen::Vector2d across0(-start[0].normalized().y(), start[0].normalized().x());
  for (int k = 0; k < 100; ++k) {  // 1 s
    sim.set_torque(0, pliant::planar_arm::jacobian(sim.arm(0), sim.joint_positions(0)).transpose() * (0.5 * across0));
    sim.step(0.01);
  }
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector2d radial = start[i].normalized(), across(-radial.y(), radial.x());
    const Eigen::Vector2d d = sim.contact_position(i) - start[i];
    std::printf("[gripper] finger %d: radial %+.3f mm, across %+.4f mm, normal force %.3f N\n", i, radial.dot(d) * 1e3,
                across.dot(d) * 1e3, -radial.dot(sim.contact_force(i)));
    EXPECT_LT(radial.dot(d), -0.9e-3) << "finger " << i << " did not close";  // measured -1.05 to -1.63 mm in 1 s
    // The rail takes the 0.5 N across: 0.5 N / 1000 N/m = 0.5 mm (measured 0.500 mm at 1 s: the
    // dough's share has crept away); the others stay on their rails (0.0001 mm).
    EXPECT_LT(std::abs(across.dot(d)), i == 0 ? 0.55e-3 : 0.01e-3) << "finger " << i << " left its rail";
    if (i == 0) EXPECT_GT(across.dot(d), 0.4e-3);
    // The closing force reaches the dough (quasi-static; measured 1.780 N).
    EXPECT_NEAR(-radial.dot(sim.contact_force(i)), 1.78, 0.02);
  }
  EXPECT_GT(pliant::hwsim::shape_distortion(b0, sim.boundary()), 3.5e-4);  // measured 0.417 mm
  EXPECT_EQ(sim.counters().newton_failures, 0u);
  // shape_distortion: 0 for a rigid motion, 1 mm for a 1 mm radial growth of the circle.
  std::vector<Eigen::Vector2d> moved, grown;
  const double c = std::cos(0.3), s = std::sin(0.3);
  for (const auto& p : b0) {
    moved.emplace_back(c * p.x() - s * p.y() + 0.01, s * p.x() + c * p.y() - 0.02);
    grown.push_back(p * (1.0 + 0.001 / 0.04));
  }
  EXPECT_NEAR(pliant::hwsim::shape_distortion(b0, moved), 0.0, 1e-12);
  EXPECT_NEAR(pliant::hwsim::shape_distortion(b0, grown), 1e-3, 1e-9);
  EXPECT_TRUE(std::isnan(pliant::hwsim::shape_distortion(b0, {})));
}
