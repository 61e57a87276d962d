// internal_point_eval: the internal target point tasks of seed 000 ch. V, end to end.
//
// Runs deployments/internal_point.xml three times through `pliant launch ... trace_file:=...`:
//   task 2  contacts:=fixed   passivity:=off   (fingers at 0/120/240 deg)
//   task 3  contacts:=optimal passivity:=off
//   task 4  contacts:=optimal passivity:=on
// prints the figures (final error, peak / RMS force, minimum observer energy, ...) as a
// Markdown table and draws the metrics traces into a PNG (pliant_plot): the target paths (true vs
// reference), their cross-track error over time and, per task, the observer energy of each finger over time (cf. Figs.
// 5.10-5.20) plus the finger forces.
//
//   internal_point_eval [--rtf R] [--out DIR] [--domain D] [--shape ellipse|circle]
//                       [--launcher "WORDS"] [--deployments DIR]
// (--shape: the deployment's `shape` arg; without it, the deployment's default. --launcher:
// the launcher command, default `pliant launch` beside this executable.)
//
// Exit 0 when every run produced a result, 1 otherwise, 2 on a usage error.
#include <sys/stat.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "tools/cli/arg_reader.hpp"
#include "hwsim/soft_object_bench/soft_object_sim.hpp"
#include "tools/pliant/launch/deployment_process.hpp"
#include "tools/pliant/launch/result_line.hpp"
#include "tools/plotlib/csv_trace.hpp"
#include "tools/plotlib/figure.hpp"

namespace {

struct Task {
  std::string name, contacts, passivity, label;
};
const std::vector<Task> kTasks = {{"task2", "fixed", "off", "Task 2: fixed 0/120/240, PC off"},
                                  {"task3", "optimal", "off", "Task 3: optimal, PC off"},
                                  {"task4", "optimal", "on", "Task 4: optimal, PC on"}};

using Trace = pliant::plot::CsvTable;

/// soft_object_metrics' trace; empty (the reason printed) when the run left none.
Trace read_trace(const std::string& path) {
  try {
    Trace t = pliant::plot::read_csv_table(path);
    if (t.dropped_rows > 0)
      std::fprintf(stderr, "internal_point_eval: %zu row(s) of %s dropped (first: %s)\n", t.dropped_rows, path.c_str(),
                   t.first_drop.c_str());
    return t;
  } catch (const pliant::plot::CsvError& e) {
    std::fprintf(stderr, "internal_point_eval: %s\n", e.what());
    return {};
  }
}

/// Per trace row: the cross-track error (mm), the true target's distance from the straight
/// reference path (the line through the trace's first and last reference points).
std::vector<double> cross_track_error_mm(const Trace& t) {
  std::vector<double> d;
  const int cx = t.column("true_x_m"), cy = t.column("true_y_m"), rx = t.column("ref_x_m"), ry = t.column("ref_y_m");
  if (cx < 0 || cy < 0 || rx < 0 || ry < 0 || t.rows.empty()) return d;
  const auto &a = t.rows.front(), &b = t.rows.back();
  for (const auto& r : t.rows) d.push_back(pliant::hwsim::cross_track_distance({r[cx], r[cy]}, {a[rx], a[ry]}, {b[rx], b[ry]}) * 1e3);
  return d;
}

void range_of(const std::vector<double>& v, double* lo, double* hi) {
  for (double x : v)
    if (std::isfinite(x)) {
      *lo = std::min(*lo, x);
      *hi = std::max(*hi, x);
    }
}

}  // namespace

