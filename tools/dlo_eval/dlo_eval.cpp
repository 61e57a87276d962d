// dlo_eval: evaluations of the cable shape-servoing bundle (docs/dlo_shape_servo.md).
//
//   dlo_eval jacobian [--plant synthetic|cable] [--features fourier|learned] [--trials N]
//                     [--noise PX] [--window M] [--seed S]
//       One-step prediction error |delta_s - L_prev delta_r| / |delta_s| of the receding window
//       (driving the servo) and of Broyden shadows at beta = 0.1, 0.5, 1.0 fed the same pairs
//       (Fig. 5.8's comparison), on closed-loop runs of the library-level chain (loop_sim.hpp).
//       plant cable = models/cable elastica + the bench's camera projection and target draw
//       (same targets as the bench's seeds), contour noise PX per coordinate.
//   dlo_eval loop [--plant ...] [--features ...] [--trials N] [--noise PX]
//       Library-level closed-loop convergence over the bench's targets (no DDS).
//   dlo_eval deployment [--features fourier|learned] [--seeds 1-20] [--rtf R] [--domain D]
//                       [--out DIR] [--launcher PATH] [--deployments DIR] [--figure-seed S]
//                       [--extra "arg:=value ..."] [--duration S]
//       Runs deployments/dlo_shape_servo.xml once per seed through `pliant launch` (its lockstep
//       clock; --rtf, default 4, is a ceiling: the run goes as fast as the chain computes; another
//       clock with --extra "clock_mode:=free"), prints the
//       table (true shape error — true axis vs true target —, the measured one — the thesis's
//       metric —, iterations, duration) and its summary, writes DIR/summary_<features>.csv
//       and DIR/dlo_<features>_seed<S>.png (contours over the target + error curve, pliant_plot). --extra
//       passes more deployment args (e.g. "cable_length_estimate:=0.4").
//   dlo_eval plot --contours FILE --trace FILE --out PNG [--title T]
//       The figure from dlo_metrics' contour_file and trace_file.
// Exit 0 on success, 1 when a run produced no result, 2 on a usage error.
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <numeric>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "actuation/shape_servo/loop_sim.hpp"
#include "estimation/interaction_matrix/synthetic_plant.hpp"
#include "hwsim/cable_bench/cable_camera.hpp"
#include "hwsim/cable_bench/dual_gripper_bench.hpp"
#include "tools/pliant/launch/deployment_process.hpp"
#include "tools/pliant/launch/result_line.hpp"
#include "tools/plotlib/csv_trace.hpp"
#include "tools/plotlib/figure.hpp"

