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

TEST(MaterialFit, PadForceCorrectionGivesTheCoarseModelTheFinerCompliancePerDirection) {
  // The coarse model's E, fitted to the finer truth's probes, matches the axis; in bending its
  // linear tets stay too stiff. C = K_coarse K_fine^-1 maps a force to the one the coarse
  // model needs for the finer model's displacement: a held-out bending displacement read back
  // through the coarse model's secant stiffness, uncorrected and corrected.
  const double E_true = 9000.0, step = 0.003;
  const std::vector<Eigen::Vector3d> d = {{0.003, 0, 0}, {-0.003, 0, 0}, {0.0, 0.0, -0.003}, {0.0, 0.002, 0.0}};
  ProbeModel model(short_bar(1)), fine(short_bar(2));
  const FitResult fit = fit_material(model, truth_probes(E_true, 0.15, d, 0.0, 1));
  const Eigen::Matrix3d Kc = pad_stiffness(model, fit.youngs_modulus, 0.15, step);
  const Eigen::Matrix3d Kf = pad_stiffness(fine, E_true, 0.15, step);
  const Eigen::Matrix3d C = pad_force_correction(Kc, Kf);
  EXPECT_LT((C * Kf - Kc).norm(), 1e-9 * Kc.norm());
  const Eigen::Vector3d held_out(0.001, 0.0, -0.0025);
  const Eigen::Vector3d F = fine.force(held_out, E_true, 0.15);
  const Eigen::Vector3d raw = Kc.lu().solve(F), corrected = Kc.lu().solve(C * F);
  std::printf("C diag (%.3f %.3f %.3f); held-out z %.3f mm: raw %.3f, corrected %.3f mm\n", C(0, 0), C(1, 1), C(2, 2),
              1e3 * held_out.z(), 1e3 * raw.z(), 1e3 * corrected.z());
  EXPECT_GT(C(2, 2), C(0, 0) + 0.05);  // bending locks more than stretching
  EXPECT_GT(std::abs(raw.z() - held_out.z()), 0.05 * std::abs(held_out.z()));
  // Measured: raw z -2.036 mm (18 % short), corrected -2.509 (1.2 % off in norm: the
  // co-rotational model is not exactly linear over the secant's range).
  EXPECT_LT((corrected - held_out).norm(), 0.02 * held_out.norm());
  EXPECT_THROW(pad_stiffness(model, 9000.0, 0.15, 0.0), std::invalid_argument);
  EXPECT_THROW(pad_force_correction(Kc, Eigen::Matrix3d::Zero()), std::runtime_error);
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
  const int solves_before = grav.solves(), newton_before = grav.newton_iterations();
  const FitResult r = fit_material(grav, probes);
  const int responses = (grav.solves() - solves_before) / 3, newton = grav.newton_iterations() - newton_before;
  std::printf("%s; %d responses, %d Newton iterations\n", r.report.c_str(), responses, newton);
  EXPECT_NEAR(r.youngs_modulus, 9000.0, 20.0);
  // The fit's work: the fixed-point iteration from 10 kPa plus Ceres' confirming step (Ceres
  // alone from the projection took 11 responses on the block's own mesh, 12 on its r2 model).
  EXPECT_LE(responses, 5);
  // A warm-started response is the converged state of a cold one (same tolerance), and a
  // repeated (E, nu) is answered from the cache without a solve.
  ProbeModel cold(short_bar(1), g);
  const Eigen::VectorXd warm_r = grav.response(d, 8000.0, 0.15), cold_r = cold.response(d, 8000.0, 0.15);
  EXPECT_LT((warm_r - cold_r).norm(), 1e-6 * cold_r.norm());
  EXPECT_LT(grav.newton_iterations() - newton - newton_before, cold.newton_iterations());
  const int solves = grav.solves();
  EXPECT_EQ(grav.response(d, 8000.0, 0.15), warm_r);
  EXPECT_EQ(grav.solves(), solves);
  FitOptions o;
  o.fit_poisson = true;
  EXPECT_THROW(fit_material(grav, probes, o), std::invalid_argument);
}

// A slender bar (L x h x h, long axis x) clamped at x = 0 and held by the hand's pad over its
// whole x = L end face (the grasp triangle spans that face): a clamped-clamped beam under its
// own weight, the case beam theory solves in closed form.
fem::BoxObject held_beam(double L, double h, int nx) {
  fem::BoxObject o;
  o.name = "held_beam";
  o.size = {L, h, h};
  o.grid = {nx, 3, 3};
  o.mesh = fem::make_box_mesh(o.size, o.grid);
  o.fixed_nodes = o.mesh.nodes_on_plane(0, 0.0);
  o.grasp_nodes = {o.mesh.nearest_node({L, 0, 0}), o.mesh.nearest_node({L, h, 0}), o.mesh.nearest_node({L, 0, h})};
  return o;
}

