// dough_eval: the dough bundle's algorithms in one process, without DDS (the deployment adds
// the wiring): the bench alone against real time (and, `speed`, the whole deployment
// launched: its achieved rtf), and the closed loop (bench + planner + n
// controllers, sample-and-hold at the control rate) for the seed's cases. Prints one line per
// run; `figures` runs set 1 (12/18/24/36 contacts, both targets), task 2 and set 2 (the
// three-fingered pick-and-place, 10 s) and writes PNGs like the seed's Figs. 3.5-3.17. Usage
// (docs/dough.md):
//   dough_eval speed [bench|deployment] [name:=value ...] | loop N target robust plant seconds [planner]
//              | pickplace on|off [robust]
//              | figures DIR [seconds [optimisation|estimation]]
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>

#include "actuation/shape_controller/shape_control.hpp"
#include "hwsim/dough_bench/dough_closed_loop.hpp"
#include "hwsim/dough_bench/dough_pick_place.hpp"
#include "hwsim/dough_bench/dough_sim.hpp"
#include "tools/pliant/launch/deployment_process.hpp"
#include "tools/cli/arg_reader.hpp"
#include "tools/plotlib/figure.hpp"

namespace sc = pliant::shape_controller;
namespace pa = pliant::planar_arm;
namespace cp = pliant::contact_planner;
using pliant::hwsim::DoughMaterial;
using pliant::hwsim::DoughSim;
using pliant::hwsim::DoughSimOptions;

