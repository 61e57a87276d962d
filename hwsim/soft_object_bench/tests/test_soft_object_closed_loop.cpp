// The soft-object bench physics and, closed loop without DDS, the chapter's tasks 2-4
// (target from (0, 0) to (5, 5) mm): planner (coarse model) -> PI + PO/PC -> bench (fine,
// scattered model, noisy target), with one control period of command delay. The DDS
// deployment (deployments/internal_point.xml) runs the same chain as processes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <string>

#include "actuation/finger_control/finger_pi.hpp"
#include "hwsim/soft_object_bench/soft_object_sim.hpp"
#include "planning/finger_contacts/contact_optimizer.hpp"
#include "planning/finger_contacts/target_model.hpp"

namespace ms = pliant::mass_spring;
namespace fc = pliant::finger_contacts;
namespace fcl = pliant::finger_control;
using pliant::hwsim::cross_track_distance;
using pliant::hwsim::SoftObjectSim;
using pliant::hwsim::SoftObjectSimOptions;

namespace {
constexpr double kDeg = M_PI / 180.0;

struct Figures {
  double final_error_mm = 0, max_tracking_error_mm = 0, max_cross_track_mm = 0, min_energy = 1e9, peak_force = 0,
         rms_force = 0;
  double max_traj_pc_force = 0;
  long plant_pc = 0, trajectory_pc = 0, outflow_port_pc = 0, finger_steps = 0;
  double peak_pi_force = 0;
  std::vector<double> angles;
};

// The deployment's object: the dissertation's ellipse (docs/internal_point.md), with the
// bench component's default scatter of the truth (elements, table contact, size).
SoftObjectSimOptions bench_options(const std::string& shape = "ellipse") {
  SoftObjectSimOptions o;
  o.object.shape = shape;
  o.object.rings = {8, 16, 24, 32};
  o.object.parameter_scatter = 0.1;
  o.object.ground_scatter = 0.3;
  o.object.size_scatter = 0.01;
  o.object.seed = 7;
  return o;
}

// What the chain knows of the object: the drawing (nominal shape and size) and the
// datasheet's material values, no scatter (the planner's model adds its own coarser mesh).
ms::ObjectOptions nominal_object(const std::string& shape) {
  ms::ObjectOptions m;
  m.shape = shape;
  return m;
}

std::vector<double> plan_angles(const std::string& shape, const Eigen::Vector2d& goal) {
  ms::ObjectOptions m = nominal_object(shape);  // the planner's own, coarser model
  m.rings = {6, 12, 18};

  const ms::Network model = ms::make_object(m);
  const Eigen::Vector2d w = fc::required_resultant(model, model.mesh().locate({0, 0}), goal);
  const ms::Boundary b = ms::make_boundary(m);
  const fc::ContactPlan p = fc::optimise_contacts([&](double t) { return b.inner_normal(t); }, w);
  EXPECT_TRUE(p.feasible);
  return p.angles;
}

// delay: control periods between the observation and the command taking effect.
Figures run(bool optimal, bool pc, int delay = 1, const std::string& shape = "ellipse",
            double reserve = fcl::FingerPiOptions{}.energy_reserve) {
  SoftObjectSimOptions bo = bench_options(shape);
  const Eigen::Vector2d goal(0.005, 0.005);
  if (optimal) bo.finger_angles = plan_angles(shape, goal);
  SoftObjectSim sim(bo);
  fcl::FingerPiOptions po;
  po.passivity_controller = pc;
  po.energy_reserve = reserve;
  fcl::FingerPiController ctl(sim.fingers(), po);
  // The controller's normals come from the drawing, as finger_control's do; the bench's fingers
  // push along the specimen's.
  const ms::Boundary drawing = ms::make_boundary(nominal_object(shape));
  std::vector<Eigen::Vector2d> normals;
  for (double a : sim.finger_angles()) normals.push_back(drawing.inner_normal(a));
  fcl::LineReference ref;
  ref.goal = goal;
  const double dtc = 0.005, h = 0.001;
  std::deque<std::vector<double>> pending(delay, std::vector<double>(sim.fingers(), 0.0));
  Figures fig;
  fig.angles = sim.finger_angles();
  double sum_f2 = 0;
  long n_f = 0;
  for (int k = 0; k * dtc < 12.0; ++k) {
    sim.command(pending.front());  // the command computed `delay` periods ago
    pending.pop_front();
    const double t = k * dtc;
    Eigen::Vector2d pd, vd;
    ref.evaluate(t, &pd, &vd);
    const auto& out = ctl.step(sim.target_observation(), pd, vd, normals, sim.finger_velocities(), dtc);
    pending.push_back(out.forces);
    for (int s = 0; s < 5; ++s) sim.step(h);
    for (int i = 0; i < sim.fingers(); ++i) {
      fig.min_energy = std::min(fig.min_energy, ctl.observers()[i].energy());
      fig.peak_force = std::max(fig.peak_force, sim.applied_forces()[i]);
      fig.max_traj_pc_force = std::max(fig.max_traj_pc_force, std::abs(out.passivity[i].pc_force_trajectory));
      fig.peak_pi_force = std::max(fig.peak_pi_force, out.pi_forces[i]);
      ++fig.finger_steps;
      sum_f2 += sim.applied_forces()[i] * sim.applied_forces()[i];
      ++n_f;
    }
    fig.max_tracking_error_mm = std::max(fig.max_tracking_error_mm, (sim.target_truth() - pd).norm() * 1e3);
    fig.max_cross_track_mm = std::max(fig.max_cross_track_mm, cross_track_distance(sim.target_truth(), ref.start, goal) * 1e3);
  }
  for (const auto& o : ctl.observers()) {
    fig.plant_pc += o.plant_activations();
    fig.trajectory_pc += o.trajectory_activations();
    fig.outflow_port_pc += o.outflow_port_activations();
  }
  fig.rms_force = std::sqrt(sum_f2 / n_f);
  fig.final_error_mm = (sim.target_truth() - goal).norm() * 1e3;
  std::printf("%s delay=%d optimal=%d pc=%d angles %.1f %.1f %.1f: final %.4f mm, max track %.3f mm, cross-track %.3f mm, "
              "min E %.3g J, peak %.3f N, rms %.3f N, plant PC steps %ld, trajectory PC steps %ld (outflow port %ld) of %ld, "
              "max |f^t| %.3g N\n",
              shape.c_str(), delay, optimal, pc, fig.angles[0] / kDeg, fig.angles[1] / kDeg, fig.angles[2] / kDeg,
              fig.final_error_mm, fig.max_tracking_error_mm, fig.max_cross_track_mm, fig.min_energy, fig.peak_force, fig.rms_force, fig.plant_pc,
              fig.trajectory_pc, fig.outflow_port_pc, fig.finger_steps, fig.max_traj_pc_force);
  return fig;
}
}  // namespace

