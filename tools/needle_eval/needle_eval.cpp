// needle_eval: the needle steering experiments of seed 000 ch. VI, end to end.
//
// Runs deployments/needle_insertion.xml (or, with --liver, needle_insertion_liver.xml) once
// per target of Table 6.1 (Table 6.2) through `pliant launch ... trace_file:=...`, prints the
// table in the paper's form (trial, target, true tip error, the paper's metric from the raw
// sensor values, estimated error, the paper's error)
// with the means, and draws the metrics traces into a PNG: the planned straight line, the
// true and the estimated tip paths in the x-z and y-z projections, and the error over time.
//
//   needle_eval [--liver] [--rtf R] [--speed M_PER_S] [--noise spec|paper] [--out DIR]
//               [--domain D] [--seed S] [--trials 1,3,8] [--launcher PATH] [--deployments DIR]
//               [--registration FILE] [--clock-mode M]
//
// Exit 0 when every run produced a result (success or not), 1 when a run failed to produce
// one, 2 on a usage error.
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "tools/cli/arg_reader.hpp"
#include "actuation/needle_steering/reference_trials.hpp"
#include "tools/pliant/launch/deployment_process.hpp"
#include "tools/pliant/launch/result_line.hpp"
#include "tools/plotlib/csv_trace.hpp"
#include "tools/plotlib/figure.hpp"
#include <fmt/format.h>