namespace {
double wall() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

double load_average() {
  double l = std::nan("");
  if (FILE* f = std::fopen("/proc/loadavg", "r")) {
    if (std::fscanf(f, "%lf", &l) != 1) l = std::nan("");
    std::fclose(f);
  }
  return l;
}

// DOUGH_EVAL_MESH=zipper|mirror: the rings' triangulation (docs/dough.md, "Mesh handedness");
// unset: the bench's.
pliant::mass_spring::RingTriangulation eval_triangulation(pliant::mass_spring::RingTriangulation fallback) {
  const char* m = std::getenv("DOUGH_EVAL_MESH");
  if (!m) return fallback;
  if (std::string(m) == "zipper") return pliant::mass_spring::RingTriangulation::kZipper;
  if (std::string(m) == "mirror") return pliant::mass_spring::RingTriangulation::kMirror;
  throw std::invalid_argument(std::string("DOUGH_EVAL_MESH: '") + m + "' is neither zipper nor mirror");
}

// The bench's physics alone (36 arms, 10 ms steps, a smooth torque pattern, no DDS) against
// real time: the ">= 20x with 36 arms".
double bench_speed() {
  DoughSimOptions o;
  o.arms = 36;
  o.triangulation = eval_triangulation(o.triangulation);
  DoughSim sim(o);
  const double h = 0.01, T = 30.0;
  const double t0 = wall();
  for (int k = 0; k < std::lround(T / h); ++k) {
    for (int i = 0; i < sim.arms(); ++i) {
      const double th = sim.contact_angle(i);
      const Eigen::Vector2d f = 0.5 * std::cos(2 * th) * sim.contact_position(i).normalized();
      sim.set_torque(i, pa::jacobian(sim.arm(i), sim.joint_positions(i)).transpose() * f);
    }
    sim.step(h);
  }
  const double w = wall() - t0;
  std::printf("bench alone, 36 arms, step %.3f s: %.1f s sim in %.2f s wall = %.1fx real time (%lu Newton failures; load %.1f)\n", h,
              T, w, T / w, sim.counters().newton_failures, load_average());
  return T / w;
}

// CPU seconds (user + system) of a live process, from /proc; NaN once it is gone.
double process_cpu_s(long pid) {
  std::FILE* f = std::fopen(fmt::format("/proc/{}/stat", pid).c_str(), "r");
  if (!f) return std::nan("");
  char buf[4096];
  const std::size_t n = std::fread(buf, 1, sizeof buf - 1, f);
  std::fclose(f);
  buf[n] = 0;
  const char* p = std::strrchr(buf, ')');  // after "pid (comm)"
  unsigned long utime = 0, stime = 0;
  if (!p || std::sscanf(p + 2, "%*c %*d %*d %*d %*d %*d %*u %*u %*u %*u %*u %lu %lu", &utime, &stime) != 2) return std::nan("");
  return static_cast<double>(utime + stime) / static_cast<double>(::sysconf(_SC_CLK_TCK));
}

// The whole deployment: `pliant launch deployments/dough_shape_control.xml contacts:=36
// duration:=10 rtf:=1000` (bench, planner, observer, 36 controllers, scorer; overrides as
// name:=value). rtf:=1000 is a ceiling no run reaches: the lockstep master grants each instant
// as soon as the previous one settled (it restarts its schedule when 100 ms behind), so the
// figure is what the deployment can sustain; >= 5 means its default rtf:=5 is held. At
// rtf:=5 the figure cannot exceed 5 (10 s in 2.01 s at best: 4.97). Achieved rtf = the scored
// sim time (duration) over the wall time from "all N
// components active" (sim time ~0: the bench's start gate opens at its activation) to the
// scorer's task result, read from the launcher's output as it comes; CPU per process over
// the same window from /proc.
double deployment_speed(const std::vector<std::string>& overrides) {
  std::map<std::string, std::string> args{{"contacts", "36"}, {"duration", "10"}, {"rtf", "1000"}};
  const char* dom = std::getenv("PLIANT_DOMAIN");
  args["domain"] = dom ? dom : "204";
  for (const auto& a : overrides) {
    const auto k = a.find(":=");
    if (k == std::string::npos) throw std::invalid_argument("dough_eval speed: '" + a + "' is not name:=value");
    args[a.substr(0, k)] = a.substr(k + 2);
  }
  // DOUGH_EVAL_DEPLOYMENT: another deployment file (a variant to compare in the same session).
  const char* file = std::getenv("DOUGH_EVAL_DEPLOYMENT");
  const std::string deployment =
      file ? file : pliant::launch::find_deployments_dir("", "dough_shape_control.xml") + "/dough_shape_control.xml";
  std::vector<std::string> cmd = pliant::launch::launcher_command("");
  cmd.push_back(deployment);
  for (const auto& [k, v] : args) cmd.push_back(k + ":=" + v);
  const double duration = std::atof(args["duration"].c_str());
  cmd.insert(cmd.end(), {"--duration", fmt::format("{:g}", 120.0 + 20.0 * duration)});
  const char* log_env = std::getenv("DOUGH_EVAL_LOG");
  const std::string log = log_env ? log_env : fmt::format("/tmp/dough_eval_speed_{}.log", ::getpid());
  const double load = load_average();
  pliant::launch::DeploymentProcess run(cmd, log);
  // Follow the log as it grows.
  std::string text;
  std::size_t read = 0;
  auto poll = [&] {
    std::FILE* f = std::fopen(log.c_str(), "r");
    if (!f) return;
    std::fseek(f, static_cast<long>(read), SEEK_SET);
    char buf[65536];
    std::size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) text.append(buf, n), read += n;
    std::fclose(f);
  };
  double active_at = -1, result_at = -1;
  std::map<long, std::pair<std::string, double>> cpu;  // pid -> (instance, CPU s at "active")
  while (!run.poll()) {
    poll();
    const double now = run.elapsed_s();
    if (active_at < 0 && text.find(" components active ") != std::string::npos) {
      active_at = now;
      for (const auto& p : pliant::launch::parse_started_lines(text))
        if (!cpu.count(p.pid)) cpu[p.pid] = {p.instance, process_cpu_s(p.pid)};
    }
    if (active_at >= 0 && text.find("task result from ") != std::string::npos) {
      result_at = now;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  std::vector<std::pair<std::string, double>> used;
  double total = 0;
  for (const auto& [pid, v] : cpu) {
    const double c = process_cpu_s(pid) - v.second;
    std::string who = v.first;
    const auto slash = who.find('/');
    if (slash != std::string::npos) who = "container of " + who.substr(0, slash) + "/...";  // members share the pid
    if (std::isfinite(c)) used.emplace_back(who, c), total += c;
  }
  const int rc = run.wait(60.0);
  pliant::launch::clean_shared_memory();
  const auto result = run.result();
  if (active_at < 0 || result_at < 0 || !result.found) {
    std::printf("whole deployment: no measurement (launcher exit %d; active %s, result %s), see %s\n", rc, active_at >= 0 ? "yes" : "no",
                result_at >= 0 ? "yes" : "no", log.c_str());
    return std::nan("");
  }
  const double w = result_at - active_at, rtf = duration / w;
  std::printf("whole deployment (%s", deployment.c_str());
  for (const auto& [k, v] : args) std::printf(" %s:=%s", k.c_str(), v.c_str());
  std::printf("): all active after %.2f s wall, %.1f s sim in %.2f s wall = rtf %.2f (load %.1f at the start, %.1f at the end); "
              "CPU %.2f s (%.2f s per sim s):",
              active_at, duration, w, rtf, load, load_average(), total, total / duration);
  for (const auto& [who, c] : used) std::printf(" %s %.2f s,", who.c_str(), c);
  std::printf(" result rms_contact_error_mm %.4f; log %s\n", result.figures.count("rms_contact_error_mm") ? result.figures.at("rms_contact_error_mm") : std::nan(""),
              log.c_str());
  return rtf;
}

// `dough_eval speed [bench|deployment] [name:=value ...]`: the two speed figures in
// one run, as ratios to real time, against its goals.
int speed(const std::vector<std::string>& args) {
  std::vector<std::string> overrides;
  bool bench = true, deployment = true;
  for (const auto& a : args) {
    if (a == "bench") deployment = false;
    else if (a == "deployment") bench = false;
    else overrides.push_back(a);
  }
  bool ok = true;
  if (bench) {
    const double b = bench_speed();
    std::printf("goal bench >= 20x real time: %s (%.1fx)\n", b >= 20 ? "met" : "NOT met", b);
    ok &= b >= 20;
  }
  if (deployment) {
    const double d = deployment_speed(overrides);
    std::printf("goal whole deployment rtf >= 5: %s (%.2f)\n", d >= 5 ? "met" : "NOT met", d);
    ok &= d >= 5;
  }
  return ok ? 0 : 1;
}

// One closed-loop run (hwsim::run_closed_loop, dough_closed_loop.hpp) and the case it was.
struct Case : pliant::hwsim::ClosedLoopRun {
  pliant::hwsim::ClosedLoopOptions options;
  std::string plant;  // nominal | perturbed, options.material's name
  double wall_s = 0;
  int n() const { return options.contacts; }
  bool robust() const { return options.controller.robust.enabled; }
  double g_observer() const { return options.controller.g_observer; }
};

// The case's options with dough_eval's knobs (DOUGH_EVAL_*, docs/dough.md) applied.
pliant::hwsim::ClosedLoopOptions eval_options(int n, const std::string& target, bool robust, const std::string& plant, double T,
                                              const std::string& planner) {
  pliant::hwsim::ClosedLoopOptions o;
  o.contacts = n;
  o.target = target;
  o.controller.robust.enabled = robust;
  o.material = plant == "perturbed" ? DoughMaterial::Perturbed() : DoughMaterial::Nominal();
  o.duration = T;
  o.planner = planner;
  // DOUGH_EVAL_RINGS="a,b,...": another ring mesh (nodes per ring, the last one the boundary),
  // to tell the mesh's share of a figure from the law's (docs/dough.md, area error against n).
  if (const char* rings = std::getenv("DOUGH_EVAL_RINGS")) {
    o.rings.clear();
    for (const char* c = rings; *c;) {
      char* end = nullptr;
      o.rings.push_back(static_cast<int>(std::strtol(c, &end, 10)));
      if (end == c) throw std::invalid_argument(std::string("DOUGH_EVAL_RINGS: not a list of integers: '") + rings + "'");
      c = *end == ',' ? end + 1 : end;
    }
  }
  o.triangulation = eval_triangulation(o.triangulation);
  // DOUGH_EVAL_ELBOW=-1: every arm on the other elbow branch, the mirror image of the rig's arms
  // (their elbow side is the rig's own handedness, beside the mesh's).
  if (const char* e = std::getenv("DOUGH_EVAL_ELBOW")) o.elbow = std::atoi(e);
  // DOUGH_EVAL_SEED: the arms' mass scatter (default 1, as the bench's seed:=1).
  if (const char* s = std::getenv("DOUGH_EVAL_SEED")) o.seed = std::strtoull(s, nullptr, 10);
  // DOUGH_EVAL_MASS_SCATTER: the scatter's relative SD (default 0.05, the bench's; 0: identical
  // arms, so that only the mesh and the arms' own elbow side can break the mirror symmetry).
  if (const char* s = std::getenv("DOUGH_EVAL_MASS_SCATTER")) o.mass_scatter = std::atof(s);
  if (const char* l = std::getenv("DOUGH_EVAL_LAMBDA")) o.controller.robust.lambda = std::atof(l);
  if (const char* a = std::getenv("DOUGH_EVAL_ANCHOR")) o.controller.anchor = std::atof(a);
  if (const char* g = std::getenv("DOUGH_EVAL_G_OBSERVER")) o.controller.g_observer = std::atof(g);  // 0: G^ = 0
  // The planner's sigma_i (corner constraint on; DOUGH_EVAL_CORNERS=0: the seed's foot points alone).
  if (const char* c = std::getenv("DOUGH_EVAL_CORNERS")) o.plan.corners = std::atoi(c) != 0;
  // Control every `every` physics steps (DOUGH_EVAL_CONTROL_EVERY, default 1: 100 Hz).
  if (const char* e = std::getenv("DOUGH_EVAL_CONTROL_EVERY")) o.control_every = std::atoi(e);
  // DOUGH_EVAL_DELAY=1: each torque acts one control period after the joint state it was
  // computed from (a controller that computes from the frame of instant k-1 what the bench
  // applies from instant k; measured in docs/dough.md "Clock"); 0 (default): at once.
  o.one_sample_delay = std::getenv("DOUGH_EVAL_DELAY") && std::atoi(std::getenv("DOUGH_EVAL_DELAY")) > 0;
  return o;
}

// DOUGH_EVAL_TRACE=P: every P s of sim time one line of where the contacts and sigma^ went
// (the ch. IV diagnosis, docs/dough.md): RMS to c(sigma^) and to the planner's c(sigma_i),
// the mean drift of sigma^ from sigma_i, the mean rotation of the contacts about the
// centroid of the contacts, and the centroid's displacement.
std::function<void(const pliant::hwsim::ClosedLoopState&)> trace_printer(double period) {
  if (!(period > 0)) return {};
  struct Start {
    std::vector<double> sigma0, angle0;
    Eigen::Vector2d c0 = Eigen::Vector2d::Zero();
  };
  auto start = std::make_shared<Start>();
  const long every = std::max(1L, std::lround(period / pliant::hwsim::kClosedLoopStep));
  return [start, every](const pliant::hwsim::ClosedLoopState& s) {
    const auto& sim = s.sim;
    const int n = sim.arms();
    auto centroid = [&] {
      Eigen::Vector2d c = Eigen::Vector2d::Zero();
      for (int i = 0; i < n; ++i) c += sim.contact_position(i) / n;
      return c;
    };
    if (s.step == 0) {  // the state before the first control: the start
      start->c0 = centroid();
      start->sigma0.assign(n, 0.0);
      start->angle0.assign(n, 0.0);
      for (int i = 0; i < n; ++i) {
        start->sigma0[i] = s.estimation ? s.controllers[i].sigma_hat() : 0.0;
        const Eigen::Vector2d rel = sim.contact_position(i) - start->c0;
        start->angle0[i] = std::atan2(rel.y(), rel.x());
      }
    }
    if (s.step % every != 0) return;
    double s_now = 0, s_fixed = 0, dsig = 0, rot = 0;
    const Eigen::Vector2d c = centroid();
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector2d& pd = s.plan[i].point;
      s_now += (sim.contact_position(i) - (s.estimation ? s.curve.point(s.controllers[i].sigma_hat()) : pd)).squaredNorm();
      s_fixed += (sim.contact_position(i) - pd).squaredNorm();
      double d = s.estimation ? s.controllers[i].sigma_hat() - start->sigma0[i] : 0.0;
      d -= std::round(d);
      dsig += d / n;
      const Eigen::Vector2d rel = sim.contact_position(i) - c;
      rot += std::remainder(std::atan2(rel.y(), rel.x()) - start->angle0[i], 2 * M_PI) / n;
    }
    std::printf("  t %6.1f s: rms %.4f mm (to c(sigma_i) %.4f mm), mean sigma^ - sigma_i %+.5f, contacts rotated %+.3f deg, "
                "centroid moved %.3f mm, area error %+.4g m^2, %lu IK failures\n",
                sim.time(), std::sqrt(s_now / n) * 1e3, std::sqrt(s_fixed / n) * 1e3, dsig, rot * 180 / M_PI, (c - start->c0).norm() * 1e3,
                sim.area() - s.curve.area(), sim.counters().ik_failures);
  };
}

Case run_case(const pliant::hwsim::ClosedLoopOptions& o, const std::string& plant) {
  Case r;
  r.options = o;
  r.plant = plant;
  const int n = o.contacts;
  const double trace = std::getenv("DOUGH_EVAL_TRACE") ? std::atof(std::getenv("DOUGH_EVAL_TRACE")) : 0.0;
  const double t0 = wall();
  static_cast<pliant::hwsim::ClosedLoopRun&>(r) = pliant::hwsim::run_closed_loop(o, trace_printer(trace));
  r.wall_s = wall() - t0;
  const auto curve = pliant::hwsim::closed_loop_curve(o);
  // DOUGH_EVAL_BOUNDARY=FILE: the final boundary nodes "x y" (m), one per line (contacts every 72 / n).
  if (const char* bf = std::getenv("DOUGH_EVAL_BOUNDARY"))
    if (std::FILE* f = std::fopen(bf, "w")) {
      for (const auto& b : r.boundary) std::fprintf(f, "%.9f %.9f\n", b.x(), b.y());
      std::fclose(f);
    }
  // DOUGH_EVAL_AREA=1: the area error split into the contacts' polygon against the target (the
  // chords' deficit) and the free dough between contacts against those chords (its bulge).
  if (std::getenv("DOUGH_EVAL_AREA") && std::atoi(std::getenv("DOUGH_EVAL_AREA")) > 0) {
    double poly = 0.0;
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector2d& p = r.contacts[i];
      const Eigen::Vector2d& q = r.contacts[(i + 1) % n];
      poly += 0.5 * (p.x() * q.y() - q.x() * p.y());
    }
    std::printf("  area: contacts' polygon %+.4g m^2 against the target, free dough %+.4g m^2 against the chords, total %+.4g m^2\n",
                poly - r.target_area_m2, r.area_m2 - poly, r.area_signed_m2);
    // Mirror error about the x axis, a symmetry line of the targets and of the contacts'
    // angles 2 pi i / n: boundary node j against the reflection of node -j (RMS, mm), over the
    // contacts and over the free nodes, and the free nodes' error with the contacts' own
    // asymmetry taken out (each free node against the reflection of its mirror node, both
    // measured from the chord of their arc: what the free dough does between the contacts).
    const auto& b = r.boundary;
    const int nb = static_cast<int>(b.size()), stride = nb / n;
    auto mirror = [](const Eigen::Vector2d& p) { return Eigen::Vector2d(p.x(), -p.y()); };
    double ec = 0, ef = 0, ea = 0;
    int mc = 0, mf = 0;
    for (int j = 0; j < nb; ++j) {
      const int jm = (nb - j) % nb;
      const double e2 = (b[j] - mirror(b[jm])).squaredNorm();
      if (j % stride == 0) { ec += e2; ++mc; continue; }
      ef += e2;
      ++mf;
      // Node j sits on the arc from contact c0 to c1; its mirror on the arc from mirror(c1) to mirror(c0).
      const int c0 = j / stride * stride, c1 = (c0 + stride) % nb;
      const int m0 = (nb - c1) % nb, m1 = (nb - c0) % nb;  // the mirror arc, from m0 to m1 anticlockwise
      auto local = [&](const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& q) {
        const Eigen::Vector2d t = (q - a).normalized(), nrm(-t.y(), t.x());
        return Eigen::Vector2d((p - a).dot(t), (p - a).dot(nrm));
      };
      // In each arc's chord frame, the mirror arc taken from the image of c0 (m1) to that of c1
      // (m0): a symmetric pair has the same along-chord coordinate and opposite normal ones.
      const Eigen::Vector2d lj = local(b[j], b[c0], b[c1]);
      const Eigen::Vector2d lm = local(b[jm], b[m1], b[m0]);
      ea += (lj - Eigen::Vector2d(lm.x(), -lm.y())).squaredNorm();
    }
    std::printf("  mirror (x axis): contacts %.4f mm, free nodes %.4f mm, free nodes in their chords' frames %.4f mm\n",
                std::sqrt(ec / mc) * 1e3, std::sqrt(ef / std::max(1, mf)) * 1e3, std::sqrt(ea / std::max(1, mf)) * 1e3);
  }
  // DOUGH_EVAL_CONTACTS=1: each contact's error at the end (radial / tangential to the target,
  // mm) and its target's parameter: where the residual sits.
  if (std::getenv("DOUGH_EVAL_CONTACTS") && std::atoi(std::getenv("DOUGH_EVAL_CONTACTS")) > 0)
    for (int i = 0; i < n; ++i) {
      const double s = r.sigma_end[i];
      const Eigen::Vector2d tg = curve.d1(s).norm() > 1e-9 ? curve.d1(s).normalized() : Eigen::Vector2d(-r.targets[i].y(), r.targets[i].x()).normalized();
      const Eigen::Vector2d e = r.contacts[i] - r.targets[i];
      std::printf("  contact %2d: sigma %.4f (planned %.4f) target (%7.3f, %7.3f) mm, error %.4f mm (tangential %+.4f, normal %+.4f)\n", i, s,
                  r.sigma_planned[i], r.targets[i].x() * 1e3, r.targets[i].y() * 1e3, e.norm() * 1e3, e.dot(tg) * 1e3,
                  (e.x() * tg.y() - e.y() * tg.x()) * 1e3);
    }
  return r;
}

