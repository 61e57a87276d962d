// RigidGraspModel (rigid_grasp.hpp): the pad translates, the force decides by how much.
#include "estimation/fem_deformation/rigid_grasp.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <iostream>
#include <string>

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

// The change of the static wrench [F; T about the origin] the hand applies with the pad held at
// u against the pad held at rest (the bar under gravity, as on the rig).
Eigen::Matrix<double, 6, 1> held_wrench_change(const Eigen::Vector3d& u, int refine = 1) {
  const BoxObject bar = make_bar(refine);
  std::vector<int> held = bar.fixed_nodes, pad = grasp_pad(bar);
  held.insert(held.end(), pad.begin(), pad.end());
  FemOptions o;
  o.gravity = Eigen::Vector3d(0.0, 0.0, -9.81);
  CorotationalFem fem(bar.mesh, soft(), held, o);
  const auto at = [&](const Eigen::Vector3d& d) {
    for (int i : pad) fem.set_constrained_position(i, bar.mesh.nodes[i] + d);
    EXPECT_TRUE(fem.solve_static(Eigen::VectorXd::Zero(fem.dof_count()), 100, 1e-10).converged);
    const Eigen::VectorXd f = fem.internal_forces(fem.positions()) - fem.gravity_forces();
    Eigen::Matrix<double, 6, 1> w = Eigen::Matrix<double, 6, 1>::Zero();
    for (int i : pad) {
      w.head<3>() += f.segment<3>(3 * i);
      w.tail<3>() += fem.position(i).cross(f.segment<3>(3 * i));
    }
    return w;
  };
  const Eigen::Matrix<double, 6, 1> w0 = at(Eigen::Vector3d::Zero());
  return at(u) - w0;
}

TEST(RigidGrasp, WrenchFitWithForceOnlyWeightIsTheForceStep) {
  RigidGraspOptions rest_tangent = options(true);  // the wrench fit uses the rest tangent
  rest_tangent.tangent_refresh = 0.0;
  RigidGraspModel a(make_bar(1), soft(), rest_tangent), b(make_bar(1), soft(), options(true));
  Eigen::Matrix<double, 6, 6> W = Eigen::Matrix<double, 6, 6>::Zero();
  W.topLeftCorner<3, 3>().setIdentity();
  Eigen::Matrix<double, 6, 1> dW;
  dW << 0.05, 0.0, 0.03, 0.7, -0.4, 0.1;  // the torque must not matter
  for (int k = 0; k < 20; ++k) {
    a.step(Eigen::Vector3d(dW.head<3>()));
    b.step(dW, W);
  }
  EXPECT_LT((a.pad_displacement() - b.pad_displacement()).norm(), 1e-9);
  // A weight that leaves the translation undetermined (torque z alone) is refused, state kept.
  const Eigen::Vector3d u = b.pad_displacement();
  Eigen::Matrix<double, 6, 6> Wz = Eigen::Matrix<double, 6, 6>::Zero();
  Wz(5, 5) = 1.0;
  EXPECT_THROW(b.step(dW, Wz), std::invalid_argument);
  dW(0) = NAN;
  EXPECT_THROW(b.step(dW, W), std::invalid_argument);
  EXPECT_EQ(b.pad_displacement(), u);
}

TEST(RigidGrasp, CovarianceWeightedWrenchFitSeesThroughAForceOffset) {
  // The sensor (0.35 m above the grasp, as on the rig's hand) reads the held, sagged pad's
  // wrench plus a force offset of 10 mN per axis (the F/T offset's random walk over ~10 s);
  // about the sensor the offset makes no torque. Weighted by the inverse of that drift's
  // covariance (plus a white floor), the fit of [F; T] uses the torque about the sensor, which
  // the offset does not reach. It helps only ~20 %: that torque is dominated by the axial
  // force's lever (0.35 m x 44 N/m per m of x against ~0.3 N*m/m of bending moment per m of z),
  // so the x offset, through x, still reaches z (measured: 7.97 mm force alone, 6.24 mm fitted).
  const Eigen::Vector3d u_true(0.0, 0.0, 0.02);
  const Eigen::Matrix<double, 6, 1> w = held_wrench_change(u_true);
  RigidGraspModel m(make_bar(1), soft(), options(true)), f(make_bar(1), soft(), options(true));
  const Eigen::Vector3d s = m.fem().position(m.pad()[0]) + Eigen::Vector3d(0.0, 0.0, 0.35);
  const Eigen::Vector3d offset(0.01, -0.01, 0.01);
  Eigen::Matrix<double, 6, 1> meas = w;
  meas.head<3>() += offset;
  meas.tail<3>() += s.cross(offset);
  // Covariance: drift sigma_F^2 I at the sensor (through [I; [s]x]) + white floors.
  Eigen::Matrix<double, 6, 3> J;
  J.topRows<3>().setIdentity();
  J.bottomRows<3>() << 0, -s.z(), s.y(), s.z(), 0, -s.x(), -s.y(), s.x(), 0;
  Eigen::Matrix<double, 6, 6> C = J * (1e-4 * Eigen::Matrix3d::Identity()) * J.transpose();
  C.diagonal() += (Eigen::Matrix<double, 6, 1>() << 1e-6, 1e-6, 1e-6, 1e-8, 1e-8, 1e-8).finished();
  const Eigen::Matrix<double, 6, 6> W = C.inverse();
  for (int k = 0; k < 200; ++k) {
    m.step(meas, W);
    f.step(Eigen::Vector3d(meas.head<3>()));
  }
  const double e_fit = (m.pad_displacement() - u_true).norm(), e_force = (f.pad_displacement() - u_true).norm();
  std::printf("pad error with a 10 mN offset: force alone %.2f mm, covariance-weighted wrench %.2f mm\n",
              1e3 * e_force, 1e3 * e_fit);
  EXPECT_GT(e_force, 5e-3);
  EXPECT_LT(e_fit, 0.85 * e_force);
}