namespace {

using namespace pliant;

struct Args {
  std::map<std::string, std::string> kv;
  std::string get(const std::string& k, const std::string& d) const {
    auto it = kv.find(k);
    return it == kv.end() ? d : it->second;
  }
  bool has(const std::string& k) const { return kv.count(k) != 0; }
  double num(const std::string& k, double d) const { return std::stod(get(k, std::to_string(d))); }
};

double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}
double mean(const std::vector<double>& v) {
  return v.empty() ? std::nan("") : std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

// ---- plants ------------------------------------------------------------------------------
struct CablePlant {
  hwsim::DualGripperOptions bench;
  hwsim::CableCamera camera{hwsim::CameraOptions{}, hwsim::RenderOptions{}};
  cable::PlanarCable cable{bench.cable};
  dlo::Pose6 start;
  CablePlant() {
    bench.cable.length = 0.5;
    cable = cable::PlanarCable(bench.cable);
    if (!cable.solve_from_scratch(bench.left_start, bench.right_start).ok()) throw std::runtime_error("no start shape");
    start << bench.left_start.x, bench.left_start.y, bench.left_start.theta, bench.right_start.x, bench.right_start.y,
        bench.right_start.theta;
  }
  void reset() { cable.solve_from_scratch(bench.left_start, bench.right_start); }
  dlo::Contour project(const std::vector<Eigen::Vector2d>& centreline) const {
    std::vector<Eigen::Vector2d> px;
    camera.project_centreline(centreline, &px);
    dlo::Contour c(static_cast<Eigen::Index>(px.size()), 2);
    for (std::size_t i = 0; i < px.size(); ++i) c.row(static_cast<Eigen::Index>(i)) = px[i].transpose();
    return dlo::resample_arc_length(c, static_cast<int>(c.rows()));  // image arc length, like camera_contours
  }
  /// Quasi-static: moves the cable by continuation to r (as the bench does in small steps).
  dlo::Contour operator()(const dlo::Pose6& r) {
    const cable::GripperPose l{r(0), r(1), r(2)}, rr{r(3), r(4), r(5)};
    cable.move_to(l, rr, 10);  // a refused move leaves the cable where it is (taut), like the bench
    std::vector<Eigen::Vector2d> pts;
    cable.sample(100, &pts);
    return project(pts);
  }
  /// The bench's target for `seed` (same draw as cable_bench's configure).
  dlo::Contour target(int seed) const {
    std::mt19937_64 rng(static_cast<std::uint64_t>(seed));
    auto accept = [&](const std::vector<Eigen::Vector2d>& cl) {
      std::vector<Eigen::Vector2d> px;
      camera.project_centreline(cl, &px);
      return camera.inside_image(px, 60.0);
    };
    const auto t = hwsim::DualGripperBench::draw_target(bench, rng, 0.15, 0.5236, 100, accept);
    return project(t.centreline);
  }
};

dlo::LoopConfig base_config(const Args& a) {
  dlo::LoopConfig cfg;
  cfg.features = a.get("features", "fourier") == "learned" ? dlo::FeatureKind::kLearned : dlo::FeatureKind::kFourier;
  cfg.fourier.order = static_cast<int>(a.num("order", 4));
  cfg.fourier.orthonormal = a.get("fourier-basis", "orthonormal") == "orthonormal";
  cfg.learned.length_scale = 0.5;
  cfg.interaction.length_scale = 0.5;
  cfg.interaction.window = static_cast<int>(a.num("window", 10));
  cfg.servo.length_scale = 0.5;
  cfg.servo.r_max = a.num("rmax", 0.05);
  cfg.servo.max_iterations = 150;
  cfg.servo.max_gripper_distance = 0.5;
  cfg.noise_px = a.num("noise", 0.2);
  return cfg;
}

int run_library(const Args& a, bool jacobian) {
  const std::string plant_kind = a.get("plant", "cable");
  const int trials = static_cast<int>(a.num("trials", 20));
  const double betas[3] = {0.1, 0.5, 1.0};
  std::vector<std::vector<double>> rel(4), abs_err(4);
  std::vector<double> iters, ase;
  int converged = 0;
  dlo::SyntheticPlant synth;
  CablePlant cable;
  dlo::Pose6 synth_start;
  synth_start << -0.2, 0.0, 0.6, 0.2, 0.0, -0.6;
  std::mt19937 rng(static_cast<unsigned>(a.num("seed", 42)));
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int t = 0; t < trials; ++t) {
    dlo::LoopConfig cfg = base_config(a);
    cfg.noise_seed = 100 + t;
    cfg.servo.seed = static_cast<std::uint32_t>(t + 1);
    for (double b : betas) {
      dlo::InteractionOptions o = cfg.interaction;
      o.method = dlo::InteractionOptions::Method::kBroyden;
      o.broyden_beta = b;
      cfg.shadows.push_back(o);
    }
    dlo::LoopResult r;
    if (plant_kind == "synthetic") {
      dlo::Pose6 goal = synth_start;
      for (int c : {0, 1, 3, 4}) goal(c) += 0.15 * 0.5 * u(rng);
      for (int c : {2, 5}) goal(c) += 0.5236 * u(rng);
      cfg.servo.max_gripper_distance = 0.0;
      r = dlo::run_loop([&](const dlo::Pose6& p) { return synth.contour(p); }, synth_start, synth.contour(goal), cfg);
    } else {
      cable.reset();
      const dlo::Contour target = cable.target(t + 1);
      cable.reset();
      r = dlo::run_loop([&](const dlo::Pose6& p) { return cable(p); }, cable.start, target, cfg);
    }
    converged += r.converged;
    iters.push_back(r.iterations);
    ase.push_back(r.final_ase_px);
    for (std::size_t k = 0; k < 4 && k < r.prediction_error_relative.size(); ++k) {
      rel[k].insert(rel[k].end(), r.prediction_error_relative[k].begin(), r.prediction_error_relative[k].end());
      abs_err[k].insert(abs_err[k].end(), r.prediction_error[k].begin(), r.prediction_error[k].end());
    }
    if (!jacobian || a.kv.count("verbose"))
      fmt::print("trial {:2d}: {} in {:3d} iterations ({} init), final ASE {:.3f} px (start {:.1f} px){}\n", t + 1,
                 r.converged ? "converged" : "FAILED   ", r.iterations, r.init_motions, r.final_ase_px,
                 r.ase_px.empty() ? 0.0 : r.ase_px.front(), r.converged ? "" : " : " + r.reason);
  }
  fmt::print("plant {}, features {}, noise {} px, window {}: {}/{} converged, median iterations {:.0f}, median "
             "final ASE {:.3f} px\n",
             plant_kind, a.get("features", "fourier"), a.num("noise", 0.2), a.num("window", 10), converged, trials,
             median(iters), median(ase));
  if (jacobian) {
    const char* names[4] = {"receding window", "Broyden beta=0.1", "Broyden beta=0.5", "Broyden beta=1.0"};
    fmt::print("{:<18} {:>8} {:>14} {:>14} {:>12}\n", "estimator", "pairs", "mean rel err", "median rel err",
               "mean err px");
    for (int k = 0; k < 4; ++k)
      fmt::print("{:<18} {:>8} {:>14.4f} {:>14.4f} {:>12.3f}\n", names[k], rel[k].size(), mean(rel[k]),
                 median(rel[k]), mean(abs_err[k]));
  }
  return 0;
}

