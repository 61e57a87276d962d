// RigidGraspModel (rigid_grasp.hpp): the pad translates, the force decides by how much.
#include "estimation/fem_deformation/rigid_grasp.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <iostream>

#include "models/fem/tet_mesh.hpp"

namespace pliant::fem {
namespace {

Material soft() { return Material{6889.0, 0.15, 26.0}; }

RigidGraspOptions options(bool gravity) {
  RigidGraspOptions o;
  if (gravity) o.fem.gravity = Eigen::Vector3d(0.0, 0.0, -9.81);
  return o;
}

TEST(RigidGrasp, ConstantForceSettlesOnTheStaticPadDisplacement) {
  RigidGraspModel m(make_bar(1), soft(), options(false));
  EXPECT_LT(m.rest_force().norm(), 1e-9);
  const Eigen::Vector3d dF(0.3, 0.0, 0.004);
  for (int k = 0; k < 100; ++k) m.step(dF);
  // The model's force matches the measured one; u is the pad's static displacement for it.
  EXPECT_LT((m.model_force_change() - dF).norm(), 2e-4) << m.model_force_change().transpose();
  const Eigen::Vector3d u = m.pad_displacement();
  EXPECT_NEAR(u.x(), dF.x() / m.pad_stiffness()(0, 0), 0.15 * std::abs(u.x()));
  // Independently: the static solve with the pad held at u carries dF.
  const BoxObject bar = make_bar(1);
  std::vector<int> held = bar.fixed_nodes, pad = grasp_pad(bar);
  held.insert(held.end(), pad.begin(), pad.end());
  CorotationalFem check(bar.mesh, soft(), held);
  for (int i : pad) check.set_constrained_position(i, bar.mesh.nodes[i] + u);
  ASSERT_TRUE(check.solve_static(Eigen::VectorXd::Zero(check.dof_count()), 100, 1e-10).converged);
  const Eigen::VectorXd f = check.internal_forces(check.positions());
  Eigen::Vector3d r = Eigen::Vector3d::Zero();
  for (int i : pad) r += f.segment<3>(3 * i);
  EXPECT_LT((r - dF).norm(), 2e-4) << r.transpose();
  // The grasp nodes (on the pad) translate with it.
  const auto& g = make_bar(1).grasp_nodes;
  EXPECT_LT((m.fem().position(g[0]) - make_bar(1).mesh.nodes[g[0]] - u).norm(), 1e-12);
}

TEST(RigidGrasp, HeldPadIsStifferInBendingThanTheFreeGrasp) {
  // Guided end 12 EI / L^3 against the free cantilever's 3 EI / L^3 (beam theory: 4x).
  RigidGraspModel m(make_bar(1), soft(), options(false));
  const BoxObject bar = make_bar(1);
  CorotationalFem free(bar.mesh, soft(), bar.fixed_nodes);
  const double fz = 0.002;
  free.solve_static(spread_force(free.node_count(), bar.grasp_nodes, Eigen::Vector3d::Constant(1.0 / 3.0),
                                 Eigen::Vector3d(0, 0, fz)));
  Eigen::Vector3d c = Eigen::Vector3d::Zero(), c0 = Eigen::Vector3d::Zero();
  for (int i : bar.grasp_nodes) c += free.position(i) / 3.0, c0 += bar.mesh.nodes[i] / 3.0;
  const double k_free = fz / (c - c0).z(), k_held = m.pad_stiffness()(2, 2);
  std::printf("bar soft, z stiffness: free grasp %.3f N/m, held pad %.3f N/m (x %.1f N/m)\n", k_free, k_held,
              m.pad_stiffness()(0, 0));
  EXPECT_GT(k_held / k_free, 2.3);  // 2.67 on this mesh (shear, the pad on the top face)
  EXPECT_LT(k_held / k_free, 5.0);
}

TEST(RigidGrasp, GravityRestIsTheSaggedObjectAndStaysPut) {
  RigidGraspModel m(make_bar(1), soft(), options(true));
  // The pad carries part of the bar's weight (0.47 N in all; the clamp takes the rest).
  const double weight = 26.0 * 0.5 * 0.06 * 0.06 * 9.81;
  EXPECT_GT(m.rest_force().z(), 0.3 * weight);
  EXPECT_LT(m.rest_force().z(), 0.8 * weight);
  std::printf("rest force (%.4f, %.4f, %.4f) N of weight %.4f N\n", m.rest_force().x(), m.rest_force().y(),
              m.rest_force().z(), weight);
  const Eigen::VectorXd q0 = m.fem().positions();
  for (int k = 0; k < 100; ++k) m.step(Eigen::Vector3d::Zero());
  EXPECT_LT(m.pad_displacement().norm(), 1e-6);
  EXPECT_LT((m.fem().positions() - q0).cwiseAbs().maxCoeff(), 1e-6);
  // The sag: mid-span below the design, a few mm.
  EXPECT_LT((q0 - m.fem().rest_positions()).minCoeff(), -1e-3);
}

TEST(RigidGrasp, AxialPushBelowTheSwayBucklingForceIsTracked) {
  // A force along the axis into the clamp: the held pad's sway mode buckles near 0.45 N on this
  // mesh (-0.5 N runs away, as the free grasp does beyond ~0.1 N: no force-driven model can
  // tell a compressed bar's state there; docs/blind_fem.md); below it the pad is tracked.
  RigidGraspModel m(make_bar(1), soft(), options(true));
  const Eigen::Vector3d dF(-0.25, 0.0, 0.0);
  for (int k = 0; k < 200; ++k) m.step(dF);
  const Eigen::Vector3d u = m.pad_displacement();
  std::printf("push %.2f N: pad (%.2f, %.2f, %.2f) mm, model force change (%.4f, %.4f, %.4f) N\n", dF.x(), 1e3 * u.x(),
              1e3 * u.y(), 1e3 * u.z(), m.model_force_change().x(), m.model_force_change().y(), m.model_force_change().z());
  // (-7.5, 1.2, 18.2) mm: the sag, an imperfection, is amplified by the compression (the truth,
  // held by the arm, does not sway: the estimate's z is off where the push nears buckling).
  EXPECT_LT(u.norm(), 0.03);
  EXPECT_LT(u.x(), -0.004);
  EXPECT_LT((m.model_force_change() - dF).norm(), 2e-4);
}

TEST(RigidGrasp, BadInput) {
  RigidGraspModel m(make_bar(1), soft(), options(false));
  EXPECT_THROW(m.step(Eigen::Vector3d(NAN, 0, 0)), std::invalid_argument);
  EXPECT_EQ(m.pad_displacement().norm(), 0.0);
  RigidGraspOptions o;
  o.gain = 0.0;
  EXPECT_THROW(RigidGraspModel(make_bar(1), soft(), o), std::invalid_argument);
}

}  // namespace
}  // namespace pliant::fem