// A short column (0.03 x 0.06 x 0.24 m, thin along x) clamped at its bottom, its top face
// held by the pad: pushed down, the held pad's sideways (x) stiffness of the straight column
// changes sign (sway buckling under a force-controlled top, pi^2 EI / L^2 ~ 0.6 N at E 7 kPa),
// the case of the block's -20 mm push (docs/blind_fem.md, "Compressive divergence").
BoxObject column() {
  BoxObject c;
  c.name = "column";
  c.size = Eigen::Vector3d(0.03, 0.06, 0.24);
  c.grid = {3, 3, 9};
  c.mesh = make_box_mesh(c.size, c.grid);
  const auto id = [&](int i, int j, int k) { return i + c.grid[0] * (j + c.grid[1] * k); };
  for (int j = 0; j < c.grid[1]; ++j)
    for (int i = 0; i < c.grid[0]; ++i) c.fixed_nodes.push_back(id(i, j, 0));
  c.grasp_nodes = {id(0, 0, 8), id(2, 0, 8), id(0, 2, 8)};  // the whole top face is the pad
  return c;
}

Eigen::Vector3d held_force_change(const BoxObject& obj, const Material& mat, const Eigen::Vector3d& u) {
  std::vector<int> held = obj.fixed_nodes, pad = grasp_pad(obj);
  held.insert(held.end(), pad.begin(), pad.end());
  CorotationalFem fem(obj.mesh, mat, held);
  const auto at = [&](const Eigen::Vector3d& d) {
    for (int i : pad) fem.set_constrained_position(i, obj.mesh.nodes[i] + d);
    EXPECT_TRUE(fem.solve_static(Eigen::VectorXd::Zero(fem.dof_count()), 100, 1e-10).converged);
    const Eigen::VectorXd f = fem.internal_forces(fem.positions());
    Eigen::Vector3d r = Eigen::Vector3d::Zero();
    for (int i : pad) r += f.segment<3>(3 * i);
    return r;
  };
  return at(u) - at(Eigen::Vector3d::Zero());
}

TEST(RigidGrasp, CompressionPastTheSwayPointIsTrackedWithTheCurrentTangent) {
  const BoxObject c = column();
  const Material mat{7000.0, 0.15, 26.0};
  const Eigen::Vector3d u_true(0.0, 0.0, -0.024);  // 10 % strain
  const Eigen::Vector3d F = held_force_change(c, mat, u_true);
  RigidGraspModel m(c, mat, RigidGraspOptions{});
  int refused = 0;
  for (int k = 0; k < 400; ++k) refused += m.step(std::min(1.0, k / 200.0) * F).physical ? 0 : 1;
  const Eigen::Vector3d u = m.pad_displacement();
  std::printf("column pushed %.0f mm (F %.3f N): pad (%.3f, %.3f, %.3f) mm, tangent xx %.2f N/m (rest %.2f), %d refreshes\n",
              1e3 * u_true.z(), F.z(), 1e3 * u.x(), 1e3 * u.y(), 1e3 * u.z(), m.tangent()(0, 0), m.pad_stiffness()(0, 0),
              m.tangent_refreshes());
  EXPECT_LT(m.tangent()(0, 0), 0.0);  // past the sway point: the straight column's sideways stiffness is negative
  EXPECT_LT((u - u_true).norm(), 2e-4);
  EXPECT_EQ(refused, 0);
}