TEST(MaterialFit, GravityFitRecoversEOfACantileverSaggingUnderItsWeight) {
  // Analytic case: the sagging beam above pulled along its axis by the pad (delta). Euler-
  // Bernoulli: the sag is w(x) = q x^2 (L - x)^2 / (24 EI), q = rho g h^2; an axial force N on
  // the curved beam bends it with M(x) = N (w - mean w) (the held end does not rotate), so the
  // axial compliance is C(E) = L / EA + int (w - mean w)^2 dx / EI: the sag softens the pull,
  // by a relative r = (A / I) (q L^4 / 24 EI)^2 / 2100, which falls as 1/E^2. Data F = delta / C(E_true);
  // the fit through the gravity model must recover E_true, the gravity-free fit gives about
  // E_true / (1 + r). EA and EI are the model's own (its gravity-free pull and guided-end
  // stiffness per Pa: linear tets lock in bending, and the theory is a check of the gravity
  // coupling, not of the element), so what is tested is the model's sag-axial coupling
  // against the theory's, through the fit.
  const double L = 0.3, h = 0.03, rho = 26.0, g = 9.81, nu = 0.15, E_true = 4000.0;
  const fem::BoxObject beam = held_beam(L, h, 16);
  ProbeModel plain(beam);
  const double d0 = 1e-4;
  const double kx1 = plain.force({d0, 0, 0}, 1.0, nu).x() / d0;  // N/m per Pa
  const double kz1 = plain.force({0, 0, d0}, 1.0, nu).z() / d0;
  const double EA1 = kx1 * L, EI1 = kz1 * L * L * L / 12.0;  // per Pa
  const double q = rho * g * h * h;
  const auto compliance = [&](double E) {
    const double EI = E * EI1, c = q * std::pow(L, 4) / (24.0 * EI);
    // int_0^L (w - mean w)^2 dx = c^2 L / 2100 with w = c xi^2 (1 - xi)^2
    return L / (E * EA1) + c * c * L / 2100.0 / EI;
  };
  const double r = compliance(E_true) * E_true * EA1 / L - 1.0;
  const double w_max = q * std::pow(L, 4) / (384.0 * E_true * EI1);
  std::printf("held beam: EA %.4g N, EI %.4g N m^2 (model), sag %.2f mm, axial softening r = %.3f\n", E_true * EA1,
              E_true * EI1, 1e3 * w_max, r);
  ASSERT_GT(r, 0.05);  // the case must be one where gravity matters
  const double delta = 3e-4;
  std::vector<ProbeSample> probes;
  for (const double dx : {delta, -delta}) probes.push_back({{dx, 0, 0}, {dx / compliance(E_true), 0, 0}});
  ProbeGravity grav;
  grav.gravity = {0, 0, -g};
  grav.density = rho;
  ProbeModel heavy(beam, grav);
  FitOptions o;
  o.poisson_ratio = nu;
  o.youngs_modulus_initial = 9000.0;
  const FitResult with = fit_material(heavy, probes, o), without = fit_material(plain, probes, o);
  const double err_with = with.youngs_modulus / E_true - 1.0, err_without = without.youngs_modulus / E_true - 1.0;
  std::printf("gravity fit %s (%+.2f %%); gravity-free fit %.1f Pa (%+.2f %%, theory %+.2f %%)\n", with.report.c_str(),
              100 * err_with, without.youngs_modulus, 100 * err_without, 100 * (1.0 / (1.0 + r) - 1.0));
  EXPECT_TRUE(with.converged);
  EXPECT_NEAR(err_without, 1.0 / (1.0 + r) - 1.0, 1e-4);  // the gravity-free model is linear in E
  EXPECT_LT(std::abs(err_with), 0.25 * std::abs(err_without));
}

TEST(MaterialFit, RefinementWithinTheNodeCap) {
  // The calibration's defaults (model_refine 3, model_max_nodes 4000): the bar keeps r3 (3283
  // nodes), the block steps down to r2 (2185; its r3 has 6664).
  EXPECT_EQ(refinement_within("bar", 3, 4000), 3);
  EXPECT_EQ(refinement_within("block", 3, 4000), 2);
  EXPECT_EQ(refinement_within("block", 3, 0), 3);    // no cap
  EXPECT_EQ(refinement_within("block", 3, 100), 1);  // never below the estimator's own mesh
  EXPECT_THROW(refinement_within("block", 0, 4000), std::invalid_argument);
  EXPECT_THROW(refinement_within("block", 2, -1), std::invalid_argument);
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
