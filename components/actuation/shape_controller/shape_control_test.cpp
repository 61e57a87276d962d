// Shape controller: Lyapunov P_s, the robust term (bounded, continuous), J_S against finite
// differences, computed torque on the arm model, and the closed loop on the dough bench.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <cmath>
#include <cstdio>
#include <random>

#include "actuation/shape_controller/shape_control.hpp"
#include "hwsim/dough_bench/dough_closed_loop.hpp"

namespace sc = pliant::shape_controller;
namespace pa = pliant::planar_arm;
namespace cp = pliant::contact_planner;

TEST(ShapeController, LyapunovSolutionSatisfiesEq324) {
  const Eigen::Matrix4d p = sc::lyapunov_ps(500, 50, {1.0, 1e-4});
  Eigen::Matrix4d a = Eigen::Matrix4d::Zero();
  a.topRightCorner<2, 2>().setIdentity();
  a.bottomLeftCorner<2, 2>() = -500 * Eigen::Matrix2d::Identity();
  a.bottomRightCorner<2, 2>() = -50 * Eigen::Matrix2d::Identity();
  Eigen::Matrix4d q = Eigen::Matrix4d::Zero();
  q.diagonal() << 1, 1, 1e-4, 1e-4;
  EXPECT_LT((a.transpose() * p + p * a + q).norm(), 1e-12);
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d>(p).eigenvalues().minCoeff(), 0.0);
  // Scalar closed form for Q = diag(1, q_v): p12 = 1 / (2 kp).
  EXPECT_NEAR(p(0, 2), 1.0 / 1000.0, 1e-15);
}

TEST(ShapeController, RobustTermIsBoundedByRhoAndContinuous) {
  sc::RobustOptions o;
  std::mt19937 rng(1);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int k = 0; k < 2000; ++k) {
    const double scale = std::pow(10.0, -9 + 9.0 * k / 2000);
    const Eigen::Vector2d w(scale * g(rng), scale * g(rng));
    const double rho = sc::rho_bound(o, std::abs(g(rng)) * 0.01);
    const Eigen::Vector2d dv = sc::robust_term(w, rho, o.lambda);
    EXPECT_LT(dv.norm(), rho);
    EXPECT_LE(dv.dot(w), 0.0);  // against w = B^T P_s e~
  }
  // Continuity through w = 0 (a discontinuous sign term would jump by 2 rho): Lipschitz with
  // constant rho^2 / lambda.
  const double rho = sc::rho_bound(o, 0.0);
  const Eigen::Vector2d tiny(1e-15, -2e-15);
  EXPECT_LT((sc::robust_term(tiny, rho, o.lambda) - sc::robust_term(-tiny, rho, o.lambda)).norm(),
            2.0 * rho * rho / o.lambda * tiny.norm() + 1e-18);
  EXPECT_EQ(sc::robust_term(Eigen::Vector2d::Zero(), rho, o.lambda), Eigen::Vector2d::Zero());
  // Far from zero it saturates at rho.
  EXPECT_NEAR(sc::robust_term({1.0, 0.0}, rho, o.lambda).norm(), rho, 1e-4 * rho);  // rho - lambda / rho
  o.delta2 = 1.0;
  EXPECT_THROW(sc::rho_bound(o, 0.0), std::invalid_argument);
}

TEST(ShapeController, ShapeJacobianMatchesFiniteDifferences) {
  pa::TwoLinkParams arm;
  arm = pa::ring_mounted(arm, 0.7, 0.04, 0.14, +1);
  for (const auto& curve : {cp::TargetCurve::Ellipse(0.05, 0.032), cp::TargetCurve::Diamond(0.05)}) {
    const Eigen::Vector2d q(-0.6, 1.4), qd(0.3, -0.5);
    const double sigma = 0.11, sd = 0.07, h = 1e-7;
    auto err = [&](double t) { return Eigen::Vector2d(pa::forward(arm, q + t * qd) - curve.point(sigma + t * sd)); };
    const Eigen::Vector2d fd = (err(h) - err(-h)) / (2 * h);
    const Eigen::Vector3d rd(qd[0], qd[1], sd);
    EXPECT_LT((sc::shape_jacobian(arm, curve, q, sigma) * rd - fd).norm(), 1e-7) << curve.description();
  }
}