TEST(RigidGrasp, NonPhysicalStateIsRefusedAndTheLastGoodStateHeld) {
  // The rest tangent (the earlier update) is repelled from the straight column past the sway
  // point and slides sideways without bound; each step that leaves a non-physical state
  // (inverted elements, |u| > max_displacement) is refused and the last good state kept.
  const BoxObject c = column();
  const Material mat{7000.0, 0.15, 26.0};
  const Eigen::Vector3d F = held_force_change(c, mat, Eigen::Vector3d(0.0, 0.0, -0.024));
  RigidGraspOptions o;
  o.tangent_refresh = 0.0;
  o.max_displacement = 0.06;  // a quarter of the column's height
  RigidGraspModel m(c, mat, o);
  int refused = 0, inverted = 0, first_refused = -1;
  std::string reason;
  double max_u = 0.0;
  for (int k = 0; k < 400; ++k) {
    const Eigen::VectorXd q_before = m.fem().positions();
    const GraspStepHealth h = m.step(std::min(1.0, k / 200.0) * F);
    max_u = std::max(max_u, m.pad_displacement().norm());
    if (!h.physical) {
      if (first_refused < 0) first_refused = k, reason = h.reason;
      ++refused;
      inverted += h.inverted > 0 ? 1 : 0;
      // Held: the state after a refused step is the one before it.
      EXPECT_EQ((m.fem().positions() - q_before).cwiseAbs().maxCoeff(), 0.0) << k;
    }
    EXPECT_EQ(m.fem().inverted_elements(m.fem().positions()), 0) << k;
  }
  std::printf("rest tangent: first refused at sample %d (%s), %d refused (%d with inverted elements), max |u| %.1f mm\n",
              first_refused, reason.c_str(), refused, inverted, 1e3 * max_u);
  EXPECT_GT(refused, 0);
  EXPECT_LE(max_u, o.max_displacement);
  // A residual the model cannot carry (a force far beyond the column's strength, held) is
  // refused after residual_samples.
  RigidGraspOptions r;
  r.max_step = 1e-4;  // slow: the residual stays large while the pad creeps
  r.residual_samples = 20;
  RigidGraspModel slow(c, mat, r);
  int first = -1;
  for (int k = 0; k < 40 && first < 0; ++k)
    if (!slow.step(Eigen::Vector3d(0.0, 0.0, 5.0)).physical) first = k;
  EXPECT_EQ(first, 19);
}

TEST(CorotationalFem, InvertedElementsAreCounted) {
  const BoxObject c = column();
  CorotationalFem fem(c.mesh, Material{7000.0, 0.15, 26.0}, c.fixed_nodes);
  Eigen::VectorXd q = fem.rest_positions();
  EXPECT_EQ(fem.inverted_elements(q), 0);
  const int top = c.grasp_nodes[0];
  q(3 * top + 2) -= 0.07;  // a top corner pushed through the layer below it (spacing 0.03 m)
  EXPECT_GT(fem.inverted_elements(q), 0);
  EXPECT_THROW(fem.inverted_elements(Eigen::VectorXd::Zero(3)), std::invalid_argument);
}

}  // namespace
}  // namespace pliant::fem


