// internal_point_eval: the internal target point tasks of seed 000 ch. V, end to end.
//
// Runs deployments/internal_point.xml three times through `pliant launch ... trace_file:=...`:
//   task 2  contacts:=fixed   passivity:=off   (fingers at 0/120/240 deg)
//   task 3  contacts:=optimal passivity:=off
//   task 4  contacts:=optimal passivity:=on
// prints the figures (final error, peak / RMS force, minimum observer energy, ...) as a
// Markdown table and draws the metrics traces into a PNG: the target paths (true vs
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
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "hwsim/soft_object_bench/soft_object_sim.hpp"
#include "tools/pliant/launch/deployment_process.hpp"
#include "tools/pliant/launch/result_line.hpp"

namespace {

struct Task {
  std::string name, contacts, passivity, label;
};
const std::vector<Task> kTasks = {{"task2", "fixed", "off", "Task 2: fixed 0/120/240, PC off"},
                                  {"task3", "optimal", "off", "Task 3: optimal, PC off"},
                                  {"task4", "optimal", "on", "Task 4: optimal, PC on"}};

struct Trace {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
  int col(const std::string& c) const {
    auto it = std::find(columns.begin(), columns.end(), c);
    return it == columns.end() ? -1 : static_cast<int>(it - columns.begin());
  }
};

Trace read_trace(const std::string& path) {
  Trace t;
  std::ifstream in(path);
  std::string line;
  if (!std::getline(in, line)) return t;
  std::stringstream h(line);
  for (std::string c; std::getline(h, c, ',');) t.columns.push_back(c);
  while (std::getline(in, line)) {
    std::stringstream s(line);
    std::vector<double> r;
    for (std::string v; std::getline(s, v, ',');) r.push_back(std::strtod(v.c_str(), nullptr));
    if (r.size() == t.columns.size()) t.rows.push_back(r);
  }
  return t;
}



// A plot panel: data-to-pixel mapping with axes and labels.
struct Panel {
  cv::Mat img;
  cv::Rect area;
  double x0, x1, y0, y1;
  cv::Point px(double x, double y) const {
    return {area.x + static_cast<int>((x - x0) / (x1 - x0) * area.width),
            area.y + area.height - static_cast<int>((y - y0) / (y1 - y0) * area.height)};
  }
  void frame(const std::string& title, const std::string& xl, const std::string& yl) {
    cv::rectangle(img, area, cv::Scalar(0, 0, 0), 1);
    cv::putText(img, title, {area.x, area.y - 8}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    cv::putText(img, xl, {area.x + area.width / 2 - 20, area.y + area.height + 30}, cv::FONT_HERSHEY_SIMPLEX, 0.4,
                cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    cv::putText(img, yl, {area.x - 5, area.y + area.height + 45}, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(80, 80, 80), 1,
                cv::LINE_AA);
    for (int k = 0; k <= 4; ++k) {
      const double xv = x0 + (x1 - x0) * k / 4, yv = y0 + (y1 - y0) * k / 4;
      cv::putText(img, fmt::format("{:.3g}", xv), px(xv, y0) + cv::Point(-10, 15), cv::FONT_HERSHEY_SIMPLEX, 0.35,
                  cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
      cv::putText(img, fmt::format("{:.3g}", yv), px(x0, yv) + cv::Point(-55, 4), cv::FONT_HERSHEY_SIMPLEX, 0.35,
                  cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
      cv::line(img, px(x0, yv), px(x1, yv), cv::Scalar(225, 225, 225), 1);
    }
    if (y0 < 0 && y1 > 0) cv::line(img, px(x0, 0), px(x1, 0), cv::Scalar(120, 120, 120), 1);
  }
  void polyline(const std::vector<double>& xs, const std::vector<double>& ys, const cv::Scalar& c, int w = 1) {
    std::vector<cv::Point> pts;
    for (std::size_t i = 0; i < xs.size(); ++i)
      if (std::isfinite(xs[i]) && std::isfinite(ys[i])) pts.push_back(px(xs[i], ys[i]));
    if (pts.size() > 1) cv::polylines(img, pts, false, c, w, cv::LINE_AA);
  }
};

const std::array<cv::Scalar, 3> kFingerColours = {cv::Scalar(200, 60, 20), cv::Scalar(30, 150, 30), cv::Scalar(20, 20, 200)};

/// Per trace row: the cross-track error (mm), the true target's distance from the straight
/// reference path (the line through the trace's first and last reference points).
std::vector<double> cross_track_error_mm(const Trace& t) {
  std::vector<double> d;
  const int cx = t.col("true_x_m"), cy = t.col("true_y_m"), rx = t.col("ref_x_m"), ry = t.col("ref_y_m");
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
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--rtf") rtf = std::atof(value().c_str());
    else if (a == "--out") out = value();
    else if (a == "--domain") domain = std::atoi(value().c_str());
    else if (a == "--shape") shape = value();
    else if (a == "--launcher") launcher = value();
    else if (a == "--deployments") deployments = value();
    else {
      std::fprintf(stderr, "usage: internal_point_eval [--rtf R] [--out DIR] [--domain D] [--shape ellipse|circle] "
                   "[--launcher \"WORDS\"] [--deployments DIR]\n");
      return 2;
    }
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
        const int c = r.trace.col(fmt::format("angle{}_rad", i));
        if (c >= 0) angles += fmt::format("{}{:.1f}", i ? "/" : "", r.trace.rows.back()[c] * 180.0 / M_PI);
      }
    std::string finger_min;
    for (int i = 0; i < 3; ++i) {
      const int c = r.trace.col(fmt::format("energy{}_J", i));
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

  // Figure: row 1 target paths (all tasks) and target error over time; rows 2-4 per task:
  // observer energies and finger forces.
  const int W = 1300, H = 1500;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  const std::array<cv::Scalar, 3> task_colours = {cv::Scalar(0, 0, 200), cv::Scalar(200, 100, 0), cv::Scalar(0, 150, 0)};
  {
    Panel p{img, cv::Rect(90, 50, 500, 260), -0.5, 5.5, -0.5, 5.5};
    p.frame("target path: true (coloured) vs reference (black); tasks 2/3/4 = red/blue/green", "x (mm)", "y (mm)");
    for (std::size_t k = 0; k < runs.size(); ++k) {
      const auto& t = runs[k].trace;
      const int cx = t.col("true_x_m"), cy = t.col("true_y_m"), rx = t.col("ref_x_m"), ry = t.col("ref_y_m");
      if (cx < 0) continue;
      std::vector<double> xs, ys, ax, ay;
      for (const auto& r : t.rows) {
        xs.push_back(r[cx] * 1e3);
        ys.push_back(r[cy] * 1e3);
        ax.push_back(r[rx] * 1e3);
        ay.push_back(r[ry] * 1e3);
      }
      if (k == 0) p.polyline(ax, ay, cv::Scalar(0, 0, 0), 1);
      p.polyline(xs, ys, task_colours[k], 1);
    }
  }
  {
    // The path plot cannot show a deviation of a few hundredths of a mm: this panel does.
    std::vector<std::vector<double>> deviation;
    double hi = 0.0;
    for (const auto& r : runs) {
      deviation.push_back(cross_track_error_mm(r.trace));
      for (double d : deviation.back()) hi = std::max(hi, d);
    }
    Panel p{img, cv::Rect(720, 50, 540, 260), 0.0, 12.0, 0.0, std::max(hi * 1.1, 1e-3)};
    p.frame("cross-track error (mm): true target to the straight path", "t (s)", "");
    for (std::size_t k = 0; k < runs.size(); ++k) {
      std::vector<double> ts;
      for (const auto& r : runs[k].trace.rows) ts.push_back(r[0]);
      if (ts.size() == deviation[k].size()) p.polyline(ts, deviation[k], task_colours[k], 1);
    }
  }
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const auto& t = runs[k].trace;
    const int top = 400 + static_cast<int>(k) * 370;
    double elo = 0, ehi = 0, flo = 0, fhi = 0;
    for (int i = 0; i < 3; ++i) {
      const int ce = t.col(fmt::format("energy{}_J", i)), cf = t.col(fmt::format("force{}_N", i));
      if (ce < 0 || cf < 0) continue;
      std::vector<double> e, f;
      for (const auto& r : t.rows) {
        e.push_back(r[ce]);
        f.push_back(r[cf]);
      }
      range_of(e, &elo, &ehi);
      range_of(f, &flo, &fhi);
    }
    const double epad = std::max(1e-6, 0.1 * (ehi - elo));
    Panel pe{img, cv::Rect(90, top, 500, 250), 0.0, 12.0, elo - epad, ehi + epad};
    pe.frame(runs[k].task.label + ": E_i (J), finger 1/2/3 blue/green/red", "t (s)", "");
    Panel pf{img, cv::Rect(720, top, 540, 250), 0.0, 12.0, 0.0, std::max(fhi * 1.1, 1e-3)};
    pf.frame(runs[k].task.label + ": f_i (N)", "t (s)", "");
    for (int i = 0; i < 3; ++i) {
      const int ce = t.col(fmt::format("energy{}_J", i)), cf = t.col(fmt::format("force{}_N", i));
      if (ce < 0 || cf < 0) continue;
      std::vector<double> ts, e, f;
      for (const auto& r : t.rows) {
        ts.push_back(r[0]);
        e.push_back(r[ce]);
        f.push_back(r[cf]);
      }
      pe.polyline(ts, e, kFingerColours[i], 1);
      pf.polyline(ts, f, kFingerColours[i], 1);
    }
  }
  const std::string png = out + "/internal_point.png";
  cv::imwrite(png, img);
  std::fprintf(stderr, "wrote %s\n", png.c_str());
  return all ? 0 : 1;
}
