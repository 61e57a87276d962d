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
//       Runs deployments/dlo_shape_servo.xml once per seed through `pliant launch`, prints the
//       table (true shape error — true axis vs true target —, the measured one — the thesis's
//       metric —, iterations, duration) and its summary, writes DIR/summary_<features>.csv
//       and DIR/dlo_<features>_seed<S>.png (contours over the target + error curve). --extra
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
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "actuation/shape_servo/loop_sim.hpp"
#include "estimation/interaction_matrix/synthetic_plant.hpp"
#include "hwsim/cable_bench/cable_camera.hpp"
#include "hwsim/cable_bench/dual_gripper_bench.hpp"
#include "tools/pliant/launch/deployment_process.hpp"
#include "tools/pliant/launch/result_line.hpp"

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

// ---- figure ------------------------------------------------------------------------------
struct ContourRow {
  std::string label;
  int iteration = 0;
  std::vector<cv::Point2d> pts;
};

std::vector<ContourRow> read_contours(const std::string& path) {
  std::vector<ContourRow> rows;
  std::ifstream f(path);
  for (std::string line; std::getline(f, line);) {
    std::stringstream ss(line);
    ContourRow r;
    std::string cell;
    std::getline(ss, r.label, ',');
    std::getline(ss, cell, ',');
    r.iteration = std::atoi(cell.c_str());
    std::vector<double> v;
    while (std::getline(ss, cell, ',')) v.push_back(std::atof(cell.c_str()));
    for (std::size_t i = 0; i + 1 < v.size(); i += 2) r.pts.emplace_back(v[i], v[i + 1]);
    if (!r.pts.empty()) rows.push_back(std::move(r));
  }
  return rows;
}

struct TraceRow {
  double t, ase;
  int phase, iterations;
};
std::vector<TraceRow> read_trace(const std::string& path) {
  std::vector<TraceRow> rows;
  std::ifstream f(path);
  std::string line;
  std::getline(f, line);  // header
  while (std::getline(f, line)) {
    TraceRow r{};
    if (std::sscanf(line.c_str(), "%lf,%d,%d,%lf", &r.t, &r.phase, &r.iterations, &r.ase) == 4) rows.push_back(r);
  }
  return rows;
}

