// Passivity observer / controller bookkeeping on hand-computed sequences, the PI law, the
// reference, and (closed loop, no DDS) the chapter's three tasks on the mass-spring object.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "actuation/finger_control/finger_pi.hpp"
#include "actuation/finger_control/passivity.hpp"

namespace fcl = pliant::finger_control;

// dt = 0.01 s. Hand computation (J):
//  k=1 f=1 vd=0.1 v=0.05: T1 = 0.001, P2 = 0.0005                       E = 0.0005
//  k=2 f=2 vd=0.1 v=0.2:  T1 = 0.003, P2 = 0.0045                       E = -0.0015
//  k=3 f=1 vd=-0.1 v=-0.1: T2 = 0.001, P1 = 0.001                       E = -0.0015
TEST(PassivityObserver, BookkeepingWithoutController) {
  fcl::PassivityObserver po;
  po.update(1.0, 0.1, 0.05, 0.01, false, 0.0, 10.0);
  EXPECT_NEAR(po.energy(), 0.0005, 1e-15);
  auto s = po.update(2.0, 0.1, 0.2, 0.01, false, 0.0, 10.0);
  EXPECT_NEAR(po.energy(), -0.0015, 1e-15);
  EXPECT_EQ(s.force_plant, 2.0);
  EXPECT_EQ(s.alpha_plant, 0.0);
  po.update(1.0, -0.1, -0.1, 0.01, false, 0.0, 10.0);
  EXPECT_NEAR(po.energy_t1(), 0.003, 1e-15);
  EXPECT_NEAR(po.energy_t2(), 0.001, 1e-15);
  EXPECT_NEAR(po.energy_p1(), 0.001, 1e-15);
  EXPECT_NEAR(po.energy_p2(), 0.0045, 1e-15);
  EXPECT_NEAR(po.energy(), -0.0015, 1e-15);
  EXPECT_EQ(po.plant_activations() + po.trajectory_activations(), 0);
}

// Same sequence with the PC: at k=2, E = -0.0015 and P2 = 0.0045 > T1 = 0.003 (case 2):
// alpha_p = 0.0015 / (0.01 * 0.2^2) = 3.75 N s/m, f^P = 2 - 3.75 * 0.2 = 1.25 N, the PC
// dissipates (2 - 1.25) * 0.2 * 0.01 = 0.0015 J: E = 0. At k=3 the raw sums give
// 0.003 - 0.001 + 0.001 - 0.0045 + 0.0015 = 0: no action.
TEST(PassivityObserver, PlantSideControllerHandComputed) {
  fcl::PassivityObserver po;
  po.update(1.0, 0.1, 0.05, 0.01, true, 0.0, 10.0);
  const auto s = po.update(2.0, 0.1, 0.2, 0.01, true, 0.0, 10.0);
  EXPECT_NEAR(s.alpha_plant, 3.75, 1e-12);
  EXPECT_NEAR(s.force_plant, 1.25, 1e-12);
  EXPECT_NEAR(s.pc_force_plant, -0.75, 1e-12);
  EXPECT_EQ(s.alpha_trajectory, 0.0);
  EXPECT_EQ(s.force_trajectory, 2.0);
  EXPECT_NEAR(po.dissipated_plant(), 0.0015, 1e-15);
  EXPECT_NEAR(po.energy(), 0.0, 1e-15);
  const auto s3 = po.update(1.0, -0.1, -0.1, 0.01, true, 0.0, 10.0);
  EXPECT_NEAR(po.energy(), 0.0, 1e-15);
  EXPECT_EQ(s3.alpha_plant, 0.0);
  EXPECT_EQ(s3.alpha_trajectory, 0.0);
  EXPECT_EQ(po.plant_activations(), 1);
}

// Case 3: f = 1, v_d = -0.1, v = 0: T2 = 0.001 > P1 = 0, E = -0.001: alpha_t =
// 0.001 / (0.01 * 0.01) = 10, f^t = 10 * -0.1 = -1 N, f^T = 0; the finger force is unchanged.
TEST(PassivityObserver, TrajectorySideControllerHandComputed) {
  fcl::PassivityObserver po;
  const auto s = po.update(1.0, -0.1, 0.0, 0.01, true, 0.0, 10.0);
  EXPECT_NEAR(s.alpha_trajectory, 10.0, 1e-12);
  EXPECT_NEAR(s.pc_force_trajectory, -1.0, 1e-12);
  EXPECT_NEAR(s.force_trajectory, 0.0, 1e-12);
  EXPECT_EQ(s.force_plant, 1.0);
  EXPECT_EQ(s.alpha_plant, 0.0);
  EXPECT_NEAR(po.dissipated_trajectory(), 0.001, 1e-15);
  EXPECT_NEAR(po.energy(), 0.0, 1e-15);
}

