// foam_eval: the blind-FEM experiments of seed 002 (Sanchez et al.), end to end.
//
// For each selected object / material (bar | block, soft | hard):
//   1. calibration: deployments/foam_calibration.xml (bench seed S) writes the material record
//      into --out; the sensing and control runs load it (never the bench's E);
//   2. sensing (§4.1): deployments/foam_sensing.xml at each pose of the seed's protocol (bars:
//      6 poses in the XZ plane, blocks: 3 along Z), --trials trials per pose; trial t runs on
//      bench seed S + t - 1: another foam sample (E drawn with the bench's run-to-run scatter,
//      8 % lognormal) with its own sensor offsets and noise, while the chain keeps the E it
//      calibrated on sample S (the seed identified E once and ran its trials on it);
//      --same-sample: every trial on sample S, only the sensor noise differs (noise_seed = t);
//      per trial the mean absolute error per axis over the last 2 s;
//   3. with --control: deployments/foam_pose_control.xml for the seed's §5.2-5.3 targets (soft
//      bar along X, Z and XZ; hard block along Z) with traces.
// Prints the table in the seed's form (accuracy = mean over trials, precision = SD over
// trials, per axis) beside the seed's numbers, the calibration and control results, and writes
// DIR/foam_eval_sensing.png (box plots per axis, like Fig. 9) and DIR/foam_eval_control.png
// (true and estimated pose against the target over time, like Figs. 10-13).
//
//   foam_eval [--object bar|block|all] [--material soft|hard|all] [--trials N] [--control]
//             [--poses LIST] [--same-sample] [--no-calibration] [--rtf R] [--seed S] [--domain D]
//             [--netft-port P] [--out DIR]
//             [--launcher PATH] [--deployments DIR]
//
// Exit 0 when every run produced a result (success or not), 1 when one did not, 2 on a usage
// error.
#include <limits.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "estimation/material_fit/press_fit.hpp"
#include "models/fem/seed_protocol.hpp"
#include "tools/cli/arg_reader.hpp"
#include "tools/pliant/launch/deployment_process.hpp"
#include "tools/pliant/launch/result_line.hpp"
#include "tools/plotlib/csv_trace.hpp"
#include "tools/plotlib/figure.hpp"
#include <fmt/format.h>

namespace {

struct Options {
  std::vector<std::string> objects = {"bar", "block"};
  std::vector<std::string> materials = {"soft", "hard"};
  int trials = 7;  // the seed's
  bool control = false, calibrate = true, same_sample = false;
  bool press = false, sensing = true;
  std::vector<int> poses;  // 1-based pose numbers to run; empty: all
  int netft_port = 49152;  // RDT UDP; the calibration TCP port is netft_port - 1
  double wall_factor = 3.0;  // wall-time budget per run: wall_factor x sim time + 60 s
  double rtf = 10.0;
  int seed = 1;
  int domain = 93;
  std::string out = "foam_eval_out";
  std::string launcher, deployments;
};

/// The seed's Fig. 9 figures (digest §5): accuracy (mean error) and precision (spread) per
/// axis, cm; NaN where the paper gives none.
struct SeedRow {
  double acc_x, acc_z, prec_x, prec_z;
};
SeedRow seed_row(const std::string& object, const std::string& material) {
  const double n = std::nan("");
  if (object == "bar") return material == "hard" ? SeedRow{1.6, 2.0, 0.8, 0.3} : SeedRow{0.8, 2.0, 0.4, 0.6};
  return material == "hard" ? SeedRow{n, 3.8, n, 0.1} : SeedRow{n, 2.25, n, 0.1};
}

/// Sensing poses (x, z), object frame, mm: the table the deployment's pose:=K selects
/// (models/fem/seed_protocol.hpp; every pose has y = 0).
std::vector<std::array<double, 2>> poses(const std::string& object) {
  std::vector<std::array<double, 2>> out;
  for (const auto& p : pliant::fem::seed_sensing_poses(object)) out.push_back({1e3 * p.x(), 1e3 * p.z()});
  return out;
}

/// Pose-control targets (object frame, mm) of §5.2-5.3: the soft bar along X, Z, XZ; the hard
/// block along Z ("about twice as far").
std::vector<std::array<double, 3>> control_targets(const std::string& object, const std::string& material) {
  if (object == "bar" && material == "soft") return {{30, 0, 0}, {0, 0, 30}, {30, 0, 30}};
  if (object == "block" && material == "hard") return {{0, 0, 20}};
  return {};
}

struct Run {
  std::string what, log, trace;
  double wall_s = 0;
  pliant::launch::ResultLine result;
  double figure(const std::string& n) const {
    const auto it = result.figures.find(n);
    return it == result.figures.end() ? std::nan("") : it->second;
  }
};


class Runner {
 public:
  Runner(const Options& o) : o_(o), launcher_(pliant::launch::launcher_command(o.launcher)), dir_(pliant::launch::find_deployments_dir(o.deployments, "foam_sensing.xml")) {}
  bool all_results() const { return all_; }