Case run_case(int n, const std::string& target, bool robust, const std::string& plant, double T, const std::string& planner) {
  return run_case(eval_options(n, target, robust, plant, T, planner), plant);
}

// Set 2 (pick-and-place): hwsim::run_pick_place (dough_pick_place.hpp), with what the
// figures and the print need of it.
struct PickPlace : pliant::hwsim::PickPlaceRun {
  bool shape_control = false, robust = true;
  double wall_s = 0;
};

PickPlace run_pick_place(bool shape_control, bool robust) {
  pliant::hwsim::PickPlaceOptions po;
  po.triangulation = eval_triangulation(po.triangulation);
  po.shape_control = shape_control;
  po.robust = robust;
  if (const char* g = std::getenv("DOUGH_EVAL_G_OBSERVER")) po.g_observer = std::atof(g);  // as in run_case
  po.one_sample_delay = std::getenv("DOUGH_EVAL_DELAY") && std::atoi(std::getenv("DOUGH_EVAL_DELAY")) > 0;
  const double t0 = wall();
  PickPlace r;
  static_cast<pliant::hwsim::PickPlaceRun&>(r) = pliant::hwsim::run_pick_place(po);
  r.shape_control = shape_control;
  r.robust = robust;
  r.wall_s = wall() - t0;
  return r;
}