// Push-only clamp: f = 0.5, v_d = -1, v = 1: T2 = 0.005, P2 = 0.005, E = -0.01. Case 2:
// alpha_p = 0.01 / 0.01 = 1, f - alpha_p v = -0.5 clamps to 0: the plant side dissipates
// only 0.5 * 1 * 0.01 = 0.005 J. The rest (case 3 holds: T2 > P1 = 0) goes to the
// trajectory side: alpha_t = 0.005 / (0.01 * 1) = 0.5, f^t = -0.5. E = 0.
TEST(PassivityObserver, ClampedPlantSideHandsTheRestToTheTrajectorySide) {
  fcl::PassivityObserver po;
  const auto s = po.update(0.5, -1.0, 1.0, 0.01, true, 0.0, 10.0);
  EXPECT_EQ(s.force_plant, 0.0);
  EXPECT_NEAR(po.dissipated_plant(), 0.005, 1e-15);
  EXPECT_NEAR(s.alpha_trajectory, 0.5, 1e-12);
  EXPECT_NEAR(s.pc_force_trajectory, -0.5, 1e-12);
  EXPECT_NEAR(po.energy(), 0.0, 1e-15);
  // Without a way out (v_d = 0: case 3 impossible) E stays negative and says so.
  fcl::PassivityObserver q;
  q.update(0.5, 0.0, 1.0, 0.01, false, 0.0, 10.0);  // E = -0.005, PC off
  q.update(0.1, 0.0, 1.0, 0.01, true, 0.0, 10.0);   // needs 0.006 J, can give 0.001
  EXPECT_NEAR(q.energy(), -0.005, 1e-15);
  // Contact moving outwards (v < 0) with E < 0: the plant side never pushes harder.
  fcl::PassivityObserver r;
  r.update(1.0, 0.0, 0.5, 0.01, false, 0.0, 10.0);  // E = -0.005, P2 = 0.005 > T1 = 0
  const auto sr = r.update(1.0, 0.0, -0.1, 0.01, true, 0.0, 10.0);  // P1 = 0.001: E = -0.004
  EXPECT_EQ(sr.force_plant, 1.0);
  EXPECT_EQ(sr.alpha_plant, 0.0);
  EXPECT_NEAR(r.energy(), -0.004, 1e-15);
  EXPECT_THROW(q.update(std::nan(""), 0, 0, 0.01, true, 0, 1), std::invalid_argument);
  EXPECT_THROW(q.update(1, 0, 0, 0.0, true, 0, 1), std::invalid_argument);
}

// The chapter's form (no reserve) keeps E >= 0 when its cumulative case test points at the
// port that did not lose the energy of this step. dt = 0.01 s, E = 0 before each last step.
// (a) v < 0: k=1 f=1 vd=0 v=-0.5: P1 = 0.005, E = 0.005; k=2 f=1 vd=0 v=0.5: P2 = 0.005, E = 0;
//     k=3 f=1 vd=-0.2 v=-0.1: T2 = 0.002, P1 = 0.006, E = -0.001. Case 2 holds (P2 > T1) but
//     the contact moves outwards (a push-only plant side cannot dissipate), case 3 fails
//     (T2 = 0.002 < P1): the loss left through the trajectory port, which takes it back:
//     alpha_t = 0.001 / (0.01 * 0.04) = 2.5 N s/m, f^t = -0.5 N, f^T = 0.5 N, E = 0.
// (b) the push-only clamp: after the same k=1, k=2, k=3 f=1 vd=-0.1 v=1: T2 = 0.001,
//     P2 = 0.015, E = -0.011; case 2: the plant side lowers the push to 0 and dissipates
//     f v dt = 0.01 J, E = -0.001; case 3 fails (T2 = 0.001 < P1 = 0.005): the trajectory
//     port's loss of this step (0.001 J) goes back there: alpha_t = 10, f^t = -1, f^T = 0.
TEST(PassivityObserver, ChapterFormStaysPassiveWhenTheCaseTestPointsAtTheOtherPort) {
  for (const bool clamp : {false, true}) {
    SCOPED_TRACE(clamp ? "push-only clamp" : "contact moving outwards");
    fcl::PassivityObserver po;  // reserve 0: the chapter's form
    po.update(1.0, 0.0, -0.5, 0.01, true, 0.0, 10.0);
    po.update(1.0, 0.0, 0.5, 0.01, true, 0.0, 10.0);
    EXPECT_EQ(po.energy(), 0.0);
    const auto s = clamp ? po.update(1.0, -0.1, 1.0, 0.01, true, 0.0, 10.0) : po.update(1.0, -0.2, -0.1, 0.01, true, 0.0, 10.0);
    EXPECT_GE(po.energy(), 0.0);
    EXPECT_NEAR(po.energy(), 0.0, 1e-15);
    EXPECT_EQ(s.force_plant, clamp ? 0.0 : 1.0);
    EXPECT_NEAR(po.dissipated_plant(), clamp ? 0.01 : 0.0, 1e-15);
    EXPECT_NEAR(s.alpha_trajectory, clamp ? 10.0 : 2.5, 1e-9);
    EXPECT_NEAR(s.force_trajectory, clamp ? 0.0 : 0.5, 1e-12);
    EXPECT_NEAR(po.dissipated_trajectory(), 0.001, 1e-15);
    EXPECT_EQ(po.trajectory_activations(), 1);
  }
}