  Run run(const std::string& deployment, std::vector<std::string> args, const std::string& tag, double sim_s,
          const std::string& what) {
    Run r;
    r.what = what;
    r.log = fmt::format("{}/launch_{}.log", o_.out, tag);
    std::vector<std::string> cmd = launcher_;
    cmd.push_back(dir_ + "/" + deployment);
    cmd.push_back(fmt::format("domain:={}", o_.domain));
    cmd.push_back(fmt::format("rtf:={:g}", o_.rtf));
    cmd.push_back("material_dir:=" + o_.out);
    cmd.push_back(fmt::format("netft_port:={}", o_.netft_port));
    cmd.push_back(fmt::format("netft_tcp_port:={}", o_.netft_port - 1));
    cmd.insert(cmd.end(), args.begin(), args.end());
    // Lockstep runs go as fast as the bench's truth FEM: the block is ~2x slower than real time.
    const double wall = o_.wall_factor * sim_s + 60.0;
    cmd.insert(cmd.end(), {"--duration", fmt::format("{:g}", wall), "--ready-timeout", "60"});
    std::fprintf(stderr, "%s ...\n", what.c_str());
    pliant::launch::DeploymentProcess p(cmd, r.log);
    const int rc = p.wait(wall + 60.0);
    pliant::launch::clean_shared_memory();
    r.wall_s = p.elapsed_s();
    r.result = p.result();
    if (!r.result.found) {
      all_ = false;
      std::fprintf(stderr, "  no result (launcher exit %d), see %s\n", rc, r.log.c_str());
    } else {
      std::fprintf(stderr, "  %s (%.0f s wall)\n", r.result.line.c_str(), r.wall_s);
    }
    return r;
  }

