// needle_mc: closed-loop Monte Carlo of the needle insertion task over the deployment's
// libraries, without DDS (closed_loop.hpp says what is simulated). Prints the tip error per
// Table 6.1 / 6.2 target over N seeds and the EKF's ensemble NEES against its chi-square
// bounds: the figures of issue 3 a deployment run is too slow to collect.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "actuation/needle_steering/batch_eval.hpp"
#include "actuation/needle_steering/steering_law.hpp"
#include "closed_loop.hpp"
#include "models/needle/needle_model.hpp"

namespace {

using namespace pliant::needle_mc;

struct Options : ClosedLoopOptions {
  std::vector<int> trials;  // empty: all of the table
  int runs = 5;             // curvature/noise seeds per target
  int seed = 1;
  bool verbose = false;
  bool same_seeds = false;  // every target with seeds S + 1000 r (the runs then share noise)
  int random_targets = 0;   // > 0: this many random targets in the Table 6.1 box, one run each
  bool slab = false;        // random targets in the far 8 cm slab of the medium (Fig. 6.15) instead
};

[[noreturn]] void usage(int code) {
  std::fprintf(code ? stderr : stdout,
               "usage: needle_mc [--liver] [--trials 1,8] [--runs N] [--seed S] [--noise spec|paper|none]\n"
               "                 [--speed m/s] [--variant nominal|robust] [--poles c,w0,zeta] [--stop-window N]\n"
               "                 [--stop-hysteresis m] [--max-rotation-speed rad/s] [--kappa-scale x]\n"
               "                 [--coil-offset m] [--process-noise q1,..,q6] [--curvature-state]\n"
               "                 [--curvature-sd x] [--curvature-psd per_m] [--radius-sd m]\n"
               "                 [--reinterpolated-odometry] [--same-seeds] [--filter-noise spec|paper]\n"
               "                 [--kinematic-bench] [--random-targets N] [-v]\n"
               "  --filter-noise P     the EKF's R (default spec: the Aurora specification, whatever --noise injects)\n"
               "  --kinematic-bench    the bench without its effects (issue 3's bench; default: honest bench)\n"
               "  --random-targets N   N random targets (uniform in the box of the Table 6.1 targets), one seed each;\n"
               "                       prints the success rate (true tip <= 2 mm)\n"
               "  --slab               with --random-targets: targets in the far slab of the medium (x, y +-50 mm,\n"
               "                       z 120..200 mm; the dissertation's 1500-target test), scored on the reachable ones\n"
               "Closed-loop Monte Carlo of the needle insertion (bench model, Aurora noise, EKF, steering law)\n"
               "without DDS: tip error per target over N seeds, and the EKF's NEES against its chi-square bounds.\n");
  std::exit(code);
}

std::vector<double> parse_list(const std::string& s, const char* what) {
  std::vector<double> v;
  std::size_t i = 0;
  while (i < s.size()) {
    std::size_t j = s.find(',', i);
    if (j == std::string::npos) j = s.size();
    try {
      std::size_t used = 0;
      v.push_back(std::stod(s.substr(i, j - i), &used));
      if (used != j - i) throw std::invalid_argument(s);
    } catch (const std::exception&) {
      std::fprintf(stderr, "needle_mc: %s: '%s' is not a comma-separated list of numbers\n", what, s.c_str());
      std::exit(2);
    }
    i = j + 1;
  }
  return v;
}

double parse_number(const char* s, const char* what) {
  char* end = nullptr;
  const double x = std::strtod(s, &end);
  if (end == s || *end != '\0' || !std::isfinite(x)) {
    std::fprintf(stderr, "needle_mc: %s: '%s' is not a number\n", what, s);
    std::exit(2);
  }
  return x;
}

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "needle_mc: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "-h" || a == "--help") usage(0);
    else if (a == "--liver") o.liver = true;
    else if (a == "--trials") for (double t : parse_list(value(), "--trials")) o.trials.push_back(static_cast<int>(t));
    else if (a == "--runs") o.runs = static_cast<int>(parse_number(value(), "--runs"));
    else if (a == "--seed") o.seed = static_cast<int>(parse_number(value(), "--seed"));
    else if (a == "--noise") o.noise = value();
    else if (a == "--speed") o.speed = parse_number(value(), "--speed");
    else if (a == "--variant") o.variant = value();
    else if (a == "--poles") o.poles = parse_list(value(), "--poles");
    else if (a == "--stop-window") o.stop_window = static_cast<int>(parse_number(value(), "--stop-window"));
    else if (a == "--stop-hysteresis") o.stop_hysteresis = parse_number(value(), "--stop-hysteresis");
    else if (a == "--max-rotation-speed") o.max_rotation_speed = parse_number(value(), "--max-rotation-speed");
    else if (a == "--kappa-scale") o.kappa_scale = parse_number(value(), "--kappa-scale");
    else if (a == "--process-noise") o.process_noise = parse_list(value(), "--process-noise");
    else if (a == "--coil-offset") o.coil_offset = parse_number(value(), "--coil-offset");
    else if (a == "--radius-sd") o.radius_sd = parse_number(value(), "--radius-sd");
    else if (a == "--curvature-state") o.curvature_state = true;
    else if (a == "--reinterpolated-odometry") o.telescoping_odometry = false;
    else if (a == "--same-seeds") o.same_seeds = true;
    else if (a == "--curvature-sd") o.curvature_sd = parse_number(value(), "--curvature-sd");
    else if (a == "--curvature-psd") o.curvature_psd = parse_number(value(), "--curvature-psd");
    else if (a == "--filter-noise") o.filter_noise = value();
    else if (a == "--kinematic-bench") o.honest_bench = false;
    else if (a == "--slab") o.slab = true;
    else if (a == "--random-targets") o.random_targets = static_cast<int>(parse_number(value(), "--random-targets"));
    else if (a == "-v") o.verbose = true;
    else {
      std::fprintf(stderr, "needle_mc: unknown argument '%s'\n", a.c_str());
      usage(2);
    }
  }
  if (o.runs < 1) {
    std::fprintf(stderr, "needle_mc: --runs must be >= 1\n");
    std::exit(2);
  }
  std::string why;
  if (!o.IsValid(&why)) {
    std::fprintf(stderr, "needle_mc: %s\n", why.c_str());
    std::exit(2);
  }
  return o;
}

}  // namespace