// E >= 0 at every sample over a long random sequence of forces and velocities (zeros, both
// signs, draining and filling stretches, the push-only clamp, the PC on from the start), with the chapter's form: the plant
// side only ever lowers the push, the books match the forces.
TEST(PassivityObserver, ChapterFormNeverNegativeOverARandomSequence) {
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> n(0.0, 1.0);
  auto sometimes_zero = [&](double x, double p) { return u(rng) < p ? 0.0 : x; };
  for (const double reserve : {0.0, 1e-6}) {
    fcl::PassivityObserver po;
    po.set_energy_reserve(reserve);
    long negative = 0, raised = 0;
    double min_e = 0.0;
    for (int k = 0; k < 200000; ++k) {
      const double f = sometimes_zero(0.2 * u(rng), 0.2);
      // Stretches in which the port flows drain E (the plant moves in, the reference away)
      // alternate with stretches in which they fill it.
      const double drift = (k / 1000) % 2 ? 0.5 : -0.2;
      const double vd = sometimes_zero(1e-3 * (n(rng) - drift), 0.2), v = sometimes_zero(1e-3 * (n(rng) + drift), 0.1);
      const double e0 = po.energy(), d0 = po.dissipated_plant() + po.dissipated_trajectory();
      const auto s = po.update(f, vd, v, 0.005, true, 0.0, 0.15);
      const double fc = std::min(f, 0.15);
      if (po.energy() < 0.0) ++negative;
      min_e = std::min(min_e, po.energy());
      if (s.force_plant > fc || s.force_plant < 0.0) ++raised;
      // E moves by this step's port flows and the PC's dissipation, nothing else.
      const double flows = 0.005 * fc * (vd - v), d = po.dissipated_plant() + po.dissipated_trajectory() - d0;
      ASSERT_NEAR(po.energy() - e0, flows + d, 1e-15) << "step " << k;
      // The plant-side books match the commanded force: (f - f^P) v dt dissipated.
      ASSERT_NEAR(s.pc_force_plant, s.force_plant - fc, 1e-15);
    }
    EXPECT_EQ(negative, 0) << "reserve " << reserve << ": min E " << min_e << " J";
    EXPECT_EQ(raised, 0);
    EXPECT_GT(po.plant_activations(), 1000);
    EXPECT_GT(po.trajectory_activations(), 1000);
  }
}

TEST(LineReference, MinimumJerkProfile) {
  fcl::LineReference r;
  r.start = {0, 0};
  r.goal = {0.005, 0.005};
  r.t0 = 1.0;
  r.duration = 8.0;
  Eigen::Vector2d p, v;
  r.evaluate(0.0, &p, &v);
  EXPECT_EQ(p.norm(), 0.0);
  EXPECT_EQ(v.norm(), 0.0);
  r.evaluate(5.0, &p, &v);
  EXPECT_NEAR(p.x(), 0.0025, 1e-15);
  EXPECT_NEAR(v.x(), 0.005 * 30.0 / 16.0 / 8.0, 1e-15);  // peak speed 15/8 * L / T
  r.evaluate(20.0, &p, &v);
  EXPECT_NEAR(p.y(), 0.005, 1e-15);
  EXPECT_EQ(v.norm(), 0.0);
}

