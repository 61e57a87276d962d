// dlo_loop_eval: library-level closed-loop evaluation of the shape-servoing chain on the
// synthetic plant (synthetic_plant.hpp): convergence statistics over random reachable targets
// and the one-step prediction error of the receding window versus Broyden shadows.
//   dlo_loop_eval [--features fourier|learned] [--trials N] [--noise PX] [--order N]
//                 [--window M] [--rmax R] [--min-motion M] [--tikhonov T] [--seed S]
//                 [--orthonormal] [--explained-variance U] [--verbose]
#include "actuation/shape_servo/loop_sim.hpp"
#include "estimation/interaction_matrix/synthetic_plant.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <numeric>
#include <random>
#include <string>

using namespace pliant::dlo;

int main(int argc, char** argv) {
  std::string features = "fourier";
  int trials = 20, order = 4, window = 10;
  double ev = 0.99999, noise = 0.2, rmax = 0.05, min_motion = 3e-3, tik = 1e-3;
  unsigned seed = 42;
  bool verbose = false, ortho = false;
  for (int i = 1; i < argc; ++i) {
    auto next = [&] { return i + 1 < argc ? argv[++i] : (std::fprintf(stderr, "missing value\n"), std::exit(2), ""); };
    if (!std::strcmp(argv[i], "--features")) features = next();
    else if (!std::strcmp(argv[i], "--trials")) trials = std::atoi(next());
    else if (!std::strcmp(argv[i], "--noise")) noise = std::atof(next());
    else if (!std::strcmp(argv[i], "--order")) order = std::atoi(next());
    else if (!std::strcmp(argv[i], "--window")) window = std::atoi(next());
    else if (!std::strcmp(argv[i], "--rmax")) rmax = std::atof(next());
    else if (!std::strcmp(argv[i], "--min-motion")) min_motion = std::atof(next());
    else if (!std::strcmp(argv[i], "--tikhonov")) tik = std::atof(next());
    else if (!std::strcmp(argv[i], "--seed")) seed = static_cast<unsigned>(std::atoi(next()));
    else if (!std::strcmp(argv[i], "--verbose")) verbose = true;
    else if (!std::strcmp(argv[i], "--orthonormal")) ortho = true;
    else if (!std::strcmp(argv[i], "--explained-variance")) ev = std::atof(next());
    else {
      std::fprintf(stderr, "unknown argument %s\n", argv[i]);
      return 2;
    }
  }
  SyntheticPlant plant;
  Pose6 start;
  start << -0.2, 0.0, 0.6, 0.2, 0.0, -0.6;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double betas[3] = {0.1, 0.5, 1.0};
  int ok = 0;
  std::vector<double> iters, pe_sum(4, 0.0);
  std::vector<double> pe_n(4, 0.0);
  for (int t = 0; t < trials; ++t) {
    Pose6 goal = start;
    for (int c : {0, 1, 3, 4}) goal(c) += 0.15 * 0.5 * u(rng);
    for (int c : {2, 5}) goal(c) += (30.0 * M_PI / 180.0) * u(rng);
    LoopConfig cfg;
    cfg.features = features == "learned" ? FeatureKind::kLearned : FeatureKind::kFourier;
    cfg.fourier.order = order;
    cfg.fourier.orthonormal = ortho;
    cfg.learned.explained_variance = ev;
    cfg.learned.length_scale = 0.5;
    cfg.interaction.length_scale = 0.5;
    cfg.interaction.window = window;
    cfg.interaction.min_motion = min_motion;
    cfg.interaction.tikhonov = tik;
    for (double b : betas) {
      InteractionOptions o = cfg.interaction;
      o.method = InteractionOptions::Method::kBroyden;
      o.broyden_beta = b;
      cfg.shadows.push_back(o);
    }
    cfg.servo.length_scale = 0.5;
    cfg.servo.r_max = rmax;
    cfg.servo.max_iterations = 150;
    cfg.noise_px = noise;
    cfg.noise_seed = seed + t;
    const LoopResult r = run_loop([&](const Pose6& p) { return plant.contour(p); }, start, plant.contour(goal), cfg);
    ok += r.converged;
    iters.push_back(r.iterations);
    std::printf("trial %2d %s iterations %3d init %2d final ASE %.3f px (start %.1f px)%s\n", t,
                r.converged ? "converged" : "FAILED   ", r.iterations, r.init_motions, r.final_ase_px, r.ase_px.front(),
                r.converged ? "" : (" : " + r.reason).c_str());
    if (verbose) {
      std::printf("  ASE:");
      for (std::size_t k = 0; k < r.ase_px.size(); ++k) std::printf(" %.2f", r.ase_px[k]);
      std::printf("\n  dim:");
      for (int d : r.feature_dimension) std::printf(" %d", d);
      std::printf("\n");
    }
    for (std::size_t k = 0; k < r.prediction_error_relative.size(); ++k)
      for (double e : r.prediction_error_relative[k]) {
        pe_sum[k] += e;
        pe_n[k] += 1;
      }
  }
  std::printf("%s: %d/%d converged, median iterations %.0f\n", features.c_str(), ok, trials,
              [&] { auto v = iters; std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end()); return v[v.size() / 2]; }());
  std::printf("mean relative one-step prediction error: receding window %.4f", pe_sum[0] / std::max(1.0, pe_n[0]));
  for (int k = 0; k < 3; ++k) std::printf(", Broyden beta %.1f %.4f", betas[k], pe_sum[k + 1] / std::max(1.0, pe_n[k + 1]));
  std::printf("\n");
  return 0;
}