TEST(ShapeController, ComputedTorqueGivesTheDesiredTipAccelerationOnTheModel) {
  pa::TwoLinkParams arm;
  arm = pa::ring_mounted(arm, 0.3, 0.04, 0.14, +1);
  sc::ControllerOptions o;
  o.node_mass = 0.0;
  sc::ContactController c(arm, o);
  const Eigen::Vector2d q(-0.7, 1.5), qd(0.2, -0.1);
  const Eigen::Vector2d pd = pa::forward(arm, q) + Eigen::Vector2d(0.001, -0.002);
  const auto out = c.compute(q, qd, pd, 0.01);
  ASSERT_FALSE(out.saturated);
  // On the exact model with no environment force, p'' = -Kd e' - Kp e (eq. 3.12).
  const Eigen::Vector2d qdd = pa::forward_dynamics(arm, q, qd, out.tau);
  const Eigen::Vector2d pdd = pa::jacobian(arm, q) * qdd + pa::jacobian_dot_qdot(arm, q, qd);
  EXPECT_LT((pdd - (-50.0 * out.edot - 500.0 * out.e)).norm(), 1e-9);
}

// Ch. IV null space: a steady force along the curve at the tip (what the dough's unmodelled
// drag is to a contact) leaves e^ to the range-space loop but slides the contact and sigma^
// together: without the anchor the slide goes on at a steady rate (only the null-space damping
// resists), with it the slide settles at a bounded offset. The arm alone (its specification,
// no dough: node_mass 0), controlled at 1 kHz.
TEST(ShapeController, AnchorBoundsTheNullSpaceSlideUnderASteadyTangentialForce) {
  const pa::TwoLinkParams arm = pa::ring_mounted(pa::TwoLinkParams{}, 0.5, 0.04, 0.14, +1);
  const auto curve = cp::TargetCurve::Ellipse(0.05, 0.032);
  auto slide = [&](double anchor, double T) {
    sc::ControllerOptions o;
    o.node_mass = 0.0;
    o.anchor = anchor;
    o.g_observer = 0.0;  // the force stays unmodelled here (the G^ observer would cancel it)
    sc::ContactController c(arm, o);
    Eigen::Vector2d q;
    const double sigma0 = cp::foot_point(curve, pa::forward(arm, Eigen::Vector2d(-0.6, 1.4))).sigma;
    EXPECT_TRUE(pa::inverse(arm, curve.point(sigma0), +1, &q));
    Eigen::Vector2d qd = Eigen::Vector2d::Zero();
    c.start_estimation(&curve, sigma0);
    const Eigen::Vector2d f = 0.3 * curve.d1(sigma0).normalized();  // N, along the curve
    const double h = 1e-3;
    double worst_e = 0.0;
    for (int k = 0; k < std::lround(T / h); ++k) {
      const auto out = c.compute_estimated(q, qd, h);
      worst_e = std::max(worst_e, out.e.norm());
      const Eigen::Vector2d qdd = pa::forward_dynamics(arm, q, qd, out.tau + pa::jacobian(arm, q).transpose() * f);
      qd += h * qdd;
      q += h * qd;
    }
    double d = c.sigma_hat() - sigma0;
    d -= std::round(d);
    return std::make_pair(std::abs(d), worst_e);
  };
  const auto free1 = slide(0.0, 1.0), free2 = slide(0.0, 2.0);
  const auto held1 = slide(2000.0, 1.0), held2 = slide(2000.0, 2.0);
  std::printf("slide of sigma^: no anchor %.5f (1 s) %.5f (2 s); anchor 2000: %.5f %.5f; worst |e^| %.3f / %.3f mm\n",
              free1.first, free2.first, held1.first, held2.first, free2.second * 1e3, held2.second * 1e3);
  // Measured: no anchor 0.033 (1 s), 0.074 (2 s); anchor 2000: 0.0070, 0.0070; |e^| < 1.03 mm.
  EXPECT_GT(free2.first, 1.8 * free1.first);  // still sliding at a steady rate
  EXPECT_LT(held2.first, 1.05 * held1.first); // settled
  EXPECT_LT(held2.first, 0.2 * free2.first);
  EXPECT_LT(held2.second, 1.5e-3);            // the range-space loop holds e^ either way
  EXPECT_LT(free2.second, 1.5e-3);
}