// e = (1, 1) mm, normals along x and -x: e* = +1 mm and -1 mm. dt = 0.01: finger 0 gets
// 1000 * 1e-3 + 1000 * 1e-5 = 1.01 N; finger 1 is clamped at 0 and its integral frozen.
TEST(FingerPi, ProjectedPiWithClampAndConditionalAntiWindup) {
  fcl::FingerPiOptions o;
  o.passivity_controller = false;
  o.anti_windup = fcl::AntiWindup::kConditional;
  fcl::FingerPiController c(2, o);
  const std::vector<Eigen::Vector2d> n = {{1, 0}, {-1, 0}};
  const auto& out = c.step({0, 0}, {1e-3, 1e-3}, {0, 0}, n, {0.0, 0.0}, 0.01);
  EXPECT_NEAR(out.projected_error[0], 1e-3, 1e-18);
  EXPECT_NEAR(out.forces[0], 1.01, 1e-12);
  EXPECT_EQ(out.forces[1], 0.0);
  EXPECT_EQ(c.integrals()[1], 0.0);
  for (int k = 0; k < 100; ++k) c.step({0, 0}, {1e-3, 1e-3}, {0, 0}, n, {0.0, 0.0}, 0.01);
  EXPECT_NEAR(c.integrals()[0], 101 * 1e-5, 1e-15);
  EXPECT_EQ(c.integrals()[1], 0.0);
  // Max force clamp: a 20 mm error asks for > 10 N.
  const auto& big = c.step({0, 0}, {0.02, 0}, {0, 0}, n, {0.0, 0.0}, 0.01);
  EXPECT_EQ(big.forces[0], 10.0);
  EXPECT_THROW(c.step({0, 0}, {0, 0}, {0, 0}, {{1, 0}}, {0.0}, 0.01), std::invalid_argument);
  EXPECT_THROW(fcl::FingerPiController(0, o), std::invalid_argument);
}

// The chapter's law (5.12) as written, the default: the finger the error points away from
// integrates on (winds down) while its push is clamped at 0, bounded by max_force / K_I.
TEST(FingerPi, ChapterLawIntegratesThroughTheClampWithinABound) {
  fcl::FingerPiOptions o;
  o.passivity_controller = false;
  EXPECT_EQ(o.anti_windup, fcl::AntiWindup::kNone);  // documented default
  o.max_force = 1.0;
  fcl::FingerPiController c(2, o);
  const std::vector<Eigen::Vector2d> n = {{1, 0}, {-1, 0}};
  for (int k = 0; k < 200; ++k) c.step({0, 0}, {1e-4, 0}, {0, 0}, n, {0.0, 0.0}, 0.01);
  EXPECT_NEAR(c.integrals()[0], 200 * 1e-6, 1e-15);
  EXPECT_NEAR(c.integrals()[1], -200 * 1e-6, 1e-15);  // wound down, pushing 0
  // The error turns: finger 1 stays off until its integral has come back (with conditional
  // integration it would push 0.101 N at once), finger 0 pushes on its integral.
  // Hand-computed: f1 = 1000 * 1e-4 + 1000 * (-2e-4 + 1e-6) < 0, f0 = -0.1 + 0.199.
  const auto& turned = c.step({0, 0}, {-1e-4, 0}, {0, 0}, n, {0.0, 0.0}, 0.01);
  EXPECT_EQ(turned.forces[1], 0.0);
  EXPECT_NEAR(turned.forces[0], 1000 * -1e-4 + 1000 * (2e-4 - 1e-6), 1e-12);
  // Bounded: a long one-sided error stops winding at -max_force / K_I.
  for (int k = 0; k < 10000; ++k) c.step({0, 0}, {0.02, 0}, {0, 0}, n, {0.0, 0.0}, 0.01);
  EXPECT_DOUBLE_EQ(c.integrals()[1], -o.max_force / o.ki);
  EXPECT_DOUBLE_EQ(c.integrals()[0], o.max_force / o.ki);
  EXPECT_EQ(c.step({0, 0}, {0.02, 0}, {0, 0}, n, {0.0, 0.0}, 0.01).forces[0], o.max_force);
}