TEST(SoftObjectSim, PushOnlyFingersAndNoisyTarget) {
  SoftObjectSimOptions o = bench_options("circle");
  o.object.ground_scatter = 0.0;  // an even table: the push direction alone
  o.noise_sd = 1e-4;
  SoftObjectSim sim(o);
  sim.command({-1.0, std::nan(""), 20.0});
  EXPECT_EQ(sim.applied_forces(), (std::vector<double>{0.0, 0.0, 10.0}));
  EXPECT_EQ(sim.counters().negative_commands, 1u);
  EXPECT_EQ(sim.counters().non_finite_commands, 1u);
  EXPECT_EQ(sim.counters().saturated_commands, 1u);
  EXPECT_TRUE(sim.saturated());
  EXPECT_THROW(sim.command({1.0}), std::invalid_argument);
  // Noise statistics of the observation at rest.
  double s = 0, s2 = 0;
  for (int i = 0; i < 4000; ++i) {
    const double x = sim.target_observation().x() - sim.target_truth().x();
    s += x;
    s2 += x * x;
  }
  EXPECT_NEAR(std::sqrt(s2 / 4000 - (s / 4000) * (s / 4000)), 1e-4, 0.05e-4);
  // Finger 3 (240 deg) pushing along its inner normal (60 deg) moves the target that way.
  sim.command({0.0, 0.0, 1.0});
  for (int k = 0; k < 3000; ++k) sim.step(1e-3);
  const Eigen::Vector2d d = sim.target_truth();
  EXPECT_NEAR(std::atan2(d.y(), d.x()) / kDeg, 60.0, 5.0);
  EXPECT_GT(d.norm(), 1e-4);
  EXPECT_GT(sim.finger_velocities()[2], -1e-9);
  EXPECT_EQ(sim.counters().newton_failures, 0u);
}