 private:
  const Options& o_;
  std::vector<std::string> launcher_;
  std::string dir_;
  bool all_ = true;
};

double mean(const std::vector<double>& v) {
  double s = 0;
  int n = 0;
  for (double x : v)
    if (std::isfinite(x)) s += x, ++n;
  return n ? s / n : std::nan("");
}
double sd(const std::vector<double>& v) {
  const double m = mean(v);
  double s = 0;
  int n = 0;
  for (double x : v)
    if (std::isfinite(x)) s += (x - m) * (x - m), ++n;
  return n > 1 ? std::sqrt(s / (n - 1)) : std::nan("");
}
std::vector<double> finite(const std::vector<double>& v) {
  std::vector<double> o;
  for (double x : v)
    if (std::isfinite(x)) o.push_back(x);
  return o;
}

struct Case {
  std::string object, material;
  Run calibration;
  std::vector<double> ex, ey, ez;  // per trial (all poses), mm
  std::vector<std::string> rows;   // per pose: accuracy / precision line
  std::vector<Run> control;
};

bool write_sensing_figure(const std::vector<Case>& cases, const std::string& path) {
  namespace plt = pliant::plot;
  const int n = static_cast<int>(cases.size());
  plt::Figure fig(std::max(500, 420 * n), 460, 1, std::max(1, n));
  fig.title("blind FEM sensing: per-trial mean |error| per axis (seed 002 Fig. 9)")
      .caption("boxes: quartiles, whiskers 1.5 IQR; dashed: the seed's accuracy (Z; X for the bars)");
  bool any = false;
  for (int i = 0; i < n; ++i) {
    const auto& c = cases[i];
    auto& ax = fig.axes(0, i).title(c.object + " " + c.material).y_label("error", "mm");
    std::vector<plt::BoxGroup> g;
    if (!finite(c.ex).empty()) g.push_back({"X", finite(c.ex), plt::palette(0)});
    if (!finite(c.ey).empty()) g.push_back({"Y", finite(c.ey), plt::palette(1)});
    if (!finite(c.ez).empty()) g.push_back({"Z", finite(c.ez), plt::palette(2)});
    if (g.empty()) {
      ax.x_range(0, 1).y_range(0, 1);
      continue;
    }
    any = true;
    ax.boxes(std::move(g));
    const SeedRow s = seed_row(c.object, c.material);
    ax.hline(10.0 * s.acc_z, plt::kGrey, plt::LineStyle::kDashed, "seed Z");
    if (std::isfinite(s.acc_x)) ax.hline(10.0 * s.acc_x, plt::kLightGrey, plt::LineStyle::kDotted, "seed X");
  }
  if (!any) return false;
  try {
    fig.save(path);
  } catch (const plt::PlotError& e) {
    std::fprintf(stderr, "foam_eval: %s\n", e.what());
    return false;
  }
  return true;
}

bool write_control_figure(const std::vector<const Run*>& runs, const std::string& path) {
  namespace plt = pliant::plot;
  if (runs.empty()) return false;
  const int n = static_cast<int>(runs.size());
  plt::Figure fig(1400, std::max(360, 320 * n), n, 3);
  fig.title("blind FEM pose control: displacement of the controlled pose from rest (seed 002 Figs. 10-13)")
      .caption("solid: true (truth mesh)   dashed: estimated (FEM)   dotted: target");
  const char* axis[3] = {"x", "y", "z"};
  bool any = false;
  for (int i = 0; i < n; ++i) {
    pliant::plot::CsvTable t;
    try {
      t = pliant::plot::read_csv_table(runs[i]->trace);
    } catch (const pliant::plot::CsvError& e) {
      std::fprintf(stderr, "foam_eval: no trace for %s: %s\n", runs[i]->what.c_str(), e.what());
      for (int a = 0; a < 3; ++a) fig.axes(i, a).x_range(0, 1).y_range(0, 1);
      continue;
    }
    if (t.rows.empty()) {
      for (int a = 0; a < 3; ++a) fig.axes(i, a).x_range(0, 1).y_range(0, 1);
      continue;
    }
    std::vector<double> time = t.values("t");
    const double t0 = time.front();
    for (double& x : time) x -= t0;
    for (int a = 0; a < 3; ++a) {
      const std::string k = axis[a];
      std::vector<double> tr = t.values("true_" + k, 1e3), es = t.values("est_" + k, 1e3), tg = t.values("target_" + k, 1e3);
      const double r0 = tr.front();  // displacements from the true rest (the grasp instant)
      for (auto* v : {&tr, &es, &tg})
        for (double& x : *v) x -= r0;
      auto& ax = fig.axes(i, a).title(fmt::format("{}: {}", runs[i]->what, k)).x_label("t", "s").y_label(k, "mm");
      plt::Series st{"true", time, tr, plt::palette(0), 2.0};
      plt::Series se{"estimated", time, es, plt::palette(1), 1.2, plt::LineStyle::kDashed};
      plt::Series sg{"target", time, tg, plt::kGrey, 1.0, plt::LineStyle::kDotted};
      st.missing = se.missing = sg.missing = plt::Missing::kGap;
      ax.add(std::move(st)).add(std::move(se)).add(std::move(sg)).legend(a == 0 ? plt::LegendAt::kBottomRight
                                                                                : plt::LegendAt::kNone);
      any = true;
    }
  }
  if (!any) return false;
  try {
    fig.save(path);
  } catch (const plt::PlotError& e) {
    std::fprintf(stderr, "foam_eval: %s\n", e.what());
    return false;
  }
  return true;
}

std::vector<std::string> choice(pliant::cli::ArgReader& args, const std::vector<std::string>& all) {
  const std::string v = args.value();
  if (v == "all") return all;
  if (std::find(all.begin(), all.end(), v) == all.end()) args.fail(args.flag() + " " + v + ": expected one of the values or all");
  return {v};
}

/// The seed's press protocol per foam (bench: `foam_press`, the instrument; here: the material
/// fit's reading of its curve, press_fit.hpp). The cube's truth file is read for the table only.
struct PressRow {
  std::string material;
  pliant::material_fit::PressModuli m;
  double E_true = std::nan("");
  bool ok = false;
};
PressRow run_press(const Options& o, const std::string& material) {
  PressRow row;
  row.material = material;
  char exe[PATH_MAX];
  const ssize_t n = ::readlink("/proc/self/exe", exe, sizeof exe - 1);
  const std::string bin = n > 0 ? std::filesystem::path(std::string(exe, n)).parent_path().string() : ".";
  const std::string csv = fmt::format("{}/press_{}.csv", o.out, material), truth = fmt::format("{}/press_{}_truth.txt", o.out, material);
  const std::string cmd = fmt::format("'{}/foam_press' --material {} --seed {} --out '{}' --truth-out '{}' > '{}/press_{}.log' 2>&1",
                                      bin, material, o.seed, csv, truth, o.out, material);
  std::fprintf(stderr, "press %s ...\n", material.c_str());
  if (std::system(cmd.c_str()) != 0) {
    std::fprintf(stderr, "  foam_press failed, see %s/press_%s.log\n", o.out.c_str(), material.c_str());
    return row;
  }
  try {
    row.m = pliant::material_fit::press_moduli(pliant::material_fit::read_press_csv(csv), 0.1);
    row.ok = true;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "  press fit: %s\n", e.what());
    return row;
  }
  FILE* f = std::fopen(truth.c_str(), "r");
  char line[256];
  while (f && std::fgets(line, sizeof line, f))
    if (std::sscanf(line, "youngs_modulus_pa %lf", &row.E_true) == 1) break;
  if (f) std::fclose(f);
  std::fprintf(stderr, "  %s\n", row.m.report.c_str());
  return row;
}

