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
#include <limits.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "actuation/needle_steering/reference_trials.hpp"
#include "tools/pliant/launch/deployment_process.hpp"
#include "tools/pliant/launch/result_line.hpp"
#include <fmt/format.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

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

std::string self_dir() {
  char buf[PATH_MAX];
  const ssize_t n = ::readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) return ".";
  buf[n] = 0;
  std::string p(buf);
  return p.substr(0, p.rfind('/'));
}

bool exists(const std::string& p) {
  struct stat st {};
  return ::stat(p.c_str(), &st) == 0;
}

/// The launcher command: --launcher (a `pliant` binary gets `launch`), else `pliant launch`
/// beside this executable.
std::vector<std::string> launcher_command(const Options& o) {
  if (o.launcher.empty()) return pliant::launch::launcher_beside_executable();
  if (o.launcher.size() > 7 && o.launcher.compare(o.launcher.size() - 7, 7, "/pliant") == 0) return {o.launcher, "launch"};
  return {o.launcher};
}

std::string deployments_dir(const Options& o) {
  if (!o.deployments.empty()) return o.deployments;
  if (const char* s = std::getenv("PLIANT_SOURCE_DIR")) return std::string(s) + "/deployments";
  std::string d = self_dir();
  for (int i = 0; i < 6 && !d.empty(); ++i) {
    if (exists(d + "/deployments/needle_insertion.xml")) return d + "/deployments";
    d = d.substr(0, d.rfind('/'));
  }
  return "deployments";
}



struct TraceRow {
  double t;
  cv::Point3d truth, est, target;
  double true_err, est_err;
};

std::vector<TraceRow> read_trace(const std::string& path) {
  std::vector<TraceRow> rows;
  std::ifstream f(path);
  std::string line;
  std::getline(f, line);  // header
  while (std::getline(f, line)) {
    std::vector<double> v;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) v.push_back(std::strtod(cell.c_str(), nullptr));
    if (v.size() < 12) continue;
    rows.push_back({v[0], {v[1], v[2], v[3]}, {v[4], v[5], v[6]}, {v[7], v[8], v[9]}, v[10], v[11]});
  }
  return rows;
}

// ---- plotting (OpenCV) ----------------------------------------------------------------

struct Axes {
  cv::Rect box;
  double x0, x1, y0, y1;
  cv::Point map(double x, double y) const {
    const double u = (x - x0) / (x1 - x0), v = (y - y0) / (y1 - y0);
    return {box.x + static_cast<int>(std::lround(u * box.width)),
            box.y + box.height - static_cast<int>(std::lround(v * box.height))};
  }
};

void draw_axes(cv::Mat& img, const Axes& a, const std::string& title, const std::string& xl, const std::string& yl,
               double xstep, double ystep) {
  const cv::Scalar grid(225, 225, 225), ink(40, 40, 40);
  for (double x = std::ceil(a.x0 / xstep) * xstep; x <= a.x1 + 1e-9; x += xstep) {
    cv::line(img, a.map(x, a.y0), a.map(x, a.y1), grid, 1);
    cv::putText(img, fmt::format("{:g}", x), a.map(x, a.y0) + cv::Point(-12, 18), cv::FONT_HERSHEY_SIMPLEX, 0.4, ink, 1,
                cv::LINE_AA);
  }
  for (double y = std::ceil(a.y0 / ystep) * ystep; y <= a.y1 + 1e-9; y += ystep) {
    cv::line(img, a.map(a.x0, y), a.map(a.x1, y), grid, 1);
    cv::putText(img, fmt::format("{:g}", y), a.map(a.x0, y) + cv::Point(-40, 4), cv::FONT_HERSHEY_SIMPLEX, 0.4, ink, 1,
                cv::LINE_AA);
  }
  cv::rectangle(img, a.box, ink, 1);
  cv::putText(img, title, cv::Point(a.box.x, a.box.y - 10), cv::FONT_HERSHEY_SIMPLEX, 0.55, ink, 1, cv::LINE_AA);
  cv::putText(img, xl, cv::Point(a.box.x + a.box.width / 2 - 30, a.box.y + a.box.height + 38),
              cv::FONT_HERSHEY_SIMPLEX, 0.45, ink, 1, cv::LINE_AA);
  cv::putText(img, yl, cv::Point(a.box.x - 55, a.box.y - 10 + 0 * a.box.height), cv::FONT_HERSHEY_SIMPLEX, 0.45, ink,
              1, cv::LINE_AA);
}