// The bench's truth is scattered around what the chain knows (docs/internal_point.md,
// "Benches and truth"): every node's table tie and drag (uneven contact, 30 %), the specimen's
// size (1 %), every element's k and c (10 %); the same seed gives the same specimen.
TEST(SoftObjectSim, TruthIsScatteredAroundTheNominalObject) {
  const SoftObjectSimOptions o = bench_options("ellipse");
  const SoftObjectSim sim(o);
  const auto& kg = sim.network().ground_stiffnesses();
  const auto& cg = sim.network().ground_dampings();
  const int n = static_cast<int>(kg.size());
  ASSERT_EQ(n, sim.network().mesh().node_count());
  double sk = 0, sk2 = 0, sc = 0;
  for (int i = 0; i < n; ++i) {
    sk += kg[i] / o.object.ground_stiffness;
    sk2 += std::pow(kg[i] / o.object.ground_stiffness, 2);
    sc += cg[i] / o.object.ground_damping;
  }
  const double mean = sk / n, sd = std::sqrt(sk2 / n - mean * mean);
  EXPECT_NEAR(mean, 1.0, 0.1);  // 81 nodes: the mean's SE is 0.033
  EXPECT_NEAR(sd, 0.3, 0.08);
  EXPECT_NEAR(sc / n, 1.0, 0.1);
  EXPECT_NE(kg[0], kg[1]);
  // The specimen's outline: within a few SD of the drawing, not equal to it.
  const ms::Boundary drawing = ms::make_boundary(nominal_object("ellipse"));
  const ms::Boundary specimen = ms::make_boundary(o.object);
  for (double a : {0.0, M_PI / 2}) {
    const double r = specimen.point(a).norm() / drawing.point(a).norm();
    EXPECT_NE(r, 1.0);
    EXPECT_NEAR(r, 1.0, 0.04);
  }
  EXPECT_EQ(ms::make_boundary(o.object).point(0.3), specimen.point(0.3));  // seeded
  SoftObjectSimOptions other = o;
  other.object.seed = 8;
  EXPECT_NE(ms::make_boundary(other.object).point(0.3), specimen.point(0.3));
  // The uneven table changes the object's static response at the target (what the planner's
  // w = K_t d is computed from) against the nominal, even table of the same mesh.
  Eigen::Matrix2d k[2];
  for (int u = 0; u < 2; ++u) {
    ms::ObjectOptions m = o.object;
    m.parameter_scatter = 0.0;
    m.size_scatter = 0.0;
    m.ground_scatter = u == 0 ? 0.0 : 0.3;
    const ms::Network net = ms::make_object(m);
    k[u] = net.point_stiffness(net.mesh().locate({0, 0}));
  }
  const double dk = (k[1] - k[0]).norm() / k[0].norm();
  std::printf("uneven table (30 %%): condensed stiffness at the target differs by %.2f %%\n", 100 * dk);
  EXPECT_GT(dk, 1e-3);
  EXPECT_LT(dk, 0.3);
}

TEST(SoftObjectSim, CrossTrackDistanceIgnoresLagAndOvershoot) {
  const Eigen::Vector2d a(0, 0), b(0.005, 0.005);
  EXPECT_NEAR(cross_track_distance({0.003, 0.003}, a, b), 0.0, 1e-15);    // lag along the path
  EXPECT_NEAR(cross_track_distance({0.006, 0.006}, a, b), 0.0, 1e-15);    // overshoot
  EXPECT_NEAR(cross_track_distance({0.001, 0.002}, a, b), 0.001 / std::sqrt(2.0), 1e-15);
  EXPECT_NEAR(cross_track_distance({0.003, 0.004}, a, a), 0.005, 1e-15);  // no path: distance to a
}

// On the ellipse the inner normal at 240 deg is tilted ~17 deg from radial (76.7 deg instead
// of 60): the finger pushes the target along its normal, i.e. 32 deg off the (5, 5) mm path
// where the disc's is 15 deg off (why the fixed set tracks worse there, docs/internal_point.md).
TEST(SoftObjectSim, EllipseFingerPushesAlongItsTiltedNormal) {
  SoftObjectSim sim(bench_options("ellipse"));
  const Eigen::Vector2d n = sim.finger_normals()[2];
  EXPECT_NEAR(std::atan2(n.y(), n.x()) / kDeg, 76.7, 0.5);
  sim.command({0.0, 0.0, 0.05});
  for (int k = 0; k < 3000; ++k) sim.step(1e-3);
  const Eigen::Vector2d d = sim.target_truth();
  EXPECT_GT(d.norm(), 1e-4);
  EXPECT_NEAR(std::atan2(d.y(), d.x()) / kDeg, 76.7, 5.0);
}