// ---- figure (pliant_plot) ------------------------------------------------------------------

/// The figure from dlo_metrics' contour_file (target, initial, every iteration's and the
/// final true contour, px) and trace_file (true average shape error over sim time): the
/// contours in image coordinates beside the error on a log axis.
bool draw_figure(const std::string& contours_path, const std::string& trace_path, const std::string& out,
          const std::string& title) {
  namespace plt = pliant::plot;
  try {
    const auto contours = plt::read_labelled_rows(contours_path);
    const auto trace = plt::read_csv_table(trace_path);
    for (const auto* d : {&contours.first_drop, &trace.first_drop})
      if (!d->empty()) fmt::print(stderr, "plot: dropped rows, the first: {}\n", *d);
    if (contours.rows.empty() || trace.rows.empty()) {
      fmt::print(stderr, "plot: no data in {} / {}\n", contours_path, trace_path);
      return false;
    }
    plt::Figure fig(1600, 720, 1, 2);
    fig.title(title);
    auto& left = fig.axes(0, 0)
                     .title("contours (true, projected)")
                     .x_label("u", "px")
                     .y_label("v", "px")
                     .y_down()
                     .equal_aspect()
                     .legend(plt::LegendAt::kBottomRight);
    // values: iteration, then u0, v0, u1, v1, ...
    auto contour = [](const plt::LabelledRow& r, std::vector<double>* u, std::vector<double>* v) {
      for (std::size_t i = 1; i + 1 < r.values.size(); i += 2) {
        u->push_back(r.values[i]);
        v->push_back(r.values[i + 1]);
      }
      return !u->empty();
    };
    int n_iter = 0;
    for (const auto& r : contours.rows) n_iter += r.label == "iteration";
    const int every = std::max(1, n_iter / 6);
    int k = 0;
    bool intermediate_named = false;
    for (const auto& r : contours.rows) {
      std::vector<double> u, v;
      if (r.label != "iteration" || (k++ % every) != 0 || !contour(r, &u, &v)) continue;
      left.line(intermediate_named ? "" : "intermediate", u, v, plt::kLightGrey, plt::LineStyle::kSolid, 1.0);
      intermediate_named = true;
    }
    struct Style {
      const char* label;
      const char* legend;
      plt::Rgb colour;
      plt::LineStyle line;
      double width;
    };
    const Style styles[] = {{"target", "target", plt::palette(0), plt::LineStyle::kSolid, 4.0},
                            {"initial", "initial", plt::palette(0), plt::LineStyle::kDashed, 2.0},
                            {"final", "final", plt::palette(3), plt::LineStyle::kSolid, 1.2}};
    for (const auto& st : styles)
      for (const auto& r : contours.rows) {
        std::vector<double> u, v;
        if (r.label == st.label && contour(r, &u, &v)) left.line(st.legend, u, v, st.colour, st.line, st.width);
      }

    // Right: the true average shape error (log), initialisation in green, servoing in black.
    const auto t = trace.values("t_s"), phase = trace.values("phase"), ase = trace.values("true_ase_px");
    double emax = 1.0;
    for (double e : ase)
      if (std::isfinite(e)) emax = std::max(emax, e);
    plt::Series init{"initialisation", t, {}, plt::palette(2), 2.0}, servo{"servoing", t, {}, plt::kBlack, 2.0};
    for (std::size_t i = 0; i < t.size(); ++i) {
      // A segment takes the phase of its end point (a line joins the phases).
      const bool is_init = phase[i] == 1, next_init = i + 1 < t.size() && phase[i + 1] == 1;
      const double e = std::max(ase[i], 0.1);  // the axis' floor, as drawn before
      init.y.push_back(is_init || next_init ? e : NAN);
      servo.y.push_back(!is_init ? e : NAN);
    }
    init.missing = servo.missing = plt::Missing::kGap;
    auto& right = fig.axes(0, 1)
                      .title("true average shape error vs sim time")
                      .x_label("sim time", "s")
                      .y_label("true ASE", "px")
                      .y_scale(plt::Scale::kLog)
                      .x_range(t.front(), std::max(t.back(), t.front() + 1e-3))
                      .y_range(0.1, emax * 1.5)
                      .legend(plt::LegendAt::kTopRight)
                      .hline(1.0, plt::palette(3), plt::LineStyle::kDashed, "1 px (success)");
    if (std::any_of(init.y.begin(), init.y.end(), [](double y) { return std::isfinite(y); })) right.add(std::move(init));
    if (std::any_of(servo.y.begin(), servo.y.end(), [](double y) { return std::isfinite(y); })) right.add(std::move(servo));
    fig.save(out);
  } catch (const std::runtime_error& e) {  // CsvError, PlotError
    fmt::print(stderr, "plot: {}\n", e.what());
    return false;
  }
  fmt::print("wrote {}\n", out);
  return true;
}