namespace {

using Trial = pliant::needle::ReferenceTrial;

struct Options {
  bool liver = false;
  double rtf = 5.0;  // what a loaded 2-core machine keeps up with (40 Hz tracker polls)
  double speed = 0.001;
  std::string noise = "spec";
  std::string out = "needle_eval_out";
  int domain = 150;
  int seed = 1;
  std::vector<int> trials;  // empty: all
  std::string launcher;     // empty: beside this executable
  std::string deployments;  // empty: $PLIANT_SOURCE_DIR/deployments or found above the executable
  std::string registration;  // empty: the deployment's default record
  std::string clock_mode;    // empty: the deployment's
};

struct RunResult {
  Trial trial;
  double wall_s = 0.0;  // launch to exit
  pliant::launch::ResultLine result;  // the launcher's last line
  std::string trace;
  std::string log;
  double figure(const std::string& n) const {
    auto it = result.figures.find(n);
    return it == result.figures.end() ? std::nan("") : it->second;
  }
};

void usage(std::FILE* f) {
  std::fprintf(f,
               "usage: needle_eval [--liver] [--rtf R] [--speed M_PER_S] [--noise spec|paper] [--out DIR]\n"
               "                   [--domain D] [--seed S] [--trials N,N,...] [--launcher PATH] [--deployments DIR]\n"
               "                   [--registration FILE] [--clock-mode M]\n"
               "Runs the needle insertion deployment for the targets of seed 000 Table 6.1 (--liver: Table 6.2,\n"
               "needle_insertion_liver.xml), prints the table with the paper's errors and writes\n"
               "DIR/needle_eval[_liver].png plus one trace CSV per trial.\n"
               "  --rtf R        real-time factor of the sim clock (default 5)\n"
               "  --speed V      insertion speed in m/s (default 0.001, the paper's 1 mm/s)\n"
               "  --noise P      bench's tracker noise: spec (1 mm / 0.5 deg, default) or paper (3 mm / 1.5 deg);\n"
               "                 the EKF's R stays the device specification (deployment arg ekf_noise)\n"
               "  The chain's curvature is the calibration record (deployment arg curvature_file, default\n"
               "  $PLIANT_NEEDLE_CALIBRATION or /tmp/pliant-needle-calibration.txt; --liver: a calibration in the\n"
               "  liver medium, $PLIANT_NEEDLE_LIVER_CALIBRATION or /tmp/pliant-needle-liver-calibration.txt):\n"
               "  run needle_calibration.xml first (its header gives the liver's command).\n"
               "  --registration FILE  the tracker's registration record (default: the deployment's, i.e.\n"
               "                 $PLIANT_NEEDLE_REGISTRATION or /tmp/pliant-needle-registration.txt, written by\n"
               "                 needle_registration.xml)\n"
               "  --clock-mode M pliant launch --clock-mode (default: the deployment's)\n"
               "  --out DIR      output directory (default needle_eval_out)\n"
               "  --domain D     DDS domain of the first run; run i uses D + i (default 150)\n"
               "  --seed S       bench seed (default 1)\n"
               "  --trials LIST  only these trial numbers\n"
               "  --launcher P   launcher executable (default: `pliant launch` beside needle_eval)\n"
               "  --deployments DIR  directory holding the deployment files\n");
}




/// One trial's trace (needle_metrics' trace_file), in mm and s from its first row; empty when
/// the run left none (the reason is printed).
struct TrialTrace {
  std::vector<double> t, true_x, true_y, true_z, est_x, est_y, est_z, true_err;
};

TrialTrace read_trace(const std::string& path) {
  TrialTrace tr;
  try {
    const auto table = pliant::plot::read_csv_table(path);
    if (table.dropped_rows > 0)
      std::fprintf(stderr, "needle_eval: %zu row(s) of %s dropped (first: %s)\n", table.dropped_rows, path.c_str(),
                   table.first_drop.c_str());
    if (table.rows.empty()) return tr;
    tr.t = table.values("t_s");
    const double t0 = tr.t.front();
    for (double& t : tr.t) t -= t0;
    tr.true_x = table.values("true_x_m", 1e3);
    tr.true_y = table.values("true_y_m", 1e3);
    tr.true_z = table.values("true_z_m", 1e3);
    tr.est_x = table.values("est_x_m", 1e3);
    tr.est_y = table.values("est_y_m", 1e3);
    tr.est_z = table.values("est_z_m", 1e3);
    tr.true_err = table.values("true_error_m", 1e3);
  } catch (const pliant::plot::CsvError& e) {
    std::fprintf(stderr, "needle_eval: no trace drawn: %s\n", e.what());
  }
  return tr;
}

// ---- figure (pliant_plot) ----------------------------------------------------------------

/// The planned straight line, the true and the estimated tip paths in the x-z and y-z
/// projections (task frame), the target, and the true tip error over time, one colour per
/// trial. Returns false (with the reason on stderr) when the figure cannot be written.
bool write_figure(const std::vector<RunResult>& runs, const std::string& path, const std::string& title) {
  namespace plt = pliant::plot;
  double zmax = 0, lat = 10, tmax = 1, emax = 2;
  std::vector<TrialTrace> traces;
  for (const auto& r : runs) {
    traces.push_back(read_trace(r.trace));
    const auto& tr = traces.back();
    zmax = std::max(zmax, r.trial.target_mm[2] + 10);
    lat = std::max({lat, std::abs(r.trial.target_mm[0]) + 5, std::abs(r.trial.target_mm[1]) + 5});
    for (std::size_t k = 0; k < tr.t.size(); ++k) {
      if (std::isfinite(tr.true_x[k])) lat = std::max({lat, std::abs(tr.true_x[k]) + 2, std::abs(tr.true_y[k]) + 2});
      tmax = std::max(tmax, tr.t[k]);
      if (std::isfinite(tr.true_err[k])) emax = std::max(emax, tr.true_err[k]);
    }
  }
  lat = std::ceil(lat / 10) * 10;
  emax = std::min(std::ceil(emax / 10) * 10, 200.0);
  plt::Figure fig(1500, 560, 1, 3);
  fig.title(title).caption(
      "solid: true tip   dashed: estimated (EKF)   dotted grey: planned straight line   ×: target   (colour: trial)");
  plt::Axes* proj[2] = {&fig.axes(0, 0), &fig.axes(0, 1)};
  proj[0]->title("x-z projection (task frame)").x_label("z", "mm").y_label("x", "mm");
  proj[1]->title("y-z projection (task frame)").x_label("z", "mm").y_label("y", "mm");
  for (auto* a : proj) a->x_range(0, zmax).y_range(-lat, lat).legend(plt::LegendAt::kTopLeft);
  auto& et = fig.axes(0, 2)
                 .title("true tip error |p - p_d| over time")
                 .x_label("t", "s")
                 .y_label("error", "mm")
                 .x_range(0, tmax)
                 .y_range(0, emax)
                 .legend(plt::LegendAt::kTopRight);
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const auto& tr = traces[i];
    const auto c = plt::palette(i);
    const auto& tg = runs[i].trial.target_mm;
    const bool first = i == 0;  // the first trial's series name the styles in the legend
    for (int p = 0; p < 2; ++p) {
      const double lateral = p == 0 ? tg[0] : tg[1];
      proj[p]->line(first ? "planned line" : "", {0.0, tg[2]}, {0.0, lateral}, plt::kGrey, plt::LineStyle::kDotted, 1.0);
      proj[p]->scatter(first ? "target" : "", {tg[2]}, {lateral}, c, plt::Marker::kCross);
      if (tr.t.empty()) continue;
      plt::Series truth{first ? "true tip" : "", tr.true_z, p == 0 ? tr.true_x : tr.true_y, c, 2.0};
      plt::Series est{first ? "EKF estimate" : "", tr.est_z, p == 0 ? tr.est_x : tr.est_y, c, 1.0, plt::LineStyle::kDashed};
      truth.missing = est.missing = plt::Missing::kGap;  // the estimate is NaN until the first tracker sample
      proj[p]->add(std::move(truth)).add(std::move(est));
    }
    if (tr.t.empty()) continue;
    plt::Series err{fmt::format("trial {}", runs[i].trial.number), tr.t, tr.true_err, c, 2.0};
    err.missing = plt::Missing::kGap;
    et.add(std::move(err));
  }
  try {
    fig.save(path);
  } catch (const plt::PlotError& e) {
    std::fprintf(stderr, "needle_eval: %s\n", e.what());
    return false;
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  pliant::cli::ArgReader args(argc, argv, "needle_eval", "run needle_eval --help for the options");
  while (args.next()) {
    if (args.is("--liver")) o.liver = true;
    else if (args.is("--rtf")) o.rtf = args.number(0.01, 1000);
    else if (args.is("--speed")) o.speed = args.number(1e-5, 0.01);
    else if (args.is("--noise")) {
      o.noise = args.value();
      if (o.noise != "spec" && o.noise != "paper") args.fail("--noise " + o.noise + ": expected spec or paper");
    } else if (args.is("--out")) o.out = args.value();
    else if (args.is("--domain")) o.domain = static_cast<int>(args.integer(0, 220));
    else if (args.is("--seed")) o.seed = static_cast<int>(args.integer(0, 1'000'000'000));
    else if (args.is("--launcher")) o.launcher = args.value();
    else if (args.is("--deployments")) o.deployments = args.value();
    else if (args.is("--registration")) o.registration = args.value();
    else if (args.is("--clock-mode")) o.clock_mode = args.value();
    else if (args.is("--trials")) {
      std::stringstream ss(args.value());
      std::string t;
      while (std::getline(ss, t, ',')) o.trials.push_back(std::atoi(t.c_str()));
    } else if (args.is("-h") || args.is("--help")) {
      usage(stdout);
      return 0;
    } else {
      args.unknown();
    }
  }
  const auto& table = o.liver ? pliant::needle::table_6_2() : pliant::needle::table_6_1();
  std::vector<Trial> trials;
  for (const auto& t : table)
    if (o.trials.empty() || std::find(o.trials.begin(), o.trials.end(), t.number) != o.trials.end()) trials.push_back(t);
  if (trials.empty()) {
    std::fprintf(stderr, "needle_eval: --trials selects no trial of Table %s\n", o.liver ? "6.2" : "6.1");
    return 2;
  }
  ::mkdir(o.out.c_str(), 0755);
  const std::string deployment =
      pliant::launch::find_deployments_dir(o.deployments, "needle_insertion.xml") + (o.liver ? "/needle_insertion_liver.xml" : "/needle_insertion.xml");
  if (!std::filesystem::exists(deployment)) {
    std::fprintf(stderr, "needle_eval: no deployment %s (use --deployments DIR)\n", deployment.c_str());
    return 2;
  }
  const auto launcher = pliant::launch::launcher_command(o.launcher);
  // The EKF's process noise is the deployment's default: the filter scales its angle terms
  // with the insertion speed itself (needle_ekf README, "Speed scaling of Q").
  const std::string tag = o.liver ? "liver" : "phantom";
  std::vector<RunResult> runs;
  bool all_results = true;
  for (std::size_t i = 0; i < trials.size(); ++i) {
    RunResult r;
    r.trial = trials[i];
    const auto& t = r.trial.target_mm;
    r.trace = fmt::format("{}/trace_{}_{}.csv", o.out, tag, r.trial.number);
    r.log = fmt::format("{}/launch_{}_{}.log", o.out, tag, r.trial.number);
    std::vector<std::string> cmd = launcher;
    cmd.insert(cmd.end(), {deployment, fmt::format("domain:={}", o.domain + static_cast<int>(i)),
                           fmt::format("target:={:g} {:g} {:g}", t[0], t[1], t[2]), fmt::format("rtf:={:g}", o.rtf),
                           fmt::format("speed:={:g}", o.speed), "noise:=" + o.noise, fmt::format("seed:={}", o.seed),
                           "trace_file:=" + r.trace, "--duration",
                           fmt::format("{:g}", 900.0 / std::min(o.rtf, 1000.0) + 120.0)});
    if (!o.registration.empty()) cmd.push_back("registration_file:=" + o.registration);
    if (!o.clock_mode.empty()) cmd.insert(cmd.end(), {"--clock-mode", o.clock_mode});
    std::fprintf(stderr, "trial %d: target (%.1f, %.1f, %.1f) mm ...\n", r.trial.number, t[0], t[1], t[2]);
    pliant::launch::DeploymentProcess run(cmd, r.log);
    const int rc = run.wait(900.0 / std::min(o.rtf, 1000.0) + 180.0);  // past the launcher's own --duration
    pliant::launch::clean_shared_memory();
    r.wall_s = run.elapsed_s();
    r.result = run.result();
    if (!r.result.found) {
      all_results = false;
      std::fprintf(stderr, "trial %d: no result (launcher exit %d), see %s\n", r.trial.number, rc, r.log.c_str());
    }
    runs.push_back(std::move(r));
  }
  std::printf("\nTable 6.%s (%s), %s noise, %.1f mm/s, rtf %g, seed %d\n", o.liver ? "2" : "1",
              o.liver ? "bovine liver" : "PVC phantom", o.noise.c_str(), o.speed * 1e3, o.rtf, o.seed);
  // Like for like: the paper's errors are "from raw sensor values" (sensor column: the last
  // raw tracker tip; settled: its mean after the insertion ended); the true tip is stricter.
  std::printf("%5s  %-24s %9s %9s %9s %9s %9s %8s %7s %9s %9s\n", "trial", "target (mm)", "true tip", "sensor",
              "settled", "estimate", "paper", "success", "NEES", "NEES 95%", "sim/wall");
  double sum_tip = 0, sum_est = 0, sum_paper = 0, sum_nees = 0, sum_sim = 0, sum_wall = 0, sum_sensor = 0,
         sum_settled = 0, max_tip = 0;
  int n_tip = 0, n_est = 0, n_ok = 0, n_nees = 0, n_sensor = 0, n_settled = 0;
  for (const auto& r : runs) {
    const auto& t = r.trial.target_mm;
    const double tip = r.figure("tip_error_mm"), est = r.figure("estimated_error_mm");
    const double sensor = r.figure("sensor_tip_error_mm"), settled = r.figure("sensor_tip_error_settled_mm");
    // sim/wall: the insertion's sim duration over the whole launch's wall time (start-up
    // and shutdown included), i.e. the real-time factor a user gets end to end.
    std::printf("%5d  (%6.1f, %6.1f, %6.1f)   %9.2f %9.2f %9.2f %9.2f %9.2f %8s %7.2f %8.0f%% %9.2f\n",
                r.trial.number, t[0], t[1], t[2], tip, sensor, settled, est, r.trial.paper_error_mm,
                !r.result.found ? "-" : r.result.success ? "yes" : "no",
                r.figure("nees_mean"), 100.0 * r.figure("nees_share_in_95"), r.figure("duration_s") / r.wall_s);
    if (std::isfinite(r.figure("nees_mean"))) sum_nees += r.figure("nees_mean"), ++n_nees;
    if (std::isfinite(r.figure("duration_s"))) sum_sim += r.figure("duration_s"), sum_wall += r.wall_s;
    if (std::isfinite(tip)) sum_tip += tip, ++n_tip, max_tip = std::max(max_tip, tip);
    if (std::isfinite(sensor)) sum_sensor += sensor, ++n_sensor;
    if (std::isfinite(settled)) sum_settled += settled, ++n_settled;
    if (std::isfinite(est)) sum_est += est, ++n_est;
    sum_paper += r.trial.paper_error_mm;
    n_ok += r.result.success;
  }
  std::printf("%5s  %-24s %9.2f %9.2f %9.2f %9.2f %9.2f %5d/%zu %7.2f %9s %9.2f\n", "mean", "",
              n_tip ? sum_tip / n_tip : std::nan(""), n_sensor ? sum_sensor / n_sensor : std::nan(""),
              n_settled ? sum_settled / n_settled : std::nan(""), n_est ? sum_est / n_est : std::nan(""),
              sum_paper / static_cast<double>(runs.size()), n_ok, runs.size(), n_nees ? sum_nees / n_nees : std::nan(""),
              "", sum_wall > 0 ? sum_sim / sum_wall : std::nan(""));
  std::printf("worst true tip error %.2f mm; goal: mean <= 1.0 mm and every trial <= 2.0 mm (issue 14)\n", max_tip);
  const std::string png = fmt::format("{}/needle_eval{}.png", o.out, o.liver ? "_liver" : "");
  if (write_figure(runs, png,
                   fmt::format("needle steering, Table 6.{} targets, {} noise, {:.1f} mm/s", o.liver ? "2" : "1",
                               o.noise, o.speed * 1e3))) {
    std::printf("figure: %s\n", png.c_str());
  } else {
    std::fprintf(stderr, "needle_eval: could not write %s\n", png.c_str());
    return 1;
  }
  return all_results ? 0 : 1;
}
