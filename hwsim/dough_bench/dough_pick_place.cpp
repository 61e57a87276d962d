#include "hwsim/dough_bench/dough_pick_place.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

#include "actuation/shape_controller/shape_control.hpp"

namespace pliant::hwsim {

double grip_force(const DoughSim& sim) {
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (int i = 0; i < sim.arms(); ++i) c += sim.contact_position(i) / sim.arms();
  double grip = std::numeric_limits<double>::infinity();
  for (int i = 0; i < sim.arms(); ++i)
    grip = std::min(grip, (c - sim.contact_position(i)).normalized().dot(sim.contact_force(i)));
  return grip;
}

PickPlaceRun run_pick_place(const PickPlaceOptions& po) {
  if (!(po.duration > 0) || !std::isfinite(po.duration))
    throw std::invalid_argument("run_pick_place: duration must be finite and > 0");
  namespace sc = shape_controller;
  namespace pa = planar_arm;
  PickPlaceRun r;
  DoughSimOptions o;
  o.arms = 3;
  o.triangulation = po.triangulation;
  o.gripper.closing_force = 0.87 * 9.81 / (3 * 1.6);  // M g / (3 mu) = 1.78 N
  DoughSim sim(o);
  // The arms as built (the bench's seed:=1 scatter).
  std::mt19937_64 rng(1);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<double> f;
  for (int i = 0; i < 6; ++i) f.push_back(std::exp(0.05 * g(rng)));
  sim.scale_link_masses(f);
  const auto circle = contact_planner::TargetCurve::Ellipse(0.04, 0.04);
  sc::ControllerOptions co;
  co.robust.enabled = po.robust;
  co.g_observer = po.g_observer;
  std::vector<sc::ContactController> ctl;
  std::vector<Eigen::Vector2d> pd;
  for (int i = 0; i < 3; ++i) {
    ctl.emplace_back(pa::ring_mounted(pa::TwoLinkParams{}, 2 * M_PI * i / 3, 0.04, 0.14, +1), co);
    pd.push_back(contact_planner::foot_point(circle, sim.contact_position(i)).point);
  }
  r.boundary0 = sim.boundary();
  r.grip_min = std::numeric_limits<double>::infinity();
  const double h = 0.01;
  std::vector<Eigen::Vector2d> queued(3, Eigen::Vector2d::Zero());
  for (long k = 0; k < std::lround(po.duration / h); ++k) {
    for (int i = 0; i < 3; ++i) {
      const Eigen::Vector2d tau = po.shape_control ? ctl[i].compute(sim.joint_positions(i), sim.joint_velocities(i), pd[i], h).tau
                                                   : Eigen::Vector2d::Zero();
      sim.set_torque(i, po.one_sample_delay ? queued[i] : tau);
      queued[i] = tau;
    }
    sim.step(h);
    r.grip_min = std::min(r.grip_min, grip_force(sim));
    if ((k + 1) % 10 == 0) {
      r.t.push_back(sim.time());
      r.shape_mm.push_back(shape_distortion(r.boundary0, sim.boundary()) * 1e3);
      r.shape_max_mm = std::max(r.shape_max_mm, r.shape_mm.back());
    }
  }
  r.shape_end_mm = r.shape_mm.empty() ? shape_distortion(r.boundary0, sim.boundary()) * 1e3 : r.shape_mm.back();
  double s2 = 0.0;
  for (int i = 0; i < 3; ++i) {
    s2 += (sim.contact_position(i) - pd[i]).squaredNorm();
    r.contacts.push_back(sim.contact_position(i));
  }
  r.rms_end_mm = std::sqrt(s2 / 3) * 1e3;
  r.grip_end = grip_force(sim);
  r.boundary = sim.boundary();
  r.newton_failures = sim.counters().newton_failures;
  r.ik_failures = sim.counters().ik_failures;
  return r;
}

}  // namespace pliant::hwsim