// ---- deployment runs ---------------------------------------------------------------------

int run_deployment(const Args& a) {
  const std::string features = a.get("features", "fourier");
  const std::string out = a.get("out", "/tmp/dlo_eval");
  ::mkdir(out.c_str(), 0755);
  std::vector<std::string> launcher = pliant::launch::launcher_beside_executable();
  if (a.has("launcher")) launcher = {a.get("launcher", ""), "launch"};
  const char* src = std::getenv("PLIANT_SOURCE_DIR");
  const std::string deployments = a.get("deployments", std::string(src ? src : PLIANT_SOURCE_DIR_FALLBACK) + "/deployments");
  int s0 = 1, s1 = 20;
  std::sscanf(a.get("seeds", "1-20").c_str(), "%d-%d", &s0, &s1);
  const int domain = static_cast<int>(a.num("domain", 85));
  const int fig_seed = static_cast<int>(a.num("figure-seed", s0));
  // Missing values (a run without result) are nan; 6 significant digits.
  pliant::plot::CsvWriter summary(out + "/summary_" + features + ".csv",
                                  {"seed", "success", "shape_error_px", "measured_shape_error_px", "iterations",
                                   "initialisation_motions", "duration_s", "wall_s"},
                                  6, /*flush_rows=*/true);
  std::vector<double> errs, its, durs;
  int ok = 0, missing = 0;
  fmt::print("{:>4} {:>8} {:>10} {:>10} {:>6} {:>6} {:>10} {:>8}\n", "seed", "success", "true px", "meas px", "iter",
             "init", "sim s", "wall s");
  for (int seed = s0; seed <= s1; ++seed) {
    const std::string trace = fmt::format("{}/trace_{}_{}.csv", out, features, seed);
    const std::string contours = fmt::format("{}/contours_{}_{}.csv", out, features, seed);
    const std::string log = fmt::format("{}/log_{}_{}.txt", out, features, seed);
    std::vector<std::string> cmd = launcher;
    cmd.insert(cmd.end(), {deployments + "/dlo_shape_servo.xml", fmt::format("domain:={}", domain),
                           fmt::format("seed:={}", seed), "features:=" + features, "rtf:=" + a.get("rtf", "4"),
                           "trace_file:=" + trace, "contour_file:=" + contours});
    std::istringstream extra(a.get("extra", ""));  // more deployment args, split on spaces
    for (std::string w; extra >> w;) cmd.push_back(w);
    const std::string duration = a.get("duration", "400");
    cmd.insert(cmd.end(), {"--duration", duration});
    double wall_s = 0.0;
    try {
      pliant::launch::DeploymentProcess run(cmd, log);
      run.wait(std::atof(duration.c_str()) + 60.0);  // past the launcher's own --duration
      wall_s = run.elapsed_s();
    } catch (const std::exception& e) {
      fmt::print(stderr, "seed {}: {}\n", seed, e.what());
    }
    pliant::launch::clean_shared_memory();
    pliant::launch::ResultLine r = pliant::launch::parse_result_file(log);
    if (!r.found) {
      ++missing;
      fmt::print("{:>4} no result (see {})\n", seed, log);
      summary.row({static_cast<double>(seed), NAN, NAN, NAN, NAN, NAN, NAN, wall_s});
      continue;
    }
    ok += r.success;
    errs.push_back(r.figures["shape_error_px"]);
    its.push_back(r.figures["iterations"]);
    durs.push_back(r.figures["duration_s"]);
    fmt::print("{:>4} {:>8} {:>10.3f} {:>10.3f} {:>6.0f} {:>6.0f} {:>10.1f} {:>8.1f}\n", seed, r.success ? "yes" : "NO",
               r.figures["shape_error_px"], r.figures["measured_shape_error_px"], r.figures["iterations"],
               r.figures["initialisation_motions"], r.figures["duration_s"], wall_s);
    summary.row({static_cast<double>(seed), r.success ? 1.0 : 0.0, r.figures["shape_error_px"],
                 r.figures["measured_shape_error_px"], r.figures["iterations"], r.figures["initialisation_motions"],
                 r.figures["duration_s"], wall_s});
    std::fflush(stdout);
    if (seed == fig_seed)
      draw_figure(contours, trace, fmt::format("{}/dlo_{}_seed{}.png", out, features, seed),
           fmt::format("dlo_shape_servo, {} features, seed {}: {} iterations, true ASE {:.2f} px", features, seed,
                       r.figures["iterations"], r.figures["shape_error_px"]));
  }
  auto mx = [](const std::vector<double>& v) { return v.empty() ? std::nan("") : *std::max_element(v.begin(), v.end()); };
  fmt::print("{}: {}/{} succeeded (true ASE <= 1 px), {} without result; true ASE median {:.3f} max {:.3f} px; "
             "iterations median {:.0f} max {:.0f}; duration median {:.1f} max {:.1f} s (sim)\n",
             features, ok, s1 - s0 + 1, missing, median(errs), mx(errs), median(its), mx(its), median(durs), mx(durs));
  return missing ? 1 : 0;
}

}  // namespace