const char* kUsage =
    "usage: foam_eval [--object bar|block|all] [--material soft|hard|all] [--trials N] [--control]\n"
    "                 [--poses LIST] [--same-sample] [--no-calibration] [--rtf R] [--seed S]\n"
    "                 [--domain D] [--netft-port P] [--out DIR] [--launcher PATH] [--deployments DIR]\n"
    "Runs the seed-002 experiments through pliant launch: the calibration (foam_calibration.xml, its record\n"
    "in DIR, from bench seed S), the sensing poses (foam_sensing.xml: bars 6 poses, blocks 3, N trials each,\n"
    "default 7; trial t on bench seed S+t-1: another foam sample, E scattered, the chain's E from sample S),\n"
    "and with --control the pose-control targets (foam_pose_control.xml:\n"
    "soft bar X, Z, XZ; hard block Z). Prints the tables beside the seed's and writes\n"
    "DIR/foam_eval_sensing.png and DIR/foam_eval_control.png.\n"
    "  --no-calibration  use the records already in DIR (pliant-foam-material-<object>-<material>.txt)\n"
    "  --wall-factor F   wall budget per run: F x its sim time + 60 s (default 3; a loaded host needs more\n"
    "                    for the block, whose truth runs below real time)\n"
    "  --press           also the seed's press protocol on a cube of each foam (foam_press + press_fit)\n"
    "  --no-sensing      skip the sensing poses (e.g. --press --no-calibration --no-sensing)\n"
    "  --poses LIST      only these poses, 1-based, comma-separated (bar 1..6, block 1..3)\n"
    "  --same-sample     every trial on bench seed S (only the sensor noise differs: noise_seed = t)\n"
    "  --netft-port P    Net F/T RDT UDP port of every run (calibration TCP: P - 1; default 49152)\n"
    "  --rtf R           real-time factor target (lockstep: the bench's FEM is the limit; default 10)\n"
    "  --domain D        DDS domain of every run (one run at a time; default 93)\n";

}  // namespace

