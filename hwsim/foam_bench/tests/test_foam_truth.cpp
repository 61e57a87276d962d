#include <gtest/gtest.h>


#include "hwsim/foam_bench/foam_press.hpp"
#include "hwsim/foam_bench/foam_truth.hpp"

using namespace pliant::hwsim;

namespace {
FoamTruthOptions bar_options(double E, double g, int refine = 2) {
  FoamTruthOptions o;
  o.object = "bar";
  o.refine = refine;
  o.material.youngs_modulus = E;
  o.material.prony_g = g;
  return o;
}
Eigen::Isometry3d lift(double dz) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(0, 0, dz);
  return T;
}
}  // namespace

TEST(FoamTruth, FineMeshAndSelections) {
  FoamTruth t(bar_options(9000, 0.0));
  const auto coarse = pliant::fem::make_bar(1);
  EXPECT_GE(t.object().mesh.tet_count(), 4 * coarse.mesh.tet_count());
  EXPECT_GE(t.patch_nodes().size(), 3u);
  EXPECT_NEAR(t.total_mass(), 26.0 * 0.5 * 0.06 * 0.06, 1e-9);
  // Settled under gravity with the rig holding the patch: the rig carries part of the weight.
  EXPECT_GT(t.patch_wrench()(2), 0.05 * t.total_mass() * 9.81);
  EXPECT_LT(t.patch_wrench()(2), 0.9 * t.total_mass() * 9.81);
  EXPECT_EQ(t.hand_wrench().norm(), 0.0);
}

TEST(FoamTruth, SmallLiftStiffnessNearBeamTheoryAndScalesWithE) {
  // Quasi-static lift of the grasp patch by 5 mm: the rigid grasp also holds the rotation, so
  // the force is about the guided-cantilever stiffness 12EI/a^3 of a 0.409 m bar (shear and
  // the patch's size make it differ by tens of %), and linear in E for small strain.
  double k[2];
  const double E[2] = {9000.0, 18000.0};
  for (int i = 0; i < 2; ++i) {
    FoamTruthOptions o = bar_options(E[i], 0.0, 1);
    o.gravity.setZero();
    o.newton_iterations = 4;
    FoamTruth t(o);
    t.close_hand();
    for (int s = 1; s <= 10; ++s) {
      t.set_grasp_motion(lift(0.0005 * s));
      t.step(0.5);
    }
    k[i] = t.hand_wrench()(2) / 0.005;
  }
  const double EI = 9000.0 * std::pow(0.06, 4) / 12.0;
  const double beam = 12.0 * EI / std::pow(0.409, 3);
  // Measured: refine 1 (the estimator's resolution) 1.09 x beam, refine 2 (the truth's) 0.77 x:
  // linear tets with two layers across the section lock in bending.
  EXPECT_GT(k[0], 0.9 * beam) << "beam " << beam;
  EXPECT_LT(k[0], 1.3 * beam) << "beam " << beam;
  EXPECT_NEAR(k[1] / k[0], 2.0, 0.02);
}

TEST(FoamTruth, ViscousBranchGivesHysteresisAndRelaxation) {
  FoamTruthOptions o = bar_options(9000, 0.25, 1);
  o.gravity.setZero();
  FoamTruth t(o);
  t.close_hand();
  // Triangle lift 0 -> 20 mm -> 0 over 2 s; loop work integral F dz > 0 (dissipation).
  double work = 0.0, z = 0.0;
  const double dt = 0.01;
  for (int s = 0; s < 200; ++s) {
    const double zn = s < 100 ? 0.0002 * (s + 1) : 0.02 - 0.0002 * (s - 99);
    t.set_grasp_motion(lift(zn));
    t.step(dt);
    work += t.hand_wrench()(2) * (zn - z);
    z = zn;
  }
  std::printf("loop work %.3g J\n", work);
  EXPECT_GT(work, 2e-5);
  // Ramp a 10 mm lift over 0.2 s, hold: the force relaxes towards the long-term (E) value.
  FoamTruth h(o);
  h.close_hand();
  for (int s = 1; s <= 20; ++s) {
    h.set_grasp_motion(lift(0.0005 * s));
    h.step(0.01);
  }
  const double f0 = h.hand_wrench()(2);
  for (int s = 0; s < 300; ++s) h.step(0.01);
  const double f1 = h.hand_wrench()(2);
  std::printf("relaxation %.4f -> %.4f N\n", f0, f1);
  EXPECT_GT(f0, 1.05 * f1);
  EXPECT_LT(f0, 1.4 * f1);  // 1 + g plus the bar's own inertia and air damping during the ramp
}