// The G^ observer on the arm model: a steady force taken by the environment at the tip is
// recovered as the external joint torque through the first-order lag 1 / K_O, and the held
// error it leaves without G^ (the PD spring against it) goes to zero; in free motion (no
// force) r stays near zero through a transient, which pins the momentum model (M_a, dT/dq).
// Physics at 10 kHz, control at 100 Hz (sample and hold), as on the bench.
TEST(ShapeController, MomentumObserverRecoversATipForceAndRemovesTheOffset) {
  const pa::TwoLinkParams arm = pa::ring_mounted(pa::TwoLinkParams{}, 0.5, 0.04, 0.14, +1);
  const Eigen::Vector2d q0(-0.6, 1.4);
  const Eigen::Vector2d pd = pa::forward(arm, q0);
  auto run = [&](double k_o, const Eigen::Vector2d& f, const Eigen::Vector2d& start_offset, double T, double* worst_r) {
    sc::ControllerOptions o;
    o.g_observer = k_o;
    o.node_mass = 0.0;
    sc::ContactController c(arm, o);
    Eigen::Vector2d q;
    EXPECT_TRUE(pa::inverse(arm, pd + start_offset, +1, &q));
    Eigen::Vector2d qd = Eigen::Vector2d::Zero();
    sc::ControlOutput out;
    if (worst_r) *worst_r = 0.0;
    for (int k = 0; k < std::lround(T / 0.01); ++k) {
      out = c.compute(q, qd, pd, 0.01);
      if (worst_r) *worst_r = std::max(*worst_r, out.g_hat.norm());
      for (int s = 0; s < 100; ++s) {
        qd += 1e-4 * pa::forward_dynamics(arm, q, qd, out.tau, f);
        q += 1e-4 * qd;
      }
    }
    return out;
  };
  const Eigen::Vector2d f(0.5, -0.3);  // N, taken by the environment
  const auto without = run(0.0, f, Eigen::Vector2d::Zero(), 10.0, nullptr);
  const auto with = run(0.5, f, Eigen::Vector2d::Zero(), 10.0, nullptr);
  const auto early = run(0.5, f, Eigen::Vector2d::Zero(), 2.0, nullptr);
  const Eigen::Vector2d ext = -pa::jacobian(arm, q0).transpose() * f;  // the external joint torque
  double worst_free = 0.0;
  run(0.5, Eigen::Vector2d::Zero(), Eigen::Vector2d(0.004, -0.003), 2.0, &worst_free);
  std::printf("tip force 0.58 N: error %.4f mm without G^, %.5f mm with (10 s); r %.4f of J^T F at 2 s, %.5f at 10 s; "
              "free transient |r| <= %.2e N m\n",
              without.e.norm() * 1e3, with.e.norm() * 1e3, early.g_hat.dot(ext) / ext.squaredNorm(),
              with.g_hat.dot(ext) / ext.squaredNorm(), worst_free);
  // Measured: 6.84 mm without, 0.044 mm with; r at 2 s 0.636 (1 - e^-1), at 10 s 0.994 (1 - e^-5).
  EXPECT_GT(without.e.norm(), 0.5e-3);
  EXPECT_LT(with.e.norm(), 0.02 * without.e.norm());
  EXPECT_NEAR(early.g_hat.dot(ext) / ext.squaredNorm(), 1.0 - std::exp(-1.0), 0.03);
  EXPECT_NEAR(with.g_hat.dot(ext) / ext.squaredNorm(), 1.0, 0.02);
  EXPECT_LT(worst_free, 0.01 * ext.norm());
  sc::ControllerOptions bad;
  bad.g_observer = -1.0;
  EXPECT_FALSE(bad.IsValid());
}

namespace {
// n controllers on the dough bench at 100 Hz for T s (hwsim::run_closed_loop: sample-and-hold
// torques, the planner's foot points on the ellipse), identical arms (no mass scatter).
pliant::hwsim::ClosedLoopRun closed_loop(int n, double T, bool robust, pliant::hwsim::DoughMaterial material) {
  pliant::hwsim::ClosedLoopOptions o;
  o.contacts = n;
  o.duration = T;
  o.target = "ellipse";
  o.material = material;
  o.mass_scatter = 0.0;
  o.controller.robust.enabled = robust;
  return pliant::hwsim::run_closed_loop(o);
}
}  // namespace

TEST(ShapeController, TwelveContactsConvergeOnTheDoughBench) {
  const auto r = closed_loop(12, 20.0, false, pliant::hwsim::DoughMaterial::Nominal());
  const auto rr = closed_loop(12, 20.0, true, pliant::hwsim::DoughMaterial::Nominal());
  std::printf("12 contacts, 20 s: rms %.4f mm (robust %.4f mm), peak force %.2f N (robust %.2f N)\n", r.rms_end_mm, rr.rms_end_mm,
              r.peak_force_N_max, rr.peak_force_N_max);
  // Measured with the G^ observer (0.5 1/s) 1.128 mm (PD) and 0.027 mm (with Delta v) at 20 s
  // on the bench's mesh (docs/dough.md, "The mesh").
  EXPECT_LT(r.rms_end_mm, 1.3);
  EXPECT_GT(r.rms_end_mm, 0.9);  // G^ lags the viscous dough by 2 s: still converging at 20 s
  EXPECT_LT(rr.rms_end_mm, 0.1);
  EXPECT_LT(rr.peak_force_N_max, 6.0);
}