namespace pliant::fem {
namespace {

// Pose 6 of the seed's bar (pushed 15 mm into the clamp, lowered 30 mm): past the held pad's
// sway point (~0.45 N; the push is ~0.5 N here). The "truth" is the finer mesh (make_bar(2),
// softer in bending: linear tets lock less), its force mapped to the estimator's mesh by the
// rest secant correction C = K_est K_fine^-1 (the calibration's pad_force_correction), plus
// 2 mN of sensor noise per axis; the torque is the fine mesh's own, uncorrected. The force alone
// ends in the swayed state (y 16 mm, the chain's poses 4 and 6: 15-40 mm); with the moment
// about the pad as a tie-breaker the estimate stays straight.
struct FineBar {
  Eigen::Matrix3d C;
  Eigen::Matrix<double, 6, 1> wrench;  // [F; T about the origin] of the fine mesh held at u
};

FineBar fine_bar_at(const Eigen::Vector3d& u) {
  RigidGraspModel a(make_bar(1), soft(), options(true)), b(make_bar(2), soft(), options(true));
  return {a.pad_stiffness() * b.pad_stiffness().inverse(), held_wrench_change(u, 2)};
}

Eigen::Vector3d track(const FineBar& truth, double torque_weight, bool use_torque = true) {
  RigidGraspOptions o = options(true);
  o.torque_weight = torque_weight;
  RigidGraspModel m(make_bar(1), soft(), o);
  std::srand(7);
  int refused = 0;
  for (int k = 0; k < 500; ++k) {
    const double s = std::min(1.0, k / 250.0);  // ramp as the arm's step, then hold
    const Eigen::Vector3d F = s * truth.wrench.head<3>() + 2e-3 * Eigen::Vector3d::Random();
    const Eigen::Vector3d T = s * truth.wrench.tail<3>();
    refused += (use_torque ? m.step(truth.C * F, T, F) : m.step(Eigen::Vector3d(truth.C * F))).physical ? 0 : 1;
  }
  EXPECT_EQ(refused, 0);
  return m.pad_displacement();
}

constexpr double kTorqueWeight = 10.0;  // 1/m^2, foam_sensing.xml's (docs/blind_fem.md)

TEST(RigidGrasp, MomentTellsTheStraightAxialPushFromTheSwayedState) {
  const Eigen::Vector3d u_true(-0.015, 0.0, -0.03);
  const FineBar truth = fine_bar_at(u_true);
  const Eigen::Vector3d f = track(truth, 0.0, false), t = track(truth, kTorqueWeight);
  std::printf("pose 6 on the fine mesh: force alone (%.2f, %.2f, %.2f) mm, with the moment (%.2f, %.2f, %.2f) mm\n",
              1e3 * f.x(), 1e3 * f.y(), 1e3 * f.z(), 1e3 * t.x(), 1e3 * t.y(), 1e3 * t.z());
  // torque_weight 0 is the force step, bit for bit.
  RigidGraspModel a(make_bar(1), soft(), options(true)), b(make_bar(1), soft(), options(true));
  for (int k = 0; k < 50; ++k) {
    const Eigen::Vector3d F = k / 50.0 * truth.wrench.head<3>();
    a.step(F);
    b.step(F, Eigen::Vector3d(truth.wrench.tail<3>()), F);
  }
  EXPECT_EQ(a.pad_displacement(), b.pad_displacement());
  EXPECT_GT(std::abs(f.y()), 0.008);  // swayed: measured 16.3 mm
  EXPECT_LT(std::abs(t.y()), 0.0025);  // straight: measured 1.7 mm
  EXPECT_LT((t - u_true).norm(), 0.5 * (f - u_true).norm());  // measured 2.1 against 16.5 mm
}

TEST(RigidGrasp, MomentDoesNotMoveADirectionTheForceDecides) {
  // The estimator's own mesh held at a pull and at a bend (no sway), its measured pad moment off
  // by 20 % (the model's moment is not exact) and by a 2 mN*m offset (the torque channels' drift
  // over ~400 s). The axial pull (44 N/m) is the force's: the moment may not move it. In bending
  // (1.7 N/m against ~0.5 N*m/m of moment) the weight makes the moment a second measurement
  // beside the force, as its noise says it is (docs/blind_fem.md): a wrong moment moves the
  // bend by a bounded part of what it claims (measured 2.7 mm of 30).
  const Eigen::Vector3d pull(0.015, 0.0, 0.0), bend(0.0, 0.0, 0.03);
  for (const Eigen::Vector3d& u_true : {pull, bend}) {
    const Eigen::Matrix<double, 6, 1> w = held_wrench_change(u_true);
    RigidGraspOptions o = options(true);
    o.torque_weight = kTorqueWeight;
    RigidGraspModel m(make_bar(1), soft(), o);
    const Eigen::Vector3d c = m.pad_centroid() + u_true;
    const Eigen::Vector3d F = w.head<3>();
    const Eigen::Vector3d M = Eigen::Vector3d(w.tail<3>()) - c.cross(F);
    const Eigen::Vector3d T = c.cross(F) + M / 1.2 + Eigen::Vector3d(0.002, -0.002, 0.002);
    for (int k = 0; k < 400; ++k) m.step(F, T, F);
    const Eigen::Vector3d e = m.pad_displacement() - u_true;
    std::printf("held at (%.0f, %.0f, %.0f) mm, moment off: pad error (%.3f, %.3f, %.3f) mm, moment residual %.2f mN*m\n",
                1e3 * u_true.x(), 1e3 * u_true.y(), 1e3 * u_true.z(), 1e3 * e.x(), 1e3 * e.y(), 1e3 * e.z(),
                1e3 * m.torque_residual().norm());
    EXPECT_LT(e.norm(), u_true == pull ? 3e-4 : 3.5e-3);  // measured 0.14 / 2.72 mm
  }
}

}  // namespace
}  // namespace pliant::fem

