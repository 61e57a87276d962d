#include "estimation/fem_deformation/corotational_fem.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <cmath>
#include <random>

namespace pliant::fem {
namespace {

Eigen::Matrix3d some_rotation() {
  return (Eigen::AngleAxisd(1.1, Eigen::Vector3d(0.3, -0.5, 0.8).normalized()) *
          Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

TEST(LinearTet, SymmetricWithSixRigidModes) {
  Eigen::Matrix<double, 3, 4> X;
  X << 0, 1, 0.1, 0.2, 0, 0.1, 0.9, 0.3, 0, 0.05, 0.1, 1.2;
  const auto K = linear_tet_stiffness(X, Material{});
  EXPECT_LT((K - K.transpose()).norm(), 1e-9 * K.norm());
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 12, 12>> es(K);
  int zero = 0;
  for (int i = 0; i < 12; ++i) zero += std::abs(es.eigenvalues()(i)) < 1e-9 * es.eigenvalues().maxCoeff();
  EXPECT_EQ(zero, 6);
  EXPECT_GT(es.eigenvalues()(6), 0.0);
}

TEST(ExtractRotation, PolarRotationFromColdStart) {
  const Eigen::Matrix3d Q = some_rotation();
  Eigen::Matrix3d S;
  S << 1.2, 0.1, 0.0, 0.1, 0.9, 0.05, 0.0, 0.05, 1.1;  // symmetric positive definite
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  const Eigen::Matrix3d R = extract_rotation(Q * S, q, 50);
  EXPECT_LT((R - Q).norm(), 1e-9);
}

TEST(Corotational, ElementForcesInvariantUnderRigidRotation) {
  const TetMesh mesh = make_box_mesh({0.2, 0.1, 0.1}, {4, 3, 3});
  CorotationalFem fem(mesh, Material{}, {});
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.004);
  Eigen::VectorXd x = fem.rest_positions();
  for (int i = 0; i < x.size(); ++i) x(i) += noise(rng);
  const Eigen::VectorXd f = fem.internal_forces(x);
  ASSERT_GT(f.norm(), 1.0);
  const Eigen::Matrix3d Q = some_rotation();
  const Eigen::Vector3d t(0.3, -1.0, 2.0);
  Eigen::VectorXd xr(x.size()), rigid(x.size());
  for (int i = 0; i < mesh.node_count(); ++i) {
    xr.segment<3>(3 * i) = Q * x.segment<3>(3 * i) + t;
    rigid.segment<3>(3 * i) = Q * fem.rest_positions().segment<3>(3 * i) + t;
  }
  const Eigen::VectorXd fr = fem.internal_forces(xr);
  for (int i = 0; i < mesh.node_count(); ++i)
    EXPECT_LT((fr.segment<3>(3 * i) - Q * f.segment<3>(3 * i)).norm(), 1e-6 * f.norm()) << "node " << i;
  // A rigid motion of the rest shape is stress-free (a linear, unrotated model is not: its
  // forces would be of the order of the deformation's here). 1e-6: the polar iteration stops
  // at 1e-7 rad.
  EXPECT_LT(fem.internal_forces(rigid).norm(), 1e-6 * f.norm());
  EXPECT_LT(fem.elastic_energy(rigid), 1e-10 * fem.elastic_energy(x));
}

TEST(Corotational, PatchTestLinearFieldIsExact) {
  const TetMesh mesh = make_box_mesh({0.3, 0.2, 0.25}, {5, 4, 4});
  std::vector<int> boundary;
  const Eigen::Vector3d lo = mesh.min_corner(), hi = mesh.max_corner();
  for (int i = 0; i < mesh.node_count(); ++i) {
    const Eigen::Vector3d& p = mesh.nodes[i];
    if (((p - lo).cwiseAbs().minCoeff() < 1e-12) || ((p - hi).cwiseAbs().minCoeff() < 1e-12)) boundary.push_back(i);
  }
  ASSERT_EQ(static_cast<int>(boundary.size()), mesh.node_count() - 3 * 2 * 2);
  CorotationalFem fem(mesh, Material{}, boundary);
  Eigen::Matrix3d G;  // symmetric: no rotation, so the co-rotational model is exactly linear
  G << 0.01, 0.002, -0.001, 0.002, -0.004, 0.003, -0.001, 0.003, 0.006;
  for (int i : boundary) fem.set_constrained_position(i, mesh.nodes[i] + G * mesh.nodes[i]);
  const StaticStats s = fem.solve_static(Eigen::VectorXd::Zero(fem.dof_count()));
  EXPECT_TRUE(s.converged);
  EXPECT_LE(s.iterations, 6);  // measured 5 (the warped tangent is not the exact one)
  for (int i = 0; i < mesh.node_count(); ++i)
    EXPECT_LT((fem.position(i) - (mesh.nodes[i] + G * mesh.nodes[i])).norm(), 1e-10) << "node " << i;  // ~1e-11 measured
}

// Tip load on a cantilever against Euler-Bernoulli + Timoshenko shear: delta = F L^3/(3EI) +
// F L/(kappa G A). Linear tets lock in bending: the coarse (seed-size) mesh is stiffer.
double cantilever_ratio(int refine, double force) {
  const BoxObject bar = make_bar(refine);
  Material m;
  m.youngs_modulus = 9000.0;
  m.poisson_ratio = 0.15;
  CorotationalFem fem(bar.mesh, m, bar.fixed_nodes);
  const std::vector<int> tip = bar.mesh.nodes_on_plane(0, 0.5, 1e-9);
  Eigen::VectorXd f = Eigen::VectorXd::Zero(fem.dof_count());
  for (int i : tip) f(3 * i + 2) = -force / tip.size();
  const StaticStats s = fem.solve_static(f, 20, 1e-7);
  EXPECT_TRUE(s.converged);
  double w = 0.0;
  for (int i : tip) w += fem.position(i).z() - bar.mesh.nodes[i].z();
  w /= tip.size();
  const double L = 0.5, b = 0.06, h = 0.06, I = b * h * h * h / 12.0, A = b * h;
  const double G = m.youngs_modulus / (2 * (1 + m.poisson_ratio));
  const double theory = force * L * L * L / (3 * m.youngs_modulus * I) + force * L / (5.0 / 6.0 * G * A);
  return -w / theory;
}

TEST(Corotational, CantileverTipDeflectionVsBeamTheory) {
  // Small load: 2 mN gives ~4 mm (0.8 % of L) on the 9 kPa bar.
  const double coarse = cantilever_ratio(1, 0.002);
  const double fine = cantilever_ratio(2, 0.002);
  RecordProperty("ratio_refine1", std::to_string(coarse));
  RecordProperty("ratio_refine2", std::to_string(fine));
  std::printf("cantilever deflection / beam theory: refine 1 %.4f, refine 2 %.4f\n", coarse, fine);
  EXPECT_GT(coarse, 0.30);
  EXPECT_LT(coarse, 0.70);
  EXPECT_GT(fine, 0.60);
  EXPECT_LT(fine, 1.0);
  EXPECT_GT(fine, coarse);  // converges from below (locking)
}

TEST(Corotational, ImplicitStepEnergyDecaysWithDamping) {
  const BoxObject bar = make_bar(1);
  CorotationalFem fem(bar.mesh, Material{}, bar.fixed_nodes);
  // Pre-load statically with a tip force, release, and let it ring down.
  Eigen::VectorXd f = spread_force(fem.node_count(), bar.grasp_nodes, Eigen::Vector3d::Constant(1.0 / 3.0),
                                   Eigen::Vector3d(0.0, 0.0, -0.05));
  ASSERT_TRUE(fem.solve_static(f).converged);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(fem.dof_count());
  double energy = fem.elastic_energy(fem.positions());
  const double e0 = energy;
  ASSERT_GT(e0, 0.0);
  for (int k = 0; k < 150; ++k) {
    fem.step(zero);
    const double e = fem.kinetic_energy() + fem.elastic_energy(fem.positions());
    EXPECT_LE(e, energy * (1.0 + 1e-9)) << "step " << k;
    energy = e;
  }
  EXPECT_LT(energy, 0.1 * e0);  // 3 s at alpha = 1: strongly damped
}

TEST(Corotational, StepsSettleOnTheStaticSolutionAndReuseTheFactorisation) {
  const BoxObject bar = make_bar(1);
  const Material hard{18500.0, 0.15, 45.0};  // seed Table 2 HR 45
  CorotationalFem dyn(bar.mesh, hard, bar.fixed_nodes);
  CorotationalFem stat(bar.mesh, hard, bar.fixed_nodes);
  const Eigen::VectorXd f = spread_force(dyn.node_count(), bar.grasp_nodes, Eigen::Vector3d::Constant(1.0 / 3.0),
                                         Eigen::Vector3d(0.01, 0.0, -0.02));
  ASSERT_TRUE(stat.solve_static(f).converged);
  int refactor = 0;
  for (int k = 0; k < 500; ++k) refactor += dyn.step(f).refactorised;
  const double rel = (dyn.positions() - stat.positions()).norm() / (stat.positions() - stat.rest_positions()).norm();
  std::printf("after 10 s of steps: %.2e relative to the static solution\n", rel);
  EXPECT_LT(rel, 1e-5);  // measured 1.2e-6
  EXPECT_GE(refactor, 1);
  EXPECT_LE(refactor, 8);  // measured 5 in 600 steps: the drift rule, not every step
}

TEST(Corotational, ReusedFactorisationMatchesRefactorisingEveryStep) {
  const BoxObject bar = make_bar(1);
  FemOptions always, pcg;
  always.refactor_angle = 0.0;
  pcg.exact_solve = true;
  CorotationalFem reuse(bar.mesh, Material{}, bar.fixed_nodes);
  CorotationalFem exact(bar.mesh, Material{}, bar.fixed_nodes, pcg);
  CorotationalFem fresh(bar.mesh, Material{}, bar.fixed_nodes, always);
  double worst_modified = 0.0, worst_exact = 0.0;
  for (int k = 0; k < 40; ++k) {
    const double s = std::sin(0.2 * k);
    const Eigen::VectorXd f = spread_force(reuse.node_count(), bar.grasp_nodes, Eigen::Vector3d::Constant(1.0 / 3.0),
                                           Eigen::Vector3d(0.0, 0.02 * s, -0.03));
    reuse.step(f);
    exact.step(f);
    fresh.step(f);
    const double scale = (fresh.positions() - fresh.rest_positions()).norm();
    worst_modified = std::max(worst_modified, (reuse.positions() - fresh.positions()).norm() / scale);
    worst_exact = std::max(worst_exact, (exact.positions() - fresh.positions()).norm() / scale);
  }
  std::printf("reused factorisation vs refactorising: modified Newton %.2e, exact PCG %.2e (relative)\n",
              worst_modified, worst_exact);
  EXPECT_GT(fresh.factorisations(), 30);
  EXPECT_LT(reuse.factorisations(), fresh.factorisations() / 4);
  EXPECT_LT(exact.factorisations(), fresh.factorisations());
  EXPECT_LT(worst_exact, 1e-5);     // PCG to 1e-6 per step
  EXPECT_LT(worst_modified, 0.05);  // a stale Newton matrix changes the transient, not the equilibrium
}

TEST(Corotational, BadInputLeavesTheStateAlone) {
  const BoxObject bar = make_bar(1);
  CorotationalFem fem(bar.mesh, Material{}, bar.fixed_nodes);
  Eigen::VectorXd f = Eigen::VectorXd::Zero(fem.dof_count());
  fem.step(f);
  const Eigen::VectorXd q = fem.positions();
  f(5) = std::nan("");
  EXPECT_THROW(fem.step(f), std::invalid_argument);
  EXPECT_THROW(fem.step(Eigen::VectorXd::Zero(3)), std::invalid_argument);
  EXPECT_EQ(fem.positions(), q);
  EXPECT_THROW(fem.set_constrained_position(bar.grasp_nodes[0], Eigen::Vector3d::Zero()), std::invalid_argument);
  Material bad;
  bad.poisson_ratio = 0.5;
  EXPECT_THROW(CorotationalFem(bar.mesh, bad, {}), std::invalid_argument);
  EXPECT_THROW(CorotationalFem(bar.mesh, Material{}, {100000}), std::invalid_argument);
}

TEST(Corotational, GravityAndConsistentMass) {
  const BoxObject block = make_block(1);
  FemOptions o;
  o.gravity = {0.0, 0.0, -9.81};
  Material m;
  m.density = 45.0;
  CorotationalFem fem(block.mesh, m, block.fixed_nodes, o);
  const double mass = 45.0 * 0.06 * 0.4 * 0.4;  // 0.432 kg (seed repo)
  EXPECT_NEAR(fem.gravity_forces().sum(), -9.81 * mass, 1e-9);
  Eigen::VectorXd ones = Eigen::VectorXd::Zero(fem.dof_count());
  for (int i = 0; i < fem.node_count(); ++i) ones(3 * i) = 1.0;
  EXPECT_NEAR(ones.dot(fem.mass_matrix() * ones), mass, 1e-12);
}

TEST(ForceSpreading, BarycentricWeights) {
  const Eigen::Vector3d a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  EXPECT_LT((barycentric_weights(a, b, c, (a + b + c) / 3.0) - Eigen::Vector3d::Constant(1.0 / 3.0)).norm(), 1e-15);
  EXPECT_LT((barycentric_weights(a, b, c, Eigen::Vector3d(0.25, 0.5, 0.3)) - Eigen::Vector3d(0.25, 0.25, 0.5)).norm(),
            1e-15);
  const Eigen::VectorXd f = spread_force(5, {4, 1, 2}, Eigen::Vector3d(0.5, 0.25, 0.25), Eigen::Vector3d(0, 0, -2));
  EXPECT_DOUBLE_EQ(f(14), -1.0);
  EXPECT_DOUBLE_EQ(f(5), -0.5);
  EXPECT_DOUBLE_EQ(f.sum(), -2.0);
  EXPECT_THROW(barycentric_weights(a, b, 2 * b, a), std::invalid_argument);
}

TEST(SpreadWrench, NodalForcesCarryTheForceAndTheTorque) {
  const int n = 5;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(3 * n);
  x.segment<3>(3) = Eigen::Vector3d(0.4, 0.03, 0.06);
  x.segment<3>(6) = Eigen::Vector3d(0.43, 0.03, 0.06);
  x.segment<3>(9) = Eigen::Vector3d(0.4, 0.06, 0.06);
  x.segment<3>(12) = Eigen::Vector3d(0.43, 0.06, 0.06);
  const std::vector<int> nodes = {1, 2, 3, 4};
  const Eigen::Vector3d F(0.1, -0.2, 0.3), T(0.01, -0.02, 0.005);
  const Eigen::VectorXd f = spread_wrench(n, nodes, x, F, T);
  Eigen::Vector3d sf = Eigen::Vector3d::Zero(), st = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) {
    sf += f.segment<3>(3 * i);
    st += x.segment<3>(3 * i).cross(f.segment<3>(3 * i));
  }
  EXPECT_LT((sf - F).norm(), 1e-12);
  EXPECT_LT((st - T).norm(), 1e-12);
  EXPECT_EQ(f.segment<3>(0).norm(), 0.0);  // nothing on other nodes
  // Only a force through the centroid: equal shares (the seed's spreading).
  const Eigen::Vector3d c(0.415, 0.045, 0.06);
  const Eigen::VectorXd g = spread_wrench(n, nodes, x, F, c.cross(F));
  for (int i : nodes) EXPECT_LT((g.segment<3>(3 * i) - F / 4).norm(), 1e-12);
  x.segment<3>(9) = Eigen::Vector3d(0.46, 0.03, 0.06);
  EXPECT_THROW(spread_wrench(n, {1, 2, 3}, x, F, T), std::invalid_argument);  // collinear
  EXPECT_THROW(spread_wrench(n, {1, 2}, x, F, T), std::invalid_argument);
}

}  // namespace
}  // namespace pliant::fem