void print_pick_place(const PickPlace& r) {
  std::printf("set 2 pick-and-place, shape control %-3s%s: shape error %.4f mm at 10 s (max %.4f mm), contact RMS %.4f mm, "
              "smallest grip %.3f N at the end (%.3f N over the run) (%.1f s wall, %lu Newton / %lu IK failures)\n",
              r.shape_control ? "on" : "off", r.shape_control ? (r.robust ? " (PD + Delta v)" : " (PD)") : "", r.shape_end_mm,
              r.shape_max_mm, r.rms_end_mm, r.grip_end, r.grip_min, r.wall_s, r.newton_failures, r.ik_failures);
  std::fflush(stdout);
}

void print_case(const Case& r, double T) {
  std::printf("n %2d %-7s %-12s robust %-3s plant %-9s T %5.0f s: rms %.4f mm, below 0.1 mm at %s s, area error %.3g m^2 (%+.3g), "
              "dissimilarity %.3f mm, peak force %.2f N (%.1f s wall, %lu IK failures)\n",
              r.n(), r.options.target.c_str(), r.options.planner.c_str(), r.robust() ? "on" : "off", r.plant.c_str(), T, r.rms_end_mm,
              r.reached_s < 0 ? "never" : fmt::format("{:.2f}", r.reached_s).c_str(), std::abs(r.area_signed_m2), r.area_signed_m2,
              r.dissimilarity_mm, r.peak_force_N_max, r.wall_s,
              r.ik_failures);
  std::fflush(stdout);
}