int main(int argc, char** argv) {
  std::string out = "internal_point_eval_out", launcher, deployments, shape;
  double rtf = 1.0;
  int domain = 64;
  pliant::cli::ArgReader args(argc, argv, "internal_point_eval",
                              "usage: internal_point_eval [--rtf R] [--out DIR] [--domain D] [--shape ellipse|circle] "
                              "[--launcher \"WORDS\"] [--deployments DIR]");
  while (args.next()) {
    if (args.is("--rtf")) rtf = args.number(0.01, 1000);
    else if (args.is("--out")) out = args.value();
    else if (args.is("--domain")) domain = static_cast<int>(args.integer(0, 230));
    else if (args.is("--shape")) shape = args.value();
    else if (args.is("--launcher")) launcher = args.value();
    else if (args.is("--deployments")) deployments = args.value();
    else args.unknown();
  }
  // --launcher: the command's words, split on spaces (e.g. "build/bin/pliant launch").
  std::vector<std::string> launcher_words;
  std::istringstream words(launcher);
  for (std::string w; words >> w;) launcher_words.push_back(w);
  if (launcher_words.empty()) launcher_words = pliant::launch::launcher_beside_executable();
  if (deployments.empty()) deployments = std::string(PLIANT_SOURCE_DIR_FALLBACK) + "/deployments";
  ::mkdir(out.c_str(), 0755);

  struct Run {
    Task task;
    pliant::launch::ResultLine result;  // the launcher's last line
    Trace trace;
  };
  std::vector<Run> runs;
  bool all = true;
  for (const auto& t : kTasks) {
    Run r;
    r.task = t;
    const std::string trace = out + "/" + t.name + ".csv", log = out + "/" + t.name + ".log";
    std::vector<std::string> cmd = launcher_words;
    cmd.insert(cmd.end(), {deployments + "/internal_point.xml", fmt::format("domain:={}", domain++),
                           "contacts:=" + t.contacts, "passivity:=" + t.passivity, fmt::format("rtf:={}", rtf),
                           "trace_file:=" + trace, "--duration", "120"});
    if (!shape.empty()) cmd.push_back("shape:=" + shape);
    std::fprintf(stderr, "running %s ...\n", t.label.c_str());
    int rc = -1;
    try {
      pliant::launch::DeploymentProcess run(cmd, log);
      rc = run.wait(180.0);  // past the launcher's own --duration
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s: %s\n", t.name.c_str(), e.what());
    }
    pliant::launch::clean_shared_memory();
    r.result = pliant::launch::parse_result_file(log);
    r.trace = read_trace(trace);
    if (!r.result.found) {
      std::fprintf(stderr, "%s: no result (exit %d), see %s\n", t.name.c_str(), rc, log.c_str());
      all = false;
    }
    runs.push_back(std::move(r));
  }

  // Table.
  std::printf("| task | contacts (deg) | final error (mm) | max tracking error (mm) | max cross-track error (mm) | "
              "peak force (N) | RMS force (N) | min observer energy (J) | min E per finger 1/2/3 (J) | "
              "max plant PC force (N) | max trajectory PC force (N) |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const auto& r : runs) {
    std::string angles;
    if (!r.trace.rows.empty())
      for (int i = 0; i < 3; ++i) {
        const int c = r.trace.column(fmt::format("angle{}_rad", i));
        if (c >= 0) angles += fmt::format("{}{:.1f}", i ? "/" : "", r.trace.rows.back()[c] * 180.0 / M_PI);
      }
    std::string finger_min;
    for (int i = 0; i < 3; ++i) {
      const int c = r.trace.column(fmt::format("energy{}_J", i));
      double lo = std::numeric_limits<double>::infinity();
      if (c >= 0)
        for (const auto& row : r.trace.rows)
          if (std::isfinite(row[c])) lo = std::min(lo, row[c]);
      finger_min += fmt::format("{}{}", i ? " / " : "", std::isfinite(lo) ? fmt::format("{:.2g}", lo) : std::string("n/a"));
    }
    auto g = [&](const char* k) { return r.result.figures.count(k) ? fmt::format("{:.4g}", r.result.figures.at(k)) : std::string("n/a"); };
    std::printf("| %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |\n", r.task.label.c_str(), angles.c_str(),
                g("target_error_mm").c_str(), g("max_tracking_error_mm").c_str(), g("max_cross_track_error_mm").c_str(),
                g("peak_force_N").c_str(), g("rms_force_N").c_str(), g("min_observer_energy_J").c_str(),
                finger_min.c_str(), g("max_plant_pc_force_N").c_str(), g("max_trajectory_pc_force_N").c_str());
  }

  // Figure: row 1 target paths (all tasks) and the cross-track error over time; rows 2-4
  // per task: observer energies and finger forces.
  namespace plt = pliant::plot;
  plt::Figure fig(1300, 1500, 4, 2);
  fig.title("internal target point, seed 000 ch. V: tasks 2-4");
  const std::array<plt::Rgb, 3> task_colours = {plt::palette(3), plt::palette(0), plt::palette(2)};
  const std::array<plt::Rgb, 3> finger_colours = {plt::palette(0), plt::palette(2), plt::palette(3)};
  const char* task_names[3] = {"task 2", "task 3", "task 4"};
  auto column_mm = [](const Trace& t, int c) {
    std::vector<double> v;
    for (const auto& r : t.rows) v.push_back(r[static_cast<std::size_t>(c)] * 1e3);
    return v;
  };
  auto times = [](const Trace& t) {
    std::vector<double> v;
    for (const auto& r : t.rows) v.push_back(r[0]);
    return v;
  };
  auto& path_axes = fig.axes(0, 0)
                        .title("target path: true vs reference")
                        .x_label("x", "mm")
                        .y_label("y", "mm")
                        .x_range(-0.5, 5.5)
                        .y_range(-0.5, 5.5)
                        .legend(plt::LegendAt::kBottomRight);
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const auto& t = runs[k].trace;
    const int cx = t.column("true_x_m"), cy = t.column("true_y_m"), rx = t.column("ref_x_m"), ry = t.column("ref_y_m");
    if (cx < 0 || cy < 0 || rx < 0 || ry < 0 || t.rows.empty()) continue;
    if (k == 0) path_axes.line("reference", column_mm(t, rx), column_mm(t, ry), plt::kBlack, plt::LineStyle::kDashed, 1.0);
    path_axes.line(task_names[k], column_mm(t, cx), column_mm(t, cy), task_colours[k], plt::LineStyle::kSolid, 1.2);
  }
  {
    // The path plot cannot show a deviation of a few hundredths of a mm: this panel does.
    auto& ax = fig.axes(0, 1)
                   .title("cross-track error: true target to the straight path")
                   .x_label("t", "s")
                   .y_label("cross-track error", "mm")
                   .x_range(0.0, 12.0);
    double hi = 0.0;
    for (std::size_t k = 0; k < runs.size(); ++k) {
      const auto d = cross_track_error_mm(runs[k].trace);
      for (double v : d) hi = std::max(hi, v);
      const auto ts = times(runs[k].trace);
      if (!d.empty() && ts.size() == d.size()) ax.line(task_names[k], ts, d, task_colours[k], plt::LineStyle::kSolid, 1.0);
    }
    ax.y_range(0.0, std::max(hi * 1.1, 1e-3));
  }
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const auto& t = runs[k].trace;
    auto& pe = fig.axes(static_cast<int>(k) + 1, 0)
                   .title(runs[k].task.label + ": observer energy per finger")
                   .x_label("t", "s")
                   .y_label("E_i", "J")
                   .x_range(0.0, 12.0)
                   .legend(plt::LegendAt::kBottomLeft);
    auto& pf = fig.axes(static_cast<int>(k) + 1, 1)
                   .title(runs[k].task.label + ": finger force")
                   .x_label("t", "s")
                   .y_label("f_i", "N")
                   .x_range(0.0, 12.0)
                   .legend(plt::LegendAt::kTopLeft);
    double elo = 0, ehi = 0, fhi = 0, flo = 0;
    for (int i = 0; i < 3; ++i) {
      const int ce = t.column(fmt::format("energy{}_J", i)), cf = t.column(fmt::format("force{}_N", i));
      if (ce < 0 || cf < 0 || t.rows.empty()) continue;
      std::vector<double> e, f;
      for (const auto& r : t.rows) {
        e.push_back(r[static_cast<std::size_t>(ce)]);
        f.push_back(r[static_cast<std::size_t>(cf)]);
      }
      range_of(e, &elo, &ehi);
      range_of(f, &flo, &fhi);
      const std::string finger = fmt::format("finger {}", i + 1);
      plt::Series es{finger, times(t), e, finger_colours[static_cast<std::size_t>(i)], 1.0};
      es.missing = plt::Missing::kGap;  // the observer's columns are nan before it reports
      plt::Series fs{finger, times(t), f, finger_colours[static_cast<std::size_t>(i)], 1.0};
      fs.missing = plt::Missing::kGap;
      pe.add(std::move(es));
      pf.add(std::move(fs));
    }
    const double epad = std::max(1e-6, 0.1 * (ehi - elo));
    pe.y_range(elo - epad, ehi + epad).hline(0.0, plt::kGrey, plt::LineStyle::kDotted);
    pf.y_range(0.0, std::max(fhi * 1.1, 1e-3));
  }
  const std::string png = out + "/internal_point.png";
  try {
    fig.save(png);
  } catch (const plt::PlotError& e) {
    std::fprintf(stderr, "internal_point_eval: %s\n", e.what());
    return 1;
  }
  std::fprintf(stderr, "wrote %s\n", png.c_str());
  return all ? 0 : 1;
}
