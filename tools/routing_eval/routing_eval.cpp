// routing_eval: the cable-routing bundle's evaluation (docs/cable_routing.md, "Measured").
//
//   routing_eval [--scenarios A-B] [--random N] [--random-first S] [--rtf R] [--domain D]
//                [--out DIR] [--launcher PATH] [--deployments DIR] [--duration S]
//                [--extra "arg:=value ..."] [--figures all|scenarios|none]
//       Runs deployments/cable_routing.xml for scenarios A..B (default 1-8) and N random ones
//       (default 20, seeds S..S+N-1, default S = 1) through `pliant launch`, one after the
//       other, prints one row per run (like seed Figs. 6.17 / 6.20: success, contacts made,
//       manipulation time, true wrap and its error per contact, ACMI nominal -> after, OMPL
//       planning time, re-plans, held frames) and a summary (successes, wrap errors,
//       planning p95 per contact), and writes DIR/summary.csv, DIR/routing_<run>.png (pins,
//       planned paths of M, the true cable before and after; like Figs. 6.18 / 6.19 / 6.21)
//       and DIR/routing_summary.png (time per run, ACMI nominal vs after).
//   routing_eval plot --scene FILE --out PNG [--title T]
//       The figure of one run from routing_metrics' scene_file.
// Exit 0 when every run produced a result, 1 when one did not, 2 on a usage error.
#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "planning/cable_routing/layout.hpp"
#include "tools/cli/arg_reader.hpp"
#include "tools/pliant/launch/deployment_process.hpp"
#include "tools/pliant/launch/result_line.hpp"
#include "tools/plotlib/csv_trace.hpp"
#include "tools/plotlib/figure.hpp"