int loop(int n, const std::string& target, bool robust, const std::string& plant, double T, const std::string& planner) {
  print_case(run_case(n, target, robust, plant, T, planner), T);
  return 0;
}

namespace pp = pliant::plot;

std::pair<std::vector<double>, std::vector<double>> xy(const std::vector<Eigen::Vector2d>& pts, bool close, double scale = 1e3) {
  std::vector<double> x, y;
  for (const auto& p : pts) {
    x.push_back(p.x() * scale);
    y.push_back(p.y() * scale);
  }
  if (close && !pts.empty()) {
    x.push_back(x.front());
    y.push_back(y.front());
  }
  return {x, y};
}

std::vector<double> floor_at(std::vector<double> v, double lo) {
  for (auto& x : v) x = std::max(x, lo);
  return v;
}

// Set 1 (ch. III): PD to the planner's targets, both targets, n = 12..36; task 2: the
// perturbed plant with and without Delta v (36 contacts, both targets, G^ = 0 and the G^
// observer); set 2. PNGs into dir.
// planner = estimation: set 1 with the ch. IV sigma^ estimator instead (PNGs *_estimation.png;
// task 2 and set 2 are ch. III's and are left out).
int figures(const std::string& dir, double T, const std::string& planner) {
  const std::vector<int> ns{12, 18, 24, 36};
  const bool est = planner == "estimation";
  const std::string suffix = est ? "_estimation" : "", law = est ? "ch. IV sigma^ estimator" : "PD";
  std::map<std::string, std::vector<Case>> set1;
  for (const std::string target : {"ellipse", "diamond"})
    for (int n : ns) {
      set1[target].push_back(run_case(n, target, false, "nominal", T, planner));
      print_case(set1[target].back(), T);
    }
  // Task 2 (Figs. 3.12a ellipse, 3.13a the seed's square, our diamond): the perturbed plant,
  // 36 contacts, PD and PD + Delta v with the seed's law (G^ = 0: the model error is left to
  // Delta v), and the same two with the G^ observer (the bundle's default) for reference.
  std::map<std::string, std::vector<Case>> task2;
  for (const std::string target : {"ellipse", "diamond"})
    for (bool observer : {false, true})
      for (bool robust : {false, true}) {
        if (est) continue;
        auto o = eval_options(36, target, robust, "perturbed", T, "optimisation");
        if (!observer) o.controller.g_observer = 0.0;
        task2[target].push_back(run_case(o, "perturbed"));
        std::printf("task 2, G^ %-4g ", task2[target].back().g_observer());
        print_case(task2[target].back(), T);
      }
  std::vector<std::string> written;
  auto save = [&](const pp::Figure& f, const std::string& name) {
    f.save(dir + "/" + name);
    written.push_back(dir + "/" + name);
  };
  for (const auto& [target, cases] : set1) {
    const auto curve = cp::TargetCurve::Named(target, 0.05, 0.032, 0.05, "");
    std::vector<Eigen::Vector2d> c;
    for (int k = 0; k < 400; ++k) c.push_back(curve.point(k / 400.0));
    // Figs. 3.5 / 3.6: the shapes reached.
    pp::Figure shapes(1000, 1000, 2, 2);
    shapes.title(std::string("Dough shapes after " + std::to_string(int(T)) + " s, " + law + " to the " + target + " (set 1)"));
    for (std::size_t k = 0; k < cases.size(); ++k) {
      const Case& r = cases[k];
      auto& ax = shapes.axes(int(k) / 2, int(k) % 2);
      ax.title("case " + std::string(k == 0 ? "I" : k == 1 ? "II" : k == 2 ? "III" : "IV") + ": " + std::to_string(r.n()) +
               " contacts").x_label("x", "mm").y_label("y", "mm").equal_aspect().legend(pp::LegendAt::kBottomRight);
      auto [tx, ty] = xy(c, true);
      ax.line("target", tx, ty, pp::kGrey, pp::LineStyle::kDashed);
      auto [ix, iy] = xy(r.boundary0, true);
      ax.line("initial", ix, iy, pp::kLightGrey, pp::LineStyle::kDotted);
      auto [bx, by] = xy(r.boundary, true);
      ax.line("dough", bx, by, pp::palette(0));
      auto [px, py] = xy(r.contacts, false);
      ax.scatter("contacts", px, py, pp::palette(3), pp::Marker::kCircle);
    }
    save(shapes, "dough_shapes_" + target + suffix + ".png");
    // Figs. 3.7 / 3.8: RMS contact error against time.
    pp::Figure rms(1000, 600);
    auto& ax = rms.axes().title("RMS contact error, " + law + " to the " + target + " (set 1)").x_label("t", "s").y_label("RMS error", "mm");
    ax.y_scale(pp::Scale::kLog).legend(pp::LegendAt::kTopRight).hline(0.1, pp::kGrey, pp::LineStyle::kDashed, "0.1 mm");
    for (std::size_t k = 0; k < cases.size(); ++k)
      ax.line(std::to_string(cases[k].n()) + " contacts", cases[k].t, floor_at(cases[k].rms_mm, 1e-4), pp::palette(k));
    save(rms, "dough_rms_" + target + suffix + ".png");
    // Figs. 3.10 / 3.11: the largest contact force against time.
    pp::Figure forces(1000, 600);
    auto& fx = forces.axes().title("Largest contact force, " + law + " to the " + target + " (set 1)").x_label("t", "s").y_label("force", "N");
    for (std::size_t k = 0; k < cases.size(); ++k)
      fx.line(std::to_string(cases[k].n()) + " contacts", cases[k].t, cases[k].peak_force_N, pp::palette(k));
    save(forces, "dough_forces_" + target + suffix + ".png");
  }
  // Fig. 3.9: area error against n.
  pp::Figure area(800, 600);
  auto& aa = area.axes().title("Area error after " + std::to_string(int(T)) + " s against the number of contacts (set 1, " + law + ")")
                 .x_label("contacts").y_label("area error", "m^2").legend(pp::LegendAt::kTopRight);
  std::size_t colour = 0;
  for (const auto& [target, cases] : set1) {
    std::vector<double> x, y;
    for (const auto& r : cases) {
      x.push_back(r.n());
      y.push_back(std::abs(r.area_signed_m2));
    }
    aa.add(pp::Series{target, x, y, pp::palette(colour++), 1.5, pp::LineStyle::kSolid, pp::Marker::kCircle});
  }
  save(area, "dough_area_vs_n" + suffix + ".png");
  if (est) {
    for (const auto& w : written) std::printf("wrote %s\n", w.c_str());
    return 0;
  }
  // Figs. 3.12 / 3.13 (task 2): per target the RMS error and the largest force, PD against
  // PD + Delta v; G^ = 0 solid, the G^ observer dashed.
  pp::Figure t2(1400, 1100, 2, 2);
  t2.title("Task 2: perturbed dough (m, k1, c1 +25 %, c2 = 9000), 36 contacts; G^ = 0 solid, G^ observer dashed");
  int row = 0;
  for (const std::string target : {"ellipse", "diamond"}) {
    const auto& cases = task2[target];
    const std::string name = target == "diamond" ? "diamond (the seed's square, Fig. 3.13)" : "ellipse (Fig. 3.12)";
    // The legend on the force panel, whose upper right is empty (the RMS curves fill theirs).
    auto& e2 = t2.axes(row, 0).title("RMS contact error (dotted: 0.1 mm), " + name).x_label("t", "s").y_label("RMS error", "mm");
    e2.y_scale(pp::Scale::kLog).legend(pp::LegendAt::kNone).hline(0.1, pp::kGrey, pp::LineStyle::kDotted, "0.1 mm");
    auto& f2 = t2.axes(row, 1).title("Largest contact force, " + name).x_label("t", "s").y_label("force", "N");
    f2.legend(pp::LegendAt::kTopRight);
    for (const auto& c : cases) {
      const std::string label = std::string(c.robust() ? "PD + Delta v" : "PD") + fmt::format(", G^ {:g}", c.g_observer());
      const auto style = c.g_observer() > 0 ? pp::LineStyle::kDashed : pp::LineStyle::kSolid;
      e2.line(label, c.t, floor_at(c.rms_mm, 1e-4), pp::palette(c.robust() ? 1 : 0), style);
      f2.line(label, c.t, c.peak_force_N, pp::palette(c.robust() ? 1 : 0), style);
    }
    ++row;
  }
  save(t2, "dough_task2.png");
  // Figs. 3.15-3.17 (set 2): the pick-and-place with and without shape control.
  std::vector<PickPlace> set2{run_pick_place(false, true), run_pick_place(true, true)};
  for (const auto& r : set2) print_pick_place(r);
  pp::Figure s2(1000, 1300, 3, 1);
  s2.title("Set 2: three-fingered pick-and-place, closing force 1.78 N, 10 s");
  for (std::size_t k = 0; k < set2.size(); ++k) {
    auto& ax = s2.axes(int(k), 0)
                   .title(std::string("shape control ") + (set2[k].shape_control ? "on (PD + Delta v)" : "off"))
                   .x_label("x", "mm").y_label("y", "mm").equal_aspect().legend(pp::LegendAt::kBottomRight);
    auto [ix, iy] = xy(set2[k].boundary0, true);
    ax.line("initial", ix, iy, pp::kGrey, pp::LineStyle::kDashed);
    auto [bx, by] = xy(set2[k].boundary, true);
    ax.line("after 10 s", bx, by, pp::palette(0));
    auto [px, py] = xy(set2[k].contacts, false);
    ax.scatter("fingers", px, py, pp::palette(3), pp::Marker::kCircle);
  }
  auto& se = s2.axes(2, 0).title("Shape error (distortion from the initial boundary)").x_label("t", "s").y_label("RMS", "mm");
  se.legend(pp::LegendAt::kTopLeft);
  for (std::size_t k = 0; k < set2.size(); ++k)
    se.line(set2[k].shape_control ? "shape control on" : "off", set2[k].t, set2[k].shape_mm, pp::palette(k));
  save(s2, "dough_set2.png");
  for (const auto& w : written) std::printf("wrote %s\n", w.c_str());
  return 0;
}
}  // namespace