// The fine bar's cost per step is a benchmark's business (its wall time swings with the load:
// a 60 ms bound here failed at load 37); what a test can pin is the work: ten 10 ms steps of a
// slow lift converge on the factorization of the first (1 for the 10 steps measured; 2 allows
// one refresh) to a residual far below the sensor's resolution (9e-8 N measured).
TEST(FoamTruth, TenStepsOnTheFineBarReuseTheirFactorization) {
  FoamTruth t(bar_options(9000, 0.25));
  t.close_hand();
  const auto before = t.counters();
  for (int s = 0; s < 10; ++s) {
    t.set_grasp_motion(lift(0.0005 * s));
    t.step(0.01);
  }
  const auto& c = t.counters();
  std::printf("fine bar: %d nodes, %d tets, %.2f factorizations per step, residual %.3g N\n",
              t.object().mesh.node_count(), t.object().mesh.tet_count(),
              static_cast<double>(c.factorizations - before.factorizations) / 10.0, c.last_residual);
  EXPECT_EQ(c.solver_failures, 0u);
  EXPECT_EQ(c.steps - before.steps, 10u);
  EXPECT_LE(c.factorizations - before.factorizations, 2u);
  EXPECT_LT(c.last_residual, 1e-6);
}

TEST(FoamPress, SeedProtocolOnACubeGivesALoopAboveTheLongTermModulus) {
  // The press on a coarse cube (refine 1: 5^3 nodes), 20 mm/s: the seed's 36 / 4 / 44 mm travel.
  // Small strain: the initial slope of the nominal stress is E times the viscous share the rate
  // leaves (between 1 and 1 + g) and the bonded platens' stiffening; on release the force lies
  // below the loading curve at the same travel (the loop of the seed's Fig. 5).
  pliant::hwsim::PressOptions o;
  o.material = pliant::hwsim::table_foam("soft", 1, 0.0);
  o.refine = 1;
  o.speed = 0.02;
  o.force_noise = 0.0;
  const auto c = pliant::hwsim::run_press(o);
  ASSERT_GT(c.size(), 50u);
  const double a = o.edge, E = o.material.youngs_modulus;
  // First compression: the sample nearest 2 mm.
  const auto at = [&](double d, bool loading) {
    double best = 1e9, f = 0;
    bool past_top = false;
    for (const auto& s : c) {
      if (s.displacement > 0.0359) past_top = true;
      if (past_top && s.displacement < 0.0041) break;  // end of the release
      if (loading == past_top) continue;
      if (std::abs(s.displacement - d) < best) best = std::abs(s.displacement - d), f = s.force;
    }
    return f;
  };
  const double slope = at(0.002, true) / (a * a) / (0.002 / a);
  std::printf("cube press: E %.0f Pa, initial slope %.0f Pa, F(20 mm) load %.2f N / release %.2f N, peak %.2f N\n", E, slope,
              at(0.02, true), at(0.02, false), at(0.036, true));
  EXPECT_GT(slope, 1.0 * E);
  EXPECT_LT(slope, 1.25 * 1.25 * E);
  EXPECT_LT(at(0.02, false), 0.97 * at(0.02, true));
  EXPECT_NEAR(c.back().displacement, 0.044, 1e-9);
}