// Task 2 (fixed 0/120/240 deg), task 3 (optimal, PC off), task 4 (optimal, PC on), on the
// deployment's ellipse.
TEST(ClosedLoop, ChapterVTasks) {
  const Figures fixed = run(false, false);
  const Figures opt = run(true, false);
  const Figures pc = run(true, true);
  // Task 2: the path leaves the straight line (Fig. 5.10's visible error) and observer energy
  // goes negative. Task 3: good tracking, much lower forces than task 2, some energies negative
  // (with the chapter's integral law, FingerPiOptions default).
  EXPECT_GT(fixed.max_cross_track_mm, 0.05);
  EXPECT_GT(fixed.max_cross_track_mm, 3.0 * opt.max_cross_track_mm);
  EXPECT_GT(fixed.max_tracking_error_mm, 1.5 * opt.max_tracking_error_mm);
  EXPECT_LT(fixed.min_energy, -1e-4);
  EXPECT_LT(opt.min_energy, -1e-4);
  EXPECT_LT(opt.max_tracking_error_mm, 0.1);
  EXPECT_LT(opt.rms_force, 0.8 * fixed.rms_force);
  EXPECT_LT(opt.peak_force, fixed.peak_force);
  // Task 4 (the chapter's PC, no reserve): all energies >= 0 at every sample, the plant side
  // does the work; the trajectory side takes back only the few steps' losses that left through
  // its port (passivity.hpp, step 4): f^T in [0, f], not commanded. Final error <= 0.1 mm.
  EXPECT_GE(pc.min_energy, 0.0);
  EXPECT_GT(fixed.min_energy, -1.0);
  EXPECT_GT(pc.plant_pc, 0);
  EXPECT_LT(pc.trajectory_pc, pc.finger_steps / 100);
  EXPECT_EQ(pc.trajectory_pc, pc.outflow_port_pc);  // never by the case test itself
  EXPECT_LE(pc.max_traj_pc_force, pc.peak_pi_force);
  EXPECT_LE(pc.final_error_mm, 0.1);
  // Measured 0.0011 mm (one period), 0.0066 mm (two): this deterministic loop gets a 3x margin
  // on the worse one, the chapter's 0.1 mm is the deployment's success bound.
  EXPECT_LE(pc.final_error_mm, 0.02);
  // The deployment's loop delay: 5 ms bench actuation latency + up to one control period
  // (lockstep). At 3 periods (15 ms) the final error grows to ~0.2 mm: not a margin to spend.
  for (int d : {2}) {
    const Figures pcd = run(true, true, d);
    EXPECT_LE(pcd.final_error_mm, 0.02) << "delay " << d;
    EXPECT_GE(pcd.min_energy, 0.0) << "delay " << d;
    EXPECT_LT(pcd.trajectory_pc, pcd.finger_steps / 100) << "delay " << d;
    EXPECT_LE(pcd.max_traj_pc_force, pcd.peak_pi_force) << "delay " << d;
  }
}

// On the 4 cm disc every contact's push line passes through the target and the optimal pair
// straddles w symmetrically: tasks 3-4 hold, but the fixed set tracks no worse than the optimal
// one (docs/internal_point.md, "Against the chapter").
TEST(ClosedLoop, ChapterVTasksOnTheDisc) {
  const Figures fixed = run(false, false, 1, "circle");
  const Figures opt = run(true, false, 1, "circle");
  const Figures pc = run(true, true, 1, "circle");
  EXPECT_LT(fixed.min_energy, -1e-4);
  EXPECT_LT(opt.min_energy, -1e-4);
  EXPECT_LT(opt.max_tracking_error_mm, 0.1);
  EXPECT_LT(fixed.max_cross_track_mm, 0.1);
  EXPECT_LT(opt.rms_force, 0.8 * fixed.rms_force);
  EXPECT_GE(pc.min_energy, 0.0);
  EXPECT_LT(pc.trajectory_pc, pc.finger_steps / 100);
  EXPECT_LE(pc.max_traj_pc_force, pc.peak_pi_force);
  EXPECT_LE(pc.final_error_mm, 0.1);
}

// The energy reserve (finger_control README) is no longer needed for E >= 0; kept to compare:
// with 1e-5 J the plant side acts earlier and the trajectory side never does (the chapter's
// Fig. 5.19), at an unchanged final error.
TEST(ClosedLoop, EnergyReserveKeepsTheTrajectorySideIdle) {
  const Figures reserve = run(true, true, 1, "ellipse", 1e-5);
  EXPECT_GE(reserve.min_energy, 0.0);
  EXPECT_EQ(reserve.max_traj_pc_force, 0.0);
  EXPECT_EQ(reserve.trajectory_pc, 0);
  EXPECT_LE(reserve.final_error_mm, 0.1);
}