namespace {

constexpr const char* kUsage =
    "usage: dough_eval speed [bench|deployment] [name:=value ...] | loop N ellipse|diamond on|off nominal|perturbed "
    "seconds [optimisation|estimation] | pickplace on|off [robust on|off] | figures DIR [seconds "
    "[optimisation|estimation]]";

int run(int argc, char** argv) {
  pliant::cli::ArgReader args(argc, argv, "dough_eval", kUsage);
  const std::string mode = args.next() ? args.flag() : "speed";
  if (mode == "speed") {
    std::vector<std::string> rest;
    while (args.next()) rest.push_back(args.flag());
    return speed(rest);
  }
  if (mode == "pickplace") {
    const bool shape_control = args.word_choice("shape control", {"on", "off"}) == "on";
    const bool robust = args.remaining() > 0 ? args.word_choice("robust", {"on", "off"}) == "on" : true;
    if (args.next()) args.unknown();
    print_pick_place(run_pick_place(shape_control, robust));
    return 0;
  }
  if (mode == "figures") {
    const std::string dir = args.word("DIR");
    const double seconds = args.remaining() > 0 ? args.word_number("seconds", 0.1, 10000) : 200.0;
    const std::string planner = args.remaining() > 0 ? args.word_choice("planner", {"optimisation", "estimation"}) : "optimisation";
    if (args.next()) args.unknown();
    return figures(dir, seconds, planner);
  }
  if (mode == "loop") {
    // The contact count must divide the bench's 72 boundary nodes; DoughSimOptions says so.
    const int n = static_cast<int>(args.word_integer("N", 1, 72));
    const std::string target = args.word_choice("target", {"ellipse", "diamond"});
    const bool robust = args.word_choice("robust", {"on", "off"}) == "on";
    const std::string plant = args.word_choice("plant", {"nominal", "perturbed"});
    const double seconds = args.word_number("seconds", 0.1, 10000);
    const std::string planner = args.remaining() > 0 ? args.word_choice("planner", {"optimisation", "estimation"}) : "optimisation";
    if (args.next()) args.unknown();
    return loop(n, target, robust, plant, seconds, planner);
  }
  args.unknown();
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    // A case the options refuse (e.g. N not dividing the boundary) or a run that failed.
    std::fprintf(stderr, "dough_eval: %s\n", e.what());
    return 1;
  }
}
