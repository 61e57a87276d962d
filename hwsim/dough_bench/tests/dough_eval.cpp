// dough_eval: the dough bundle's algorithms in one process, without DDS (the deployment adds
// the wiring): the bench alone against real time, and the closed loop (bench + planner + n
// controllers, sample-and-hold at the control rate) for the seed's cases. Prints one line per
// run. Usage: dough_eval [speed | loop N target robust plant seconds [planner]] (docs/dough.md).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>

#include "actuation/shape_controller/shape_control.hpp"
#include "hwsim/dough_bench/dough_sim.hpp"

namespace sc = pliant::shape_controller;
namespace pa = pliant::planar_arm;
namespace cp = pliant::contact_planner;
using pliant::hwsim::DoughMaterial;
using pliant::hwsim::DoughSim;
using pliant::hwsim::DoughSimOptions;

namespace {
double wall() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

int speed() {
  DoughSimOptions o;
  o.arms = 36;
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
  std::printf("bench alone, 36 arms, step %.3f s: %.1f s sim in %.2f s wall = %.1fx real time (%lu Newton failures)\n", h, T, w,
              T / w, sim.counters().newton_failures);
  return 0;
}

int loop(int n, const std::string& target, bool robust, const std::string& plant, double T, const std::string& planner) {
  DoughSimOptions o;
  o.arms = n;
  o.material = plant == "perturbed" ? DoughMaterial::Perturbed() : DoughMaterial::Nominal();
  DoughSim sim(o);
  std::mt19937_64 rng(1);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<double> f;
  for (int i = 0; i < 2 * n; ++i) f.push_back(std::exp(0.05 * g(rng)));
  sim.scale_link_masses(f);  // the arms as built, like the bench component
  const auto curve = cp::TargetCurve::Named(target, 0.05, 0.032, 0.05, "");
  std::vector<sc::ContactController> ctl;
  std::vector<Eigen::Vector2d> pd;
  sc::ControllerOptions co;
  co.robust.enabled = robust;
  if (const char* l = std::getenv("DOUGH_EVAL_LAMBDA")) co.robust.lambda = std::atof(l);
  const bool est = planner == "estimation";
  for (int i = 0; i < n; ++i) {
    ctl.emplace_back(pa::ring_mounted(pa::TwoLinkParams{}, 2 * M_PI * i / n, 0.04, 0.14, +1), co);
    const auto fp = cp::foot_point(curve, sim.contact_position(i));
    pd.push_back(fp.point);
    if (est) ctl.back().start_estimation(&curve, fp.sigma);
  }
  double peak = 0.0, reached = -1.0;
  const double h = 0.01;
  auto rms = [&] {
    double s = 0;
    for (int i = 0; i < n; ++i) s += (sim.contact_position(i) - (est ? curve.point(ctl[i].sigma_hat()) : pd[i])).squaredNorm();
    return std::sqrt(s / n);
  };
  const double t0 = wall();
  // Control every `every` physics steps (DOUGH_EVAL_CONTROL_EVERY, default 1: 100 Hz).
  const int every = std::getenv("DOUGH_EVAL_CONTROL_EVERY") ? std::atoi(std::getenv("DOUGH_EVAL_CONTROL_EVERY")) : 1;
  for (int k = 0; k < std::lround(T / h); ++k) {
    for (int i = 0; i < n && k % every == 0; ++i) {
      const auto out = est ? ctl[i].compute_estimated(sim.joint_positions(i), sim.joint_velocities(i), h * every)
                           : ctl[i].compute(sim.joint_positions(i), sim.joint_velocities(i), pd[i]);
      sim.set_torque(i, out.tau);
    }
    sim.step(h);
    for (int i = 0; i < n; ++i) peak = std::max(peak, sim.contact_force(i).norm());
    if (reached < 0 && rms() <= 1e-4) reached = sim.time();
  }
  double d2 = 0;
  int m = 0;
  for (std::size_t b = 0; b < sim.boundary().size(); ++b) {
    if (b % (72 / n) == 0) continue;
    d2 += std::pow(cp::foot_point(curve, sim.boundary()[b], 512).distance, 2);
    ++m;
  }
  std::printf("n %2d %-7s %-12s robust %-3s plant %-9s T %5.0f s: rms %.4f mm, below 0.1 mm at %s s, area error %.3g m^2, "
              "dissimilarity %.3f mm, peak force %.2f N (%.1f s wall)\n",
              n, target.c_str(), planner.c_str(), robust ? "on" : "off", plant.c_str(), T, rms() * 1e3,
              reached < 0 ? "never" : std::to_string(reached).c_str(), std::abs(sim.area() - curve.area()), std::sqrt(d2 / m) * 1e3,
              peak, wall() - t0);
  return 0;
}
}  // namespace

int main(int argc, char** argv) {
  const std::string mode = argc > 1 ? argv[1] : "speed";
  if (mode == "speed") return speed();
  if (mode == "loop" && argc >= 7)
    return loop(std::atoi(argv[2]), argv[3], std::string(argv[4]) == "on", argv[5], std::atof(argv[6]),
                argc > 7 ? argv[7] : "optimisation");
  std::fprintf(stderr, "usage: dough_eval speed | loop N ellipse|diamond on|off nominal|perturbed seconds [optimisation|estimation]\n");
  return 2;
}