void polyline(cv::Mat& img, const Axes& a, const std::vector<cv::Point2d>& pts, const cv::Scalar& c, int thick,
              bool dashed = false) {
  std::vector<cv::Point> seg;
  auto flush = [&] {
    if (seg.size() >= 2) cv::polylines(img, seg, false, c, thick, cv::LINE_AA);
    seg.clear();
  };
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (!std::isfinite(pts[i].x) || !std::isfinite(pts[i].y)) {
      flush();
      continue;
    }
    seg.push_back(a.map(pts[i].x, pts[i].y));
    if (dashed && seg.size() == 2) flush();
  }
  flush();
}

std::vector<cv::Point2d> dashes(cv::Point2d p, cv::Point2d q, int n) {
  std::vector<cv::Point2d> out;
  for (int i = 0; i <= n; ++i) out.push_back(p + (q - p) * (static_cast<double>(i) / n));
  return out;
}

cv::Scalar colour(int i) {
  static const cv::Scalar k[] = {{180, 119, 31}, {14, 127, 255}, {44, 160, 44},  {40, 39, 214},  {189, 103, 148},
                                 {75, 86, 140},  {194, 119, 227}, {127, 127, 127}, {34, 189, 188}, {207, 190, 23}};
  return k[i % 10];
}

bool write_figure(const std::vector<RunResult>& runs, const std::string& path, const std::string& title) {
  const int W = 1500, H = 560;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  double zmax = 0, lat = 10, tmax = 1, emax = 2;
  std::vector<std::vector<TraceRow>> traces;
  for (const auto& r : runs) {
    traces.push_back(read_trace(r.trace));
    zmax = std::max(zmax, r.trial.target_mm[2] + 10);
    lat = std::max({lat, std::abs(r.trial.target_mm[0]) + 5, std::abs(r.trial.target_mm[1]) + 5});
    for (const auto& row : traces.back()) {
      if (std::isfinite(row.truth.x)) lat = std::max({lat, std::abs(row.truth.x) * 1e3 + 2, std::abs(row.truth.y) * 1e3 + 2});
      tmax = std::max(tmax, row.t - traces.back().front().t);
      if (std::isfinite(row.true_err)) emax = std::max(emax, row.true_err * 1e3);
    }
  }
  lat = std::ceil(lat / 10) * 10;
  emax = std::min(std::ceil(emax / 10) * 10, 200.0);
  const Axes xz{cv::Rect(80, 50, 420, 420), 0, zmax, -lat, lat};
  const Axes yz{cv::Rect(580, 50, 420, 420), 0, zmax, -lat, lat};
  const Axes et{cv::Rect(1080, 50, 380, 420), 0, tmax, 0, emax};
  cv::putText(img, title, cv::Point(80, 22), cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  draw_axes(img, xz, "x-z projection (task frame)", "z (mm)", "x (mm)", 20, 10);
  draw_axes(img, yz, "y-z projection (task frame)", "z (mm)", "y (mm)", 20, 10);
  draw_axes(img, et, "true tip error |p - p_d| over time", "t (s)", "mm", tmax > 100 ? 50 : 10, emax > 50 ? 20 : 5);
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const auto& tr = traces[i];
    const auto c = colour(static_cast<int>(i));
    const auto& tg = runs[i].trial.target_mm;
    // planned straight line entry -> target (dashed), target marker
    for (int proj = 0; proj < 2; ++proj) {
      const Axes& a = proj == 0 ? xz : yz;
      const double lateral = proj == 0 ? tg[0] : tg[1];
      polyline(img, a, dashes({0, 0}, {tg[2], lateral}, 40), cv::Scalar(150, 150, 150), 1, true);
      cv::drawMarker(img, a.map(tg[2], lateral), c, cv::MARKER_CROSS, 12, 2);
      std::vector<cv::Point2d> truth, est;
      for (const auto& row : tr) {
        truth.emplace_back(row.truth.z * 1e3, (proj == 0 ? row.truth.x : row.truth.y) * 1e3);
        est.emplace_back(row.est.z * 1e3, (proj == 0 ? row.est.x : row.est.y) * 1e3);
      }
      polyline(img, a, truth, c, 2);
      polyline(img, a, est, c, 1, true);
    }
    std::vector<cv::Point2d> err;
    for (const auto& row : tr) err.emplace_back(row.t - tr.front().t, std::min(row.true_err * 1e3, emax));
    if (!tr.empty()) polyline(img, et, err, c, 2);
    cv::putText(img, fmt::format("trial {}", runs[i].trial.number), cv::Point(1090, 70 + 16 * static_cast<int>(i)),
                cv::FONT_HERSHEY_SIMPLEX, 0.42, c, 1, cv::LINE_AA);
  }
  cv::putText(img, "solid: true tip   dashed colour: estimated (EKF)   dashed grey: planned straight line   +: target",
              cv::Point(80, 535), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(60, 60, 60), 1, cv::LINE_AA);
  return cv::imwrite(path, img);
}