bool plot(const std::string& contours_path, const std::string& trace_path, const std::string& out,
          const std::string& title) {
  const auto contours = read_contours(contours_path);
  const auto trace = read_trace(trace_path);
  if (contours.empty() || trace.empty()) {
    fmt::print(stderr, "plot: no data in {} / {}\n", contours_path, trace_path);
    return false;
  }
  const int W = 1600, H = 720, panel = 800;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  // Left panel: contours in image coordinates (y down), fitted to the panel.
  double xmin = 1e9, xmax = -1e9, ymin = 1e9, ymax = -1e9;
  for (const auto& r : contours)
    for (const auto& p : r.pts) {
      xmin = std::min(xmin, p.x);
      xmax = std::max(xmax, p.x);
      ymin = std::min(ymin, p.y);
      ymax = std::max(ymax, p.y);
    }
  const double sc = std::min((panel - 80) / (xmax - xmin + 1e-9), (H - 120) / (ymax - ymin + 1e-9));
  auto map = [&](const cv::Point2d& p) {
    return cv::Point(static_cast<int>(40 + (p.x - xmin) * sc), static_cast<int>(80 + (p.y - ymin) * sc));
  };
  auto draw = [&](const ContourRow& r, cv::Scalar col, int thick, bool dashed) {
    for (std::size_t i = 1; i < r.pts.size(); ++i)
      if (!dashed || (i / 3) % 2 == 0) cv::line(img, map(r.pts[i - 1]), map(r.pts[i]), col, thick, cv::LINE_AA);
  };
  int n_iter = 0;
  for (const auto& r : contours) n_iter += r.label == "iteration";
  int k = 0;
  const int every = std::max(1, n_iter / 6);
  for (const auto& r : contours)
    if (r.label == "iteration" && (k++ % every) == 0) draw(r, cv::Scalar(120, 120, 120), 1, false);
  for (const auto& r : contours) {
    if (r.label == "target") draw(r, cv::Scalar(200, 80, 0), 4, false);     // solid blue
    if (r.label == "initial") draw(r, cv::Scalar(200, 80, 0), 2, true);     // dashed blue
    if (r.label == "final") draw(r, cv::Scalar(0, 0, 220), 1, false);       // thin red
  }
  cv::putText(img, title, cv::Point(20, 30), cv::FONT_HERSHEY_SIMPLEX, 0.7, cv::Scalar(0, 0, 0), 2);
  cv::putText(img, "target (thick blue), initial (dashed blue), intermediate (grey), final (red); image px",
              cv::Point(20, 58), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1);
  // Right panel: true average shape error (log scale) over sim time, 1 px line.
  const int x0 = panel + 60, x1 = W - 30, y0 = 80, y1 = H - 60;
  cv::rectangle(img, cv::Point(x0, y0), cv::Point(x1, y1), cv::Scalar(0, 0, 0), 1);
  const double tmin = trace.front().t, tmax = trace.back().t;
  double emax = 1.0;
  for (const auto& r : trace) emax = std::max(emax, r.ase);
  const double lmin = std::log10(0.1), lmax = std::log10(emax * 1.5);
  auto tx = [&](double t) { return static_cast<int>(x0 + (t - tmin) / (tmax - tmin + 1e-9) * (x1 - x0)); };
  auto ey = [&](double e) {
    const double l = std::log10(std::max(e, 0.1));
    return static_cast<int>(y1 - (l - lmin) / (lmax - lmin) * (y1 - y0));
  };
  for (double e : {0.1, 1.0, 10.0, 100.0})
    if (std::log10(e) <= lmax) {
      cv::line(img, cv::Point(x0, ey(e)), cv::Point(x1, ey(e)), cv::Scalar(220, 220, 220), 1);
      cv::putText(img, fmt::format("{:g}", e), cv::Point(x0 - 45, ey(e) + 5), cv::FONT_HERSHEY_SIMPLEX, 0.45,
                  cv::Scalar(0, 0, 0), 1);
    }
  cv::line(img, cv::Point(x0, ey(1.0)), cv::Point(x1, ey(1.0)), cv::Scalar(0, 0, 220), 1);
  for (std::size_t i = 1; i < trace.size(); ++i) {
    const cv::Scalar col = trace[i].phase == 1 ? cv::Scalar(0, 160, 0) : cv::Scalar(0, 0, 0);  // init green
    cv::line(img, cv::Point(tx(trace[i - 1].t), ey(trace[i - 1].ase)), cv::Point(tx(trace[i].t), ey(trace[i].ase)),
             col, 2, cv::LINE_AA);
  }
  cv::putText(img, "true average shape error (px, log) vs sim time (s); green: initialisation, red: 1 px",
              cv::Point(x0, y0 - 12), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1);
  cv::putText(img, fmt::format("{:.1f} s", tmin), cv::Point(x0, y1 + 20), cv::FONT_HERSHEY_SIMPLEX, 0.45,
              cv::Scalar(0, 0, 0), 1);
  cv::putText(img, fmt::format("{:.1f} s", tmax), cv::Point(x1 - 60, y1 + 20), cv::FONT_HERSHEY_SIMPLEX, 0.45,
              cv::Scalar(0, 0, 0), 1);
  if (!cv::imwrite(out, img)) {
    fmt::print(stderr, "plot: cannot write {}\n", out);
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
  std::ofstream summary(out + "/summary_" + features + ".csv");
  summary << "seed,success,shape_error_px,measured_shape_error_px,iterations,initialisation_motions,duration_s,wall_s\n";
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
                           fmt::format("seed:={}", seed), "features:=" + features, "rtf:=" + a.get("rtf", "1"),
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
      summary << seed << ",,,,,,," << wall_s << "\n";
      continue;
    }
    ok += r.success;
    errs.push_back(r.figures["shape_error_px"]);
    its.push_back(r.figures["iterations"]);
    durs.push_back(r.figures["duration_s"]);
    fmt::print("{:>4} {:>8} {:>10.3f} {:>10.3f} {:>6.0f} {:>6.0f} {:>10.1f} {:>8.1f}\n", seed, r.success ? "yes" : "NO",
               r.figures["shape_error_px"], r.figures["measured_shape_error_px"], r.figures["iterations"],
               r.figures["initialisation_motions"], r.figures["duration_s"], wall_s);
    summary << seed << "," << r.success << "," << r.figures["shape_error_px"] << "," << r.figures["measured_shape_error_px"]
            << "," << r.figures["iterations"] << "," << r.figures["initialisation_motions"] << "," << r.figures["duration_s"]
            << "," << wall_s << "\n";
    std::fflush(stdout);
    if (seed == fig_seed)
      plot(contours, trace, fmt::format("{}/dlo_{}_seed{}.png", out, features, seed),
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
      return plot(a.get("contours", ""), a.get("trace", ""), a.get("out", "dlo.png"), a.get("title", "dlo_shape_servo"))
                 ? 0
                 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dlo_eval: %s\n", e.what());
    return 1;
  }
  std::fprintf(stderr, "unknown command %s\n%s", cmd.c_str(), kUsage);
  return 2;
}