int main(int argc, char** argv) {
  Options o;
  pliant::cli::ArgReader args(argc, argv, "foam_eval", kUsage);
  while (args.next()) {
    if (args.is("--object")) o.objects = choice(args, {"bar", "block"});
    else if (args.is("--material")) o.materials = choice(args, {"soft", "hard"});
    else if (args.is("--trials")) o.trials = static_cast<int>(args.integer(1, 100));
    else if (args.is("--control")) o.control = true;
    else if (args.is("--no-calibration")) o.calibrate = false;
    else if (args.is("--same-sample")) o.same_sample = true;
    else if (args.is("--press")) o.press = true;
    else if (args.is("--wall-factor")) o.wall_factor = args.number(1.0, 1000.0);
    else if (args.is("--no-sensing")) o.sensing = false;
    else if (args.is("--netft-port")) o.netft_port = static_cast<int>(args.integer(2, 65535));
    else if (args.is("--poses")) {
      const std::string v = args.value();
      std::size_t i = 0;
      while (i < v.size()) {
        const std::size_t j = v.find(',', i);
        const std::string item = v.substr(i, j == std::string::npos ? std::string::npos : j - i);
        char* end = nullptr;
        const long n = std::strtol(item.c_str(), &end, 10);
        if (item.empty() || *end != '\0' || n < 1 || n > 6) args.fail("--poses " + v + ": expected pose numbers 1..6, comma-separated");
        o.poses.push_back(static_cast<int>(n));
        if (j == std::string::npos) break;
        i = j + 1;
      }
    }
    else if (args.is("--rtf")) o.rtf = args.number(0.01, 1000);
    else if (args.is("--seed")) o.seed = static_cast<int>(args.integer(0, 1'000'000'000));
    else if (args.is("--domain")) o.domain = static_cast<int>(args.integer(0, 232));
    else if (args.is("--out")) o.out = args.value();
    else if (args.is("--launcher")) o.launcher = args.value();
    else if (args.is("--deployments")) o.deployments = args.value();
    else if (args.is("-h") || args.is("--help")) {
      std::fputs(kUsage, stdout);
      return 0;
    } else {
      args.unknown();
    }
  }
  ::mkdir(o.out.c_str(), 0755);
  {
    char buf[PATH_MAX];
    if (::realpath(o.out.c_str(), buf)) o.out = buf;  // the deployments get absolute paths
  }
  if (!std::filesystem::exists(pliant::launch::find_deployments_dir(o.deployments, "foam_sensing.xml") + "/foam_sensing.xml")) {
    std::fprintf(stderr, "foam_eval: no foam_sensing.xml in %s (use --deployments DIR)\n", pliant::launch::find_deployments_dir(o.deployments, "foam_sensing.xml").c_str());
    return 2;
  }
  Runner runner(o);
  std::vector<Case> cases;
  for (const auto& object : o.objects)
    for (const auto& material : o.materials) {
      Case c;
      c.object = object;
      c.material = material;
      const std::vector<std::string> common = {"object:=" + object, "material:=" + material,
                                               fmt::format("seed:={}", o.seed)};
      if (o.calibrate) {
        // The run's length is its scorer's deadline (no fitted material by then: failure), and
        // the wall budget follows from it as for every run: the fit runs in wall time while
        // the lockstep goes on without it, so a budget from the probing schedule alone (40 s)
        // cut the block's calibration off before its fit answered.
        constexpr double kCalibrationDeadline = 120.0;  // s sim, foam_calibration.xml's default
        std::vector<std::string> args = common;
        args.push_back(fmt::format("duration:={:g}", kCalibrationDeadline));
        c.calibration = runner.run("foam_calibration.xml", args, fmt::format("cal_{}_{}", object, material),
                                   kCalibrationDeadline, fmt::format("calibration {} {}", object, material));
      }
      for (std::size_t p = 0; o.sensing && p < poses(object).size(); ++p) {
        if (!o.poses.empty() && std::find(o.poses.begin(), o.poses.end(), static_cast<int>(p + 1)) == o.poses.end())
          continue;
        const auto pose = poses(object)[p];
        std::vector<double> px, py, pz;
        for (int t = 1; t <= o.trials; ++t) {
          std::vector<std::string> a = {"object:=" + object, "material:=" + material, fmt::format("pose:={}", p + 1)};
          if (o.same_sample) {
            a.push_back(fmt::format("seed:={}", o.seed));
            a.push_back(fmt::format("noise_seed:={}", t));
          } else {
            a.push_back(fmt::format("seed:={}", o.seed + t - 1));  // another foam sample: E scattered
          }
          const Run r = runner.run("foam_sensing.xml", a, fmt::format("sense_{}_{}_{}_{}", object, material, p, t), 24.0,
                                   fmt::format("sensing {} {} pose {} ({:g}, {:g}) mm trial {}", object, material, p + 1,
                                               pose[0], pose[1], t));
          px.push_back(r.figure("error_x_mm"));
          py.push_back(r.figure("error_y_mm"));
          pz.push_back(r.figure("error_z_mm"));
        }
        c.ex.insert(c.ex.end(), px.begin(), px.end());
        c.ey.insert(c.ey.end(), py.begin(), py.end());
        c.ez.insert(c.ez.end(), pz.begin(), pz.end());
        c.rows.push_back(fmt::format("{:<6} {:<5} pose {} ({:>4g}, {:>4g}) mm | {:>2} runs | acc {:6.1f} {:6.1f} {:6.1f} | SD {:6.1f} {:6.1f} {:6.1f}",
                                     object, material, p + 1, pose[0], pose[1], finite(pz).size(), mean(px), mean(py),
                                     mean(pz), sd(px), sd(py), sd(pz)));
      }
      if (o.control)
        for (const auto& tg : control_targets(object, material)) {
          auto a = common;
          const std::string tag = fmt::format("control_{}_{}_{:g}_{:g}_{:g}", object, material, tg[0], tg[1], tg[2]);
          const std::string trace = fmt::format("{}/trace_{}.csv", o.out, tag);
          a.push_back(fmt::format("target:={:g} {:g} {:g}", tg[0], tg[1], tg[2]));
          a.push_back("trace_file:=" + trace);
          Run r = runner.run("foam_pose_control.xml", a, tag, 40.0,
                         fmt::format("control {} {} ({:g}, {:g}, {:g}) mm", object, material, tg[0], tg[1], tg[2]));
          r.trace = trace;
          c.control.push_back(std::move(r));
        }
      cases.push_back(std::move(c));
    }

  std::vector<PressRow> press_rows;
  if (o.press)
    for (const auto& material : o.materials) press_rows.push_back(run_press(o, material));
  if (!press_rows.empty()) {
    std::printf("\nPress (seed 002 §4: 100 mm cube, 36 mm, release to 4 mm, 44 mm at 120 mm/min; bench seed %d)\n", o.seed);
    std::printf("%-5s %9s %9s %9s %9s | %-17s | %10s %10s\n", "foam", "load Pa", "unload Pa", "reload Pa", "secant Pa",
                "E range Pa", "Table 2 Pa", "cube true");
    for (const auto& r : press_rows)
      std::printf("%-5s %9.0f %9.0f %9.0f %9.0f | %7.0f .. %7.0f | %10.0f %10.0f\n", r.material.c_str(), r.m.load,
                  r.m.unload, r.m.reload, r.m.secant, r.m.min, r.m.max, r.material == "soft" ? 9000.0 : 18500.0,
                  r.E_true);
  }
  std::printf("\nCalibration (foam_calibration.xml, bench seed %d)\n", o.seed);
  std::printf("%-6s %-5s %10s %8s %10s %8s %9s\n", "object", "foam", "E fit Pa", "SE Pa", "E true Pa", "error %",
              "resid N");
  for (const auto& c : cases)
    std::printf("%-6s %-5s %10.0f %8.0f %10.0f %+8.1f %9.4f\n", c.object.c_str(), c.material.c_str(),
                c.calibration.figure("E_fit_Pa"), c.calibration.figure("E_se_Pa"),
                c.calibration.figure("E_true_small_strain_Pa"), c.calibration.figure("E_error_pct"),
                c.calibration.figure("residual_N"));
  // --no-sensing: no sensing table (it would print nan for every row).
  if (o.sensing) {
    std::printf("\nSensing (seed 002 §4.1, %d trial(s) per pose; per trial the mean |error| over the last 2 s)\n",
                o.trials);
    std::printf("%-6s %-5s %5s | %-23s | %-23s | %-8s | %-23s\n", "object", "foam", "runs", "accuracy mm (X Y Z)",
                "precision SD mm (X Y Z)", "max mm", "seed: accuracy / prec. cm");
    for (const auto& c : cases) {
      const SeedRow s = seed_row(c.object, c.material);
      double mx = 0;
      for (const auto* v : {&c.ex, &c.ey, &c.ez})
        for (double x : *v)
          if (std::isfinite(x)) mx = std::max(mx, x);
      std::printf("%-6s %-5s %5zu | %7.1f %7.1f %7.1f | %7.1f %7.1f %7.1f | %8.1f | X %4.2g / %4.2g  Z %4.3g / %4.2g\n",
                  c.object.c_str(), c.material.c_str(), finite(c.ez).size(), mean(c.ex), mean(c.ey), mean(c.ez), sd(c.ex),
                  sd(c.ey), sd(c.ez), mx, s.acc_x, s.prec_x, s.acc_z, s.prec_z);
    }
    std::printf("goal (issue 15): soft bar <= 5 mm mean per axis\n");
    std::printf("\nPer pose (accuracy = mean |error|, precision = SD over the trials, mm, X Y Z)\n");
    for (const auto& c : cases)
      for (const auto& row : c.rows) std::printf("%s\n", row.c_str());
  }
  std::vector<const Run*> control_runs;
  for (const auto& c : cases)
    for (const auto& r : c.control) control_runs.push_back(&r);
  if (!control_runs.empty()) {
    std::printf("\nPose control (seed 002 §5.2-5.3; goal: final true error <= 5 mm, settling <= 20 s)\n");
    std::printf("%-36s %9s %9s %10s %9s %8s\n", "run", "final mm", "settle s", "overshoot", "est mm", "success");
    for (const auto* r : control_runs)
      std::printf("%-36s %9.1f %9.1f %10.1f %9.1f %8s\n", r->what.c_str(), r->figure("final_error_mm"),
                  r->figure("settling_s"), r->figure("overshoot_mm"), r->figure("est_error_mm"),
                  !r->result.found ? "-" : r->result.success ? "yes" : "no");
  }
  const std::string png = o.out + "/foam_eval_sensing.png";
  if (o.sensing && write_sensing_figure(cases, png)) std::printf("figure: %s\n", png.c_str());
  if (!control_runs.empty()) {
    const std::string cpng = o.out + "/foam_eval_control.png";
    if (write_control_figure(control_runs, cpng)) std::printf("figure: %s\n", cpng.c_str());
  }
  return runner.all_results() ? 0 : 1;
}