std::optional<double> number(const char* s) {
  char* end = nullptr;
  const double v = std::strtod(s, &end);
  if (end == s || *end) return std::nullopt;
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "needle_eval: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    auto real = [&](double lo, double hi) {
      const char* v = value();
      const auto x = number(v);
      if (!x || !(*x >= lo && *x <= hi)) {
        std::fprintf(stderr, "needle_eval: %s %s: expected a number in [%g, %g]\n", a.c_str(), v, lo, hi);
        std::exit(2);
      }
      return *x;
    };
    if (a == "--liver") o.liver = true;
    else if (a == "--rtf") o.rtf = real(0.01, 1000);
    else if (a == "--speed") o.speed = real(1e-5, 0.01);
    else if (a == "--noise") {
      o.noise = value();
      if (o.noise != "spec" && o.noise != "paper") {
        std::fprintf(stderr, "needle_eval: --noise %s: expected spec or paper\n", o.noise.c_str());
        return 2;
      }
    } else if (a == "--out") o.out = value();
    else if (a == "--domain") o.domain = static_cast<int>(real(0, 220));
    else if (a == "--seed") o.seed = static_cast<int>(real(0, 1e9));
    else if (a == "--launcher") o.launcher = value();
    else if (a == "--deployments") o.deployments = value();
    else if (a == "--registration") o.registration = value();
    else if (a == "--clock-mode") o.clock_mode = value();
    else if (a == "--trials") {
      std::stringstream ss(value());
      std::string t;
      while (std::getline(ss, t, ',')) o.trials.push_back(std::atoi(t.c_str()));
    } else if (a == "-h" || a == "--help") {
      usage(stdout);
      return 0;
    } else {
      std::fprintf(stderr, "needle_eval: unknown argument '%s'\n", a.c_str());
      usage(stderr);
      return 2;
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
      deployments_dir(o) + (o.liver ? "/needle_insertion_liver.xml" : "/needle_insertion.xml");
  if (!exists(deployment)) {
    std::fprintf(stderr, "needle_eval: no deployment %s (use --deployments DIR)\n", deployment.c_str());
    return 2;
  }
  const auto launcher = launcher_command(o);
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
