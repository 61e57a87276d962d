#include "estimation/material_fit/material_fit.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <random>

#include "estimation/fem_deformation/corotational_fem.hpp"

namespace pliant::material_fit {
namespace {

// A short clamped bar (0.12 x 0.06 x 0.06 m, clamped at x = 0, grasp triangle on the top face
// near the free end) at grid refinement r: small enough that a 4x finer truth solves quickly.
fem::BoxObject short_bar(int r) {
  fem::BoxObject o;
  o.name = "short_bar";
  o.size = {0.12, 0.06, 0.06};
  o.grid = {4 * r + 1, 2 * r + 1, 2 * r + 1};
  o.mesh = fem::make_box_mesh(o.size, o.grid);
  o.fixed_nodes = o.mesh.nodes_on_plane(0, 0.0);
  o.grasp_nodes = {o.mesh.nearest_node({0.09, 0.03, 0.06}), o.mesh.nearest_node({0.12, 0.03, 0.06}),
                   o.mesh.nearest_node({0.09, 0.06, 0.06})};
  return o;
}

// Synthetic "truth": the short bar on a 2x finer grid (8x the tets), rigid grasp patch, force noise.
std::vector<ProbeSample> truth_probes(double E, double nu, const std::vector<Eigen::Vector3d>& d, double noise,
                                      unsigned seed) {
  ProbeModel truth(short_bar(2));
  std::mt19937 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  std::vector<ProbeSample> out;
  for (const auto& dk : d) out.push_back({dk, truth.force(dk, E, nu) + noise * Eigen::Vector3d(n01(rng), n01(rng), n01(rng))});
  return out;
}

TEST(MaterialFit, FitsTheEffectiveEOfTheCoarseModelFromAFinerMesh) {
  // The truth is 8x finer, so the estimator's coarse linear tets are stiffer than it (locking,
  // and the rigid grasp patch): the fitted E is the modulus that makes the coarse model
  // reproduce the forces, below the truth's by the discretisation bias (measured -19.7 % with the hand pad, -21.5 % with the triangle patch; the
  // same sign as the cantilever test's 0.60 / 0.85 ratio; docs/blind_fem.md). The bias is not
  // the same in every direction (bending locks more than stretching), so one E leaves a model
  // error: a held-out probe is predicted within 15 % (measured 10.4 %; 0.002 N noise is 1 %).
  const double E_true = 9000.0;
  const std::vector<Eigen::Vector3d> d = {{0.003, 0, 0}, {-0.003, 0, 0}, {0.0, 0.0, -0.003}, {0.0, 0.002, 0.0}};
  const auto probes = truth_probes(E_true, 0.15, d, 0.002, 3);
  ProbeModel model(short_bar(1));
  const FitResult fit = fit_material(model, probes);
  const double err = fit.youngs_modulus / E_true - 1.0;
  std::printf("%s (truth E %.0f Pa: %+.1f %%)\n", fit.report.c_str(), E_true, 100 * err);
  EXPECT_TRUE(fit.converged);
  EXPECT_GT(err, -0.30);
  EXPECT_LT(err, -0.15);
  EXPECT_GT(fit.youngs_modulus_se, 0.0);
  EXPECT_LT(fit.youngs_modulus_se, 0.05 * E_true);
  EXPECT_EQ(fit.samples, 4);
  const Eigen::Vector3d held_out(0.002, 0.0, -0.002);
  const Eigen::Vector3d truth = truth_probes(E_true, 0.15, {held_out}, 0.0, 1)[0].force;
  const Eigen::Vector3d predicted = model.force(held_out, fit.youngs_modulus, fit.poisson_ratio);
  EXPECT_LT((predicted - truth).norm(), 0.15 * truth.norm()) << predicted.transpose() << " vs " << truth.transpose();
}

TEST(MaterialFit, NoiseOnlyScatterMatchesTheStandardError) {
  // Same mesh for data and model (noise is then the only error): over 12 seeds the fit errors
  // scatter like the reported SE (ratio of RMS error to mean SE within [0.5, 2]).
  ProbeModel model(short_bar(1));
  const std::vector<Eigen::Vector3d> d = {{0.003, 0, 0}, {-0.003, 0, 0}, {0.0, 0.0, -0.003}};
  std::vector<Eigen::Vector3d> clean;
  for (const auto& dk : d) clean.push_back(model.force(dk, 9000.0, 0.15));
  std::mt19937 rng(11);
  std::normal_distribution<double> n01(0.0, 0.01);
  double sq = 0.0, se = 0.0;
  const int trials = 12;
  for (int t = 0; t < trials; ++t) {
    std::vector<ProbeSample> probes;
    for (size_t k = 0; k < d.size(); ++k) probes.push_back({d[k], clean[k] + Eigen::Vector3d(n01(rng), n01(rng), n01(rng))});
    const FitResult fit = fit_material(model, probes);
    sq += std::pow(fit.youngs_modulus - 9000.0, 2);
    se += fit.youngs_modulus_se;
  }
  const double ratio = std::sqrt(sq / trials) / (se / trials);
  std::printf("RMS error / mean SE over %d seeds: %.2f\n", trials, ratio);
  EXPECT_GT(ratio, 0.5);
  EXPECT_LT(ratio, 2.0);
}

TEST(MaterialFit, ExactModelDataGivesExactEAndDropsNaN) {
  // Data from the estimator's own model: the fit must return E exactly (consistency check of
  // the residual and the E-scaling, not the accuracy claim above).
  ProbeModel model(fem::make_bar(1));
  std::vector<ProbeSample> probes;
  for (const Eigen::Vector3d dk : {Eigen::Vector3d(0.003, 0, 0), Eigen::Vector3d(0, 0.002, 0.003)})
    probes.push_back({dk, model.force(dk, 12345.0, 0.15)});
  probes.push_back({Eigen::Vector3d(std::nan(""), 0, 0), Eigen::Vector3d::Zero()});
  const FitResult r = fit_material(model, probes);
  EXPECT_NEAR(r.youngs_modulus, 12345.0, 1e-3);
  EXPECT_EQ(r.dropped, 1);
  EXPECT_LT(r.residual_rms, 1e-9);
  EXPECT_THROW(fit_material(model, {probes[0]}), std::invalid_argument);
}

TEST(MaterialFit, FitsPoissonRatioToo) {
  // Exact data from the model at nu = 0.30: the joint fit finds both (probes in 3 directions
  // so the lateral contraction is seen).
  ProbeModel model(short_bar(1));
  std::vector<ProbeSample> probes;
  for (const Eigen::Vector3d dk : {Eigen::Vector3d(0.003, 0, 0), Eigen::Vector3d(0, 0.002, 0), Eigen::Vector3d(0, 0, -0.003),
                                   Eigen::Vector3d(-0.002, 0, 0.002)})
    probes.push_back({dk, model.force(dk, 11000.0, 0.30)});
  FitOptions o;
  o.fit_poisson = true;
  o.poisson_ratio = 0.15;
  const FitResult r = fit_material(model, probes, o);
  std::printf("%s\n", r.report.c_str());
  EXPECT_TRUE(r.converged);
  EXPECT_NEAR(r.poisson_ratio, 0.30, 2e-3);
  EXPECT_NEAR(r.youngs_modulus, 11000.0, 30.0);
}

TEST(MaterialFit, GravityModelFitsItsOwnDataAndSoftensTheResponse) {
  // The sag under the object's weight softens the probe response; a fit through the gravity
  // model of data from the same model recovers E (the Gauss-Newton fixed point is the fit).
  ProbeGravity g;
  g.gravity = Eigen::Vector3d(0, 0, -9.81);
  g.density = 26.0;
  ProbeModel grav(short_bar(1), g), plain(short_bar(1));
  const std::vector<Eigen::Vector3d> d = {{0.003, 0, 0}, {0, 0, 0.003}};
  const Eigen::VectorXd rg = grav.response(d, 9000.0, 0.15), rp = plain.response(d, 9000.0, 0.15);
  EXPECT_GT((rg - rp).norm(), 1e-4 * rp.norm());  // gravity changes the response
  std::vector<ProbeSample> probes;
  for (size_t k = 0; k < d.size(); ++k) probes.push_back({d[k], rg.segment<3>(3 * k)});
  const FitResult r = fit_material(grav, probes);
  std::printf("%s\n", r.report.c_str());
  EXPECT_NEAR(r.youngs_modulus, 9000.0, 20.0);
  FitOptions o;
  o.fit_poisson = true;
  EXPECT_THROW(fit_material(grav, probes, o), std::invalid_argument);
}

TEST(MaterialFit, OptionsValidate) {
  FitOptions o;
  o.poisson_ratio = 0.6;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o = FitOptions{};
  o.youngs_modulus_initial = -1;
  EXPECT_THROW(o.validate(), std::invalid_argument);
}

}  // namespace
}  // namespace pliant::material_fit