constexpr const char* kUsage =
    "usage: dlo_eval jacobian|loop|deployment|plot [--key value ...]\n"
    "  jacobian   [--plant synthetic|cable] [--features fourier|learned] [--trials N] [--noise PX] [--window M] [--seed S]\n"
    "  loop       (same options): library-level closed loop, no DDS, no camera effects\n"
    "  deployment [--features fourier|learned] [--seeds A-B] [--rtf R] [--domain D] [--out DIR] [--launcher PATH]\n"
    "             [--deployments DIR] [--figure-seed S] [--extra \"arg:=value ...\"] [--duration S]\n"
    "  plot       --contours FILE --trace FILE --out PNG [--title T]\n"
    "exit 0 success, 1 a run produced no result, 2 usage error (details: the source header, docs/dlo_shape_servo.md)\n";

int main(int argc, char** argv) {
  if (argc >= 2 && (std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h" || std::string(argv[1]) == "help")) {
    std::fputs(kUsage, stdout);
    return 0;
  }
  if (argc < 2) {
    std::fputs(kUsage, stderr);
    return 2;
  }
  const std::string cmd = argv[1];
  Args a;
  for (int i = 2; i < argc; ++i) {
    std::string k = argv[i];
    if (k.rfind("--", 0) != 0) {
      std::fprintf(stderr, "unexpected argument %s\n", argv[i]);
      return 2;
    }
    k = k.substr(2);
    if (i + 1 < argc && std::string(argv[i + 1]).rfind("--", 0) != 0) a.kv[k] = argv[++i];
    else a.kv[k] = "1";
  }
  try {
    if (cmd == "jacobian") return run_library(a, true);
    if (cmd == "loop") return run_library(a, false);
    if (cmd == "deployment") return run_deployment(a);
    if (cmd == "plot")
      return draw_figure(a.get("contours", ""), a.get("trace", ""), a.get("out", "dlo.png"), a.get("title", "dlo_shape_servo"))
                 ? 0
                 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dlo_eval: %s\n", e.what());
    return 1;
  }
  std::fprintf(stderr, "unknown command %s\n%s", cmd.c_str(), kUsage);
  return 2;
}