namespace {

namespace plt = pliant::plot;

struct Options {
  int scen_first = 1, scen_last = 8;
  int random = 20, random_first = 1;
  std::string rtf = "2";
  int domain = 74;
  std::string out = "/tmp/routing_eval";
  std::vector<std::string> launcher;
  std::string deployments;
  double duration = 240.0;
  std::string extra;
  std::string figures = "all";
};

struct Run {
  std::string tag;   // "3" or "r7"
  std::string args;  // scenario:=... [seed:=...]
  bool is_random = false;
  pliant::launch::ResultLine r;
  double wall_s = 0.0;
};

double fig(const Run& run, const std::string& name) {
  auto it = run.r.figures.find(name);
  return it == run.r.figures.end() ? NAN : it->second;
}

double percentile(std::vector<double> v, double p) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const double k = p * static_cast<double>(v.size() - 1);
  const std::size_t i = static_cast<std::size_t>(std::floor(k));
  const double f = k - static_cast<double>(i);
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

// ---- figures ---------------------------------------------------------------------------------

/// One run: pins (circles), M's planned paths (one colour per plan revision), the true cable
/// before (dashed) and after (solid), F's clamp (square) — from routing_metrics' scene_file.
bool draw_scene(const std::string& scene, const std::string& out, const std::string& title) {
  try {
    const auto rows = plt::read_labelled_rows(scene);
    if (!rows.first_drop.empty()) fmt::print(stderr, "plot: dropped rows, the first: {}\n", rows.first_drop);
    plt::Figure figure(1000, 800);
    figure.title(title);
    auto& ax = figure.axes()
                   .title("bench plane (true cable; planned paths of M)")
                   .x_label("x", "m")
                   .y_label("y", "m")
                   .equal_aspect()
                   .legend(plt::LegendAt::kTopLeft);
    bool pin_named = false, have_before = false;
    std::map<int, bool> rev_named;
    for (const auto& r : rows.rows)
      if (r.label == "cable_before") have_before = true;
    for (const auto& r : rows.rows) {
      const auto& v = r.values;
      if (r.label == "pin" && v.size() >= 4) {
        std::vector<double> x, y;
        for (int k = 0; k <= 48; ++k) {
          x.push_back(v[1] + v[3] * std::cos(2 * M_PI * k / 48));
          y.push_back(v[2] + v[3] * std::sin(2 * M_PI * k / 48));
        }
        ax.line(pin_named ? "" : "pins", x, y, plt::kBlack, plt::LineStyle::kSolid, 2.0);
        ax.scatter("", {v[1]}, {v[2]}, plt::kBlack, plt::Marker::kDot);
        pin_named = true;
      } else if (r.label == "path" && v.size() >= 7) {
        // rev, index, kind, contact, then x y theta per pose
        const int rev = static_cast<int>(v[0]);
        std::vector<double> x, y;
        for (std::size_t i = 4; i + 2 < v.size(); i += 3) {
          x.push_back(v[i]);
          y.push_back(v[i + 1]);
        }
        const std::string label = rev_named[rev] ? "" : fmt::format("M path, plan {}", rev);
        rev_named[rev] = true;
        ax.line(label, x, y, plt::palette(static_cast<std::size_t>(1 + rev)), plt::LineStyle::kSolid, 1.2);
      } else if ((r.label == "cable_before" || (r.label == "cable_start" && !have_before) ||
                  r.label == "cable_after") &&
                 v.size() >= 5) {
        std::vector<double> x, y;
        for (std::size_t i = 1; i + 1 < v.size(); i += 2) {
          x.push_back(v[i]);
          y.push_back(v[i + 1]);
        }
        const bool after = r.label == "cable_after";
        if (!after) ax.scatter("F", {x.front()}, {y.front()}, plt::kGrey, plt::Marker::kSquare);
        ax.line(after ? "cable after" : "cable before", x, y, after ? plt::palette(3) : plt::kGrey,
                after ? plt::LineStyle::kSolid : plt::LineStyle::kDashed, after ? 2.5 : 1.5);
      }
    }
    figure.save(out);
  } catch (const std::runtime_error& e) {  // CsvError, PlotError
    fmt::print(stderr, "plot {}: {}\n", scene, e.what());
    return false;
  }
  fmt::print("wrote {}\n", out);
  return true;
}

/// The summary: manipulation time per run (Fig. 6.17) and ACMI nominal vs after (Fig. 6.20).
void draw_summary(const std::vector<Run>& runs, const std::string& out) {
  try {
    plt::Figure figure(1600, 700, 1, 2);
    figure.title(fmt::format("cable routing: {} runs", runs.size()));
    std::vector<double> xs_ok, t_ok, xs_bad, t_bad;
    std::vector<double> an, aa;
    for (std::size_t i = 0; i < runs.size(); ++i) {
      const Run& r = runs[i];
      if (!r.r.found) continue;
      (r.r.success ? xs_ok : xs_bad).push_back(static_cast<double>(i + 1));
      (r.r.success ? t_ok : t_bad).push_back(fig(r, "manipulation_time_s"));
      for (int k = 1; k <= 3; ++k) {
        const double n = fig(r, fmt::format("acmi_nominal_{}", k)), a = fig(r, fmt::format("acmi_after_{}", k));
        if (std::isfinite(n) && std::isfinite(a)) {
          an.push_back(n * 180 / M_PI);
          aa.push_back(a * 180 / M_PI);
        }
      }
    }
    auto& left = figure.axes(0, 0)
                     .title("manipulation time (sim) per run: scenarios 1-8, then random")
                     .x_label("run")
                     .y_label("time", "s")
                     .legend(plt::LegendAt::kTopLeft);
    if (!xs_ok.empty()) left.scatter("success", xs_ok, t_ok, plt::palette(2), plt::Marker::kCircle);
    if (!xs_bad.empty()) left.scatter("failure", xs_bad, t_bad, plt::palette(3), plt::Marker::kCross);
    auto& right = figure.axes(0, 1)
                      .title("ACMI per contact: nominal vs after manipulation")
                      .x_label("ACMI nominal", "deg")
                      .y_label("ACMI after", "deg")
                      .legend(plt::LegendAt::kTopLeft);
    if (!an.empty()) {
      const double lo = std::min(*std::min_element(an.begin(), an.end()), *std::min_element(aa.begin(), aa.end()));
      const double hi = std::max(*std::max_element(an.begin(), an.end()), *std::max_element(aa.begin(), aa.end()));
      right.line("equal", {lo, hi}, {lo, hi}, plt::kGrey, plt::LineStyle::kDashed, 1.0);
      right.scatter("contacts", an, aa, plt::palette(0), plt::Marker::kCircle);
    }
    figure.save(out);
    fmt::print("wrote {}\n", out);
  } catch (const std::runtime_error& e) {
    fmt::print(stderr, "summary plot: {}\n", e.what());
  }
}

// ---- runs ------------------------------------------------------------------------------------

void run_one(const Options& o, Run* run) {
  const std::string scene = fmt::format("{}/scene_{}.csv", o.out, run->tag);
  const std::string log = fmt::format("{}/log_{}.txt", o.out, run->tag);
  std::vector<std::string> cmd = o.launcher;
  cmd.push_back(o.deployments + "/cable_routing.xml");
  std::istringstream words(run->args + " " + o.extra);
  for (std::string w; words >> w;) cmd.push_back(w);
  cmd.insert(cmd.end(), {fmt::format("domain:={}", o.domain), "rtf:=" + o.rtf, "scene_file:=" + scene, "--duration",
                         fmt::format("{}", o.duration)});
  try {
    pliant::launch::DeploymentProcess p(cmd, log);
    p.wait(o.duration + 60.0);
    run->wall_s = p.elapsed_s();
  } catch (const std::exception& e) {
    fmt::print(stderr, "{}: {}\n", run->tag, e.what());
  }
  pliant::launch::clean_shared_memory();
  run->r = pliant::launch::parse_result_file(log);
}

void print_header() {
  fmt::print("{:>5} {:>4} {:>7} {:>7} {:>27} {:>24} {:>30} {:>8} {:>4} {:>5} {:>6}\n", "run", "ok", "contact",
             "time s", "true wrap deg", "wrap error deg", "ACMI deg nominal -> after", "plan ms", "repl", "held",
             "wall s");
}

void print_row(const Run& run) {
  if (!run.r.found) {
    fmt::print("{:>5} no result\n", run.tag);
    return;
  }
  const int n = static_cast<int>(fig(run, "contacts"));
  std::string wraps, errs, acmi;
  for (int k = 1; k <= n; ++k) {
    wraps += fmt::format("{:7.1f}", fig(run, fmt::format("wrap_angle_deg_{}", k)));
    errs += fmt::format("{:+7.1f}", fig(run, fmt::format("wrap_error_deg_{}", k)));
    acmi += fmt::format(" {:.0f}->{:.0f}", fig(run, fmt::format("acmi_nominal_{}", k)) * 180 / M_PI,
                        fig(run, fmt::format("acmi_after_{}", k)) * 180 / M_PI);
  }
  fmt::print("{:>5} {:>4} {:>3.0f}/{:<3d} {:>7.1f} {:>27} {:>24} {:>30} {:>8.0f} {:>4.0f} {:>5.0f} {:>6.1f}\n", run.tag,
             run.r.success ? "yes" : "NO", fig(run, "contacts_made"), n, fig(run, "manipulation_time_s"), wraps, errs,
             acmi, fig(run, "planning_ms"), fig(run, "replans"), fig(run, "held_frames"), run.wall_s);
  std::fflush(stdout);
}

int evaluate(const Options& o) {
  ::mkdir(o.out.c_str(), 0755);
  std::vector<Run> runs;
  for (int s = o.scen_first; s <= o.scen_last; ++s) {
    Run r;
    r.tag = std::to_string(s);
    r.args = fmt::format("scenario:={}", s);
    runs.push_back(r);
  }
  for (int k = 0; k < o.random; ++k) {
    Run r;
    r.tag = fmt::format("r{}", o.random_first + k);
    // The layout the bench draws from this seed (the one shared draw, layout.hpp): printed,
    // and its pin count given to the localizer (expected_pins) instead of "any number".
    const auto l = pliant::planning::routing::draw_random_layout(static_cast<std::uint64_t>(o.random_first + k));
    if (l.ok) {
      fmt::print("r{}: pins {}; task {}; start: active {:.3f} m, M at ({:.3f}, {:.3f})\n", o.random_first + k,
                 pliant::planning::routing::format_pins(l.pins), pliant::planning::routing::format_task(l.task),
                 l.start_length, l.m_start.x, l.m_start.y);
      r.args = fmt::format("scenario:=random seed:={} expected_pins:={}", o.random_first + k, l.pins.size());
    } else {
      fmt::print("r{}: {}\n", o.random_first + k, l.why);
      r.args = fmt::format("scenario:=random seed:={}", o.random_first + k);
    }
    r.is_random = true;
    runs.push_back(r);
  }
  plt::CsvWriter csv(o.out + "/summary.csv",
                     {"run", "random", "success", "contacts_made", "contacts", "manipulation_time_s", "max_wrap_error_deg",
                      "wrap_error_deg_1", "wrap_error_deg_2", "wrap_error_deg_3", "acmi_nominal_1", "acmi_after_1",
                      "planning_ms", "planning_ms_max", "replans", "held_frames", "wall_s"},
                     6, /*flush_rows=*/true);
  print_header();
  int index = 0;
  for (Run& run : runs) {
    ++index;
    run_one(o, &run);
    print_row(run);
    csv.row({static_cast<double>(index), run.is_random ? 1.0 : 0.0, run.r.found ? (run.r.success ? 1.0 : 0.0) : NAN,
             fig(run, "contacts_made"), fig(run, "contacts"), fig(run, "manipulation_time_s"),
             fig(run, "max_wrap_error_deg"), fig(run, "wrap_error_deg_1"), fig(run, "wrap_error_deg_2"),
             fig(run, "wrap_error_deg_3"), fig(run, "acmi_nominal_1"), fig(run, "acmi_after_1"), fig(run, "planning_ms"),
             fig(run, "planning_ms_max"), fig(run, "replans"), fig(run, "held_frames"), run.wall_s});
    const bool want = o.figures == "all" || (o.figures == "scenarios" && !run.is_random);
    if (want && run.r.found)
      draw_scene(fmt::format("{}/scene_{}.csv", o.out, run.tag), fmt::format("{}/routing_{}.png", o.out, run.tag),
                 fmt::format("cable routing {}{}: {} ({:.0f}/{:.0f} contacts, max wrap error {:.1f} deg, {:.1f} s)",
                             run.is_random ? "random seed " : "scenario ", run.is_random ? run.tag.substr(1) : run.tag,
                             run.r.success ? "success" : "FAILURE", fig(run, "contacts_made"), fig(run, "contacts"),
                             fig(run, "max_wrap_error_deg"), fig(run, "manipulation_time_s")));
  }
  // Summary.
  int scen_ok = 0, scen_n = 0, rnd_ok = 0, rnd_n = 0, missing = 0;
  std::vector<double> errs, per_contact_ms, times;
  for (const Run& r : runs) {
    if (!r.r.found) {
      ++missing;
      continue;
    }
    (r.is_random ? rnd_n : scen_n)++;
    if (r.r.success) (r.is_random ? rnd_ok : scen_ok)++;
    const int n = static_cast<int>(fig(r, "contacts"));
    for (int k = 1; k <= n; ++k) errs.push_back(std::abs(fig(r, fmt::format("wrap_error_deg_{}", k))));
    const double plans = fig(r, "plans");
    if (n > 0 && plans > 0) per_contact_ms.push_back(fig(r, "planning_ms") / (n + fig(r, "replans")));
    times.push_back(fig(r, "manipulation_time_s"));
  }
  fmt::print("scenarios: {}/{} succeeded; random: {}/{} succeeded ({:.0f} %); {} runs without result\n", scen_ok,
             scen_n, rnd_ok, rnd_n, rnd_n ? 100.0 * rnd_ok / rnd_n : NAN, missing);
  fmt::print("|wrap error| over every contact: median {:.1f} deg, p95 {:.1f}, max {:.1f}; manipulation time median "
             "{:.1f} s, max {:.1f}; OMPL planning per contact: median {:.0f} ms, p95 {:.0f} ms\n",
             percentile(errs, 0.5), percentile(errs, 0.95), percentile(errs, 1.0), percentile(times, 0.5),
             percentile(times, 1.0), percentile(per_contact_ms, 0.5), percentile(per_contact_ms, 0.95));
  if (o.figures != "none") draw_summary(runs, o.out + "/routing_summary.png");
  return missing ? 1 : 0;
}

constexpr const char* kUsage =
    "usage: routing_eval [--scenarios A-B] [--random N] [--random-first S] [--rtf R] [--domain D] [--out DIR]\n"
    "                    [--launcher PATH] [--deployments DIR] [--duration S] [--extra \"arg:=value ...\"]\n"
    "                    [--figures all|scenarios|none]\n"
    "       routing_eval plot --scene FILE --out PNG [--title T]\n"
    "exit 0 every run gave a result, 1 one did not, 2 usage error (docs/cable_routing.md)";

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 2 && std::string(argv[1]) == "plot") {
    std::string scene, out = "routing.png", title = "cable routing";
    pliant::cli::ArgReader a(argc - 1, argv + 1, "routing_eval plot", kUsage);
    while (a.next()) {
      if (a.is("--scene")) scene = a.value();
      else if (a.is("--out")) out = a.value();
      else if (a.is("--title")) title = a.value();
      else a.unknown();
    }
    if (scene.empty()) a.fail("plot needs --scene FILE");
    return draw_scene(scene, out, title) ? 0 : 1;
  }
  Options o;
  o.launcher = pliant::launch::launcher_beside_executable();
  const char* src = std::getenv("PLIANT_SOURCE_DIR");
  o.deployments = std::string(src ? src : PLIANT_SOURCE_DIR_FALLBACK) + "/deployments";
  pliant::cli::ArgReader a(argc, argv, "routing_eval", kUsage);
  while (a.next()) {
    if (a.is("--help") || a.is("-h")) {
      std::puts(kUsage);
      return 0;
    } else if (a.is("--scenarios")) {
      const std::string v = a.value();
      if (v == "none") o.scen_first = 1, o.scen_last = 0;
      else if (std::sscanf(v.c_str(), "%d-%d", &o.scen_first, &o.scen_last) == 1) o.scen_last = o.scen_first;
      if (o.scen_first < 1 || o.scen_last > 8) a.fail("--scenarios " + v + ": expected A-B within 1-8, or none");
    } else if (a.is("--random")) o.random = static_cast<int>(a.integer(0, 1000));
    else if (a.is("--random-first")) o.random_first = static_cast<int>(a.integer(0, 1'000'000));
    else if (a.is("--rtf")) o.rtf = fmt::format("{}", a.number(0.01, 100));
    else if (a.is("--domain")) o.domain = static_cast<int>(a.integer(0, 232));
    else if (a.is("--out")) o.out = a.value();
    else if (a.is("--launcher")) o.launcher = {a.value(), "launch"};
    else if (a.is("--deployments")) o.deployments = a.value();
    else if (a.is("--duration")) o.duration = a.number(1, 1e5);
    else if (a.is("--extra")) o.extra = a.value();
    else if (a.is("--figures")) {
      o.figures = a.value();
      if (o.figures != "all" && o.figures != "scenarios" && o.figures != "none")
        a.fail("--figures " + o.figures + ": expected all, scenarios or none");
    } else a.unknown();
  }
  try {
    return evaluate(o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "routing_eval: %s\n", e.what());
    return 1;
  }
}
