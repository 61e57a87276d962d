#include "hwsim/dough_bench/dough_closed_loop.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

namespace pliant::hwsim {

namespace {
bool fail(std::string* why, const std::string& msg) {
  if (why) *why = msg;
  return false;
}

// The sim options the closed loop's fields stand for (the rest at the bench's defaults).
DoughSimOptions sim_options(const ClosedLoopOptions& o) {
  DoughSimOptions s;
  s.arms = o.contacts;
  s.material = o.material;
  s.rings = o.rings;
  s.triangulation = o.triangulation;
  s.elbow = o.elbow;
  return s;
}
}  // namespace

bool ClosedLoopOptions::IsValid(std::string* why) const {
  if (contacts < 1) return fail(why, "contacts must be >= 1, got " + std::to_string(contacts));
  if (!rings.empty() && rings.back() % contacts != 0)
    return fail(why, "contacts (" + std::to_string(contacts) + ") must divide the boundary node count (" +
                         std::to_string(rings.back()) + ")");
  if (target != "ellipse" && target != "diamond" && target != "file")
    return fail(why, "target must be ellipse, diamond or file, got '" + target + "'");
  if (target == "file" && target_file.empty()) return fail(why, "target_file must be set for target 'file'");
  if (planner != "optimisation" && planner != "estimation")
    return fail(why, "planner must be optimisation or estimation, got '" + planner + "'");
  if (!(duration > 0) || !std::isfinite(duration)) return fail(why, "duration must be finite and > 0");
  if (!(mass_scatter >= 0) || !std::isfinite(mass_scatter)) return fail(why, "mass_scatter must be finite and >= 0");
  if (control_every < 1) return fail(why, "control_every must be >= 1, got " + std::to_string(control_every));
  if (!(tolerance > 0) || !std::isfinite(tolerance)) return fail(why, "tolerance must be finite and > 0");
  std::string w;
  // rings, elbow, material: DoughSimOptions' messages name them.
  if (!sim_options(*this).IsValid(&w)) return fail(why, w);
  if (!controller.IsValid(&w)) return fail(why, "controller: " + w);
  if (!plan.IsValid(&w)) return fail(why, "plan: " + w);
  return true;
}

contact_planner::TargetCurve closed_loop_curve(const ClosedLoopOptions& options) {
  return contact_planner::TargetCurve::Named(options.target, 0.05, 0.032, 0.05, options.target_file);
}

ClosedLoopRun run_closed_loop(const ClosedLoopOptions& options, const std::function<void(const ClosedLoopState&)>& on_step) {
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument("run_closed_loop: " + why);
  namespace sc = shape_controller;
  namespace pa = planar_arm;
  namespace cp = contact_planner;
  const int n = options.contacts;
  const DoughSimOptions o = sim_options(options);
  DoughSim sim(o);
  {
    std::mt19937_64 rng(options.seed);
    std::normal_distribution<double> g(0.0, 1.0);
    std::vector<double> f;
    for (int i = 0; i < 2 * n; ++i) f.push_back(std::exp(options.mass_scatter * g(rng)));
    sim.scale_link_masses(f);  // the arms as built; the controllers keep the specification
  }
  const auto curve = closed_loop_curve(options);
  const bool est = options.planner == "estimation";
  std::vector<Eigen::Vector2d> start;
  for (int i = 0; i < n; ++i) start.push_back(sim.contact_position(i));
  const auto plan = cp::plan_contacts(curve, start, options.plan);
  std::vector<sc::ContactController> ctl;
  ctl.reserve(n);
  for (int i = 0; i < n; ++i) {
    ctl.emplace_back(pa::ring_mounted(o.link, 2 * M_PI * i / n, o.radius, o.reach, o.elbow), options.controller);
    if (est) ctl.back().start_estimation(&curve, plan[i].sigma);
  }
  auto target = [&](int i) { return est ? curve.point(ctl[i].sigma_hat()) : plan[i].point; };
  auto rms = [&] {
    double s = 0;
    for (int i = 0; i < n; ++i) s += (sim.contact_position(i) - target(i)).squaredNorm();
    return std::sqrt(s / n);
  };
  ClosedLoopRun r;
  r.boundary0 = sim.boundary();
  r.target_area_m2 = curve.area();
  const double h = kClosedLoopStep;
  const int every = options.control_every;
  double peak = 0.0, reached = -1.0;
  std::vector<Eigen::Vector2d> queued(n, Eigen::Vector2d::Zero());
  const long steps = std::lround(options.duration / h);
  for (long k = 0; k < steps; ++k) {
    if (on_step) on_step(ClosedLoopState{k, sim, ctl, plan, curve, est});
    for (int i = 0; i < n && k % every == 0; ++i) {
      const auto out = est ? ctl[i].compute_estimated(sim.joint_positions(i), sim.joint_velocities(i), h * every)
                           : ctl[i].compute(sim.joint_positions(i), sim.joint_velocities(i), plan[i].point, h * every);
      sim.set_torque(i, options.one_sample_delay ? queued[i] : out.tau);
      queued[i] = out.tau;
    }
    sim.step(h);
    double peak_now = 0.0;
    for (int i = 0; i < n; ++i) peak_now = std::max(peak_now, sim.contact_force(i).norm());
    peak = std::max(peak, peak_now);
    if (reached < 0 && rms() <= options.tolerance) reached = sim.time();
    if ((k + 1) % 10 == 0) {
      r.t.push_back(sim.time());
      r.rms_mm.push_back(rms() * 1e3);
      r.area_error_m2.push_back(std::abs(sim.area() - curve.area()));
      r.peak_force_N.push_back(peak_now);
    }
  }
  // Eq. 4.41 over the free boundary nodes (the contacts' nodes are every boundary / n).
  const auto& boundary = sim.boundary();
  double d2 = 0;
  int m = 0;
  for (std::size_t b = 0; b < boundary.size(); ++b) {
    if (b % (boundary.size() / n) == 0) continue;
    d2 += std::pow(cp::foot_point(curve, boundary[b], 512).distance, 2);
    ++m;
  }
  r.rms_end_mm = rms() * 1e3;
  r.reached_s = reached;
  r.dissimilarity_mm = m > 0 ? std::sqrt(d2 / m) * 1e3 : std::nan("");  // no free node (n = the boundary's count)
  r.peak_force_N_max = peak;
  r.boundary = boundary;
  for (int i = 0; i < n; ++i) {
    r.contacts.push_back(sim.contact_position(i));
    r.targets.push_back(target(i));
    r.sigma_planned.push_back(plan[i].sigma);
    r.sigma_end.push_back(est ? ctl[i].sigma_hat() : plan[i].sigma);
  }
  r.ik_failures = sim.counters().ik_failures;
  r.newton_failures = sim.counters().newton_failures;
  r.area_m2 = sim.area();
  r.area_signed_m2 = sim.area() - curve.area();
  return r;
}

}  // namespace pliant::hwsim