// Robustness statistic (issue 14): random targets, one insertion each, success = true tip
// within 2 mm. The box spans the Table 6.1 targets (x -6.7..3.6, y -40.6..20.1,
// z 78.1..138.1 mm), i.e. targets of the kind the experiments used.
int random_target_run(const Options& o) {
  std::mt19937_64 rng(static_cast<std::uint64_t>(o.seed) * 7777u + 13u);
  std::uniform_real_distribution<double> ux(-6.7, 3.6), uy(-40.6, 20.1), uz(78.1, 138.1);
  std::uniform_real_distribution<double> sxy(-50.0, 50.0), sz(120.0, 200.0);
  const pliant::needle::SteeringOptions law_defaults;
  int ok = 0, n = 0, ok1 = 0, drawn = 0;
  double sum = 0, sum_sensor = 0, sum_limit = 0;
  for (int i = 0; i < o.random_targets; ++i) {
    Eigen::Vector3d t;
    if (o.slab) {
      // Reachable targets only, as the dissertation scored them (its Fig. 6.14 workspace):
      // the arc from the entry pose through the target within the law's arc-length limit.
      for (;;) {
        t = Eigen::Vector3d(sxy(rng), sxy(rng), sz(rng)) * 1e-3;
        ++drawn;
        pliant::needle::State q0 = pliant::needle::State::Zero();
        q0.tail<3>() = o.entry_angles_deg * M_PI / 180.0;
        const Eigen::Vector3d in_entry = pliant::needle::pose(q0).inverse() * t;
        if (pliant::needle::in_workspace(in_entry, 1.0 / 0.121, law_defaults.max_arc_length)) break;
      }
    } else {
      t = Eigen::Vector3d(ux(rng) * 1e-3, uy(rng) * 1e-3, uz(rng) * 1e-3);
    }
    const InsertionOutcome out = run_insertion(o, t, static_cast<std::uint64_t>(o.seed) + 10u * static_cast<std::uint64_t>(i));
    ++n;
    ok += out.tip_error <= 2e-3;
    ok1 += out.tip_error < 1e-3;
    sum += out.tip_error;
    sum_sensor += out.sensor_tip_error;
    sum_limit += out.rotation_limit_share;
    if (o.verbose)
      std::printf("  target (%.1f, %.1f, %.1f) mm: tip %.2f mm, sensor %.2f mm, at rotation limit %.1f %%, %s\n",
                  t.x() * 1e3, t.y() * 1e3, t.z() * 1e3, out.tip_error * 1e3, out.sensor_tip_error * 1e3,
                  100 * out.rotation_limit_share, out.reason.c_str());
  }
  if (o.slab) std::printf("slab: %d of %d drawn targets reachable\n", n, drawn);
  std::printf("random targets (%s): %d, %s law, kappa scale %.3f, noise %s, filter R %s, %s bench: success (<= 2 mm) "
              "%d/%d = %.1f %%, < 1 mm %.1f %%, mean tip error %.2f mm, mean sensor tip error %.2f mm, steps at the "
              "rotation limit %.1f %%\n",
              o.slab ? "far slab" : "Table 6.1 box", n, o.variant.c_str(), o.kappa_scale, o.noise.c_str(),
              o.filter_noise.c_str(), o.honest_bench ? "honest" : "kinematic", ok, n, 100.0 * ok / n, 100.0 * ok1 / n,
              1e3 * sum / n, 1e3 * sum_sensor / n, 100.0 * sum_limit / n);
  return 0;
}

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  if (o.random_targets > 0) return random_target_run(o);
  const auto& table = o.liver ? pliant::needle::table_6_2() : pliant::needle::table_6_1();
  std::printf("needle_mc: Table 6.%d targets, %d runs each, noise %s, %.1f mm/s, %s law, poles %g %g %g, "
              "stop window %d, kappa scale %.3f\n",
              o.liver ? 2 : 1, o.runs, o.noise.c_str(), o.speed * 1e3, o.variant.c_str(), o.poles[0], o.poles[1],
              o.poles[2], o.stop_window, o.kappa_scale);
  std::printf("bench: %s, EKF R: %s\n", o.honest_bench ? "honest (effects on)" : "kinematic", o.filter_noise.c_str());
  std::printf("trial  target (mm)              tip error mm: mean   max    >2mm  | est. error mean | sensor error mean | "
              "rot. limit | depth mm\n");
  std::vector<double> all_errors;
  double scale_sq = 0.0, scale_nees = 0.0;
  Eigen::Matrix<double, 6, 1> component_nees = Eigen::Matrix<double, 6, 1>::Zero();  // run-mean e_i^2 / P_ii  // curvature scale: final squared error, e^2 / var
  std::vector<std::vector<double>> nees_runs;
  std::vector<std::vector<Eigen::Matrix<double, 6, 1>>> ratio_runs;
  int over2 = 0;
  int target_index = -1;
  for (const ReferenceTrial& tg : table) {
    ++target_index;
    if (!o.trials.empty() && std::find(o.trials.begin(), o.trials.end(), tg.number) == o.trials.end()) continue;
    double sum = 0, mx = 0, est = 0, depth = 0, sensor = 0, limit = 0;
    int n_over = 0;
    for (int r = 0; r < o.runs; ++r) {
      const std::uint64_t seed = insertion_seed(static_cast<std::uint64_t>(o.seed), r, target_index, o.same_seeds);
      const InsertionOutcome out = run_insertion(o, target_m(tg), seed);
      sum += out.tip_error;
      mx = std::max(mx, out.tip_error);
      est += out.estimated_error;
      sensor += out.sensor_tip_error;
      limit += out.rotation_limit_share;
      depth += out.depth;
      if (out.tip_error > 2e-3) ++n_over;
      all_errors.push_back(out.tip_error);
      nees_runs.push_back(out.nees);
      ratio_runs.push_back(out.state_ratio);
      component_nees += out.component_nees;
      const double ds = out.estimated_curvature_scale - out.true_curvature_scale;
      scale_sq += ds * ds;
      if (out.curvature_scale_sd > 0.0) scale_nees += ds * ds / (out.curvature_scale_sd * out.curvature_scale_sd);
      if (o.verbose)
        std::printf("   run %d seed %llu: tip %.2f mm, est %.2f mm, depth %.1f mm, %.1f s, %s, %d gated, "
                    "e_i^2/P_ii %.2f %.2f %.2f %.2f %.2f %.2f, curvature scale true %.4f est %.4f +- %.4f\n",
                    r, static_cast<unsigned long long>(seed), out.tip_error * 1e3, out.estimated_error * 1e3,
                    out.depth * 1e3, out.duration, out.reason.c_str(), out.gated, out.component_nees[0],
                    out.component_nees[1], out.component_nees[2], out.component_nees[3], out.component_nees[4],
                    out.component_nees[5], out.true_curvature_scale, out.estimated_curvature_scale,
                    out.curvature_scale_sd);
    }
    over2 += n_over;
    std::printf("%5d  (%6.1f, %6.1f, %6.1f)            %6.2f %6.2f  %4d   |     %6.2f      |      %6.2f       |  %5.1f %% "
                "| %6.1f\n",
                tg.number, tg.target_mm[0], tg.target_mm[1], tg.target_mm[2], 1e3 * sum / o.runs, 1e3 * mx, n_over,
                1e3 * est / o.runs, 1e3 * sensor / o.runs, 100.0 * limit / o.runs, 1e3 * depth / o.runs);
  }
  if (all_errors.empty()) {
    std::fprintf(stderr, "needle_mc: --trials selects no target\n");
    return 2;
  }
  double mean = 0;
  for (double e : all_errors) mean += e;
  mean /= static_cast<double>(all_errors.size());
  std::printf("all: %zu insertions, mean tip error %.2f mm, %d above 2 mm\n", all_errors.size(), mean * 1e3, over2);

  const NeesSummary n = ensemble_nees(nees_runs);
  if (n.updates > 0) {
    if (n.excluded > 0)
      std::printf("(%d insertions with fewer than 100 updates left out of the NEES ensemble)\n", n.excluded);
    std::printf("EKF NEES over %d insertions x %zu updates: mean %.2f (6 for a consistent filter); per-update "
                "ensemble mean inside its 95 %% region [%.2f, %.2f] at %.1f %% of updates\n",
                n.runs, n.updates, n.mean, n.step_lo, n.step_hi, 100.0 * n.share_inside);
    std::printf("ensemble-mean NEES at 0, 10, ..., 90 %% of the updates:");
    for (double v : n.profile) std::printf(" %.1f", v);
    std::printf("\n");
  }
  const double nruns = static_cast<double>(all_errors.size());
  if (o.verbose && n.updates > 0) {
    std::printf("ensemble-mean e_i^2 / P_ii at 0, 10, ..., 90 %% of the updates (x y z alpha beta gamma):\n");
    for (int d = 0; d < 10; ++d) {
      const std::size_t k = static_cast<std::size_t>(d) * n.updates / 10;
      Eigen::Matrix<double, 6, 1> m = Eigen::Matrix<double, 6, 1>::Zero();
      int used = 0;
      for (const auto& r : ratio_runs)
        if (r.size() >= 100) m += r[k], ++used;
      m /= std::max(1, used);
      std::printf("  %2d %%: %.2f %.2f %.2f %.2f %.2f %.2f\n", 10 * d, m[0], m[1], m[2], m[3], m[4], m[5]);
    }
  }
  component_nees /= nruns;
  std::printf("per-state e_i^2 / P_ii (1 for a consistent filter), x y z alpha beta gamma: %.2f %.2f %.2f %.2f %.2f %.2f\n",
              component_nees[0], component_nees[1], component_nees[2], component_nees[3], component_nees[4],
              component_nees[5]);
  std::printf("curvature scale (true / nominal) at the end: RMS error of the filter's %.2f %%%s\n",
              100.0 * std::sqrt(scale_sq / nruns),
              o.curvature_state ? (", mean e^2/var " + std::to_string(scale_nees / nruns)).c_str()
                                : " (6-state filter: scale fixed at 1)");
  return 0;
}
