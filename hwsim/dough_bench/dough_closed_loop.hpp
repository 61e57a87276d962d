#pragma once
// Simulation set 1 (seed 000 ch. III-IV) in one process, without DDS: n contacts on the dough
// bench's physics (DoughSim, 10 ms implicit steps), the planner's sigma_i (plan_contacts, once,
// from the initial contacts), one ContactController per arm on its specification
// (ring_mounted, the unscaled link masses), sample-and-hold torques. What the deployment
// dough_shape_control.xml runs, minus the transport. dough_eval prints and plots it,
// dough_closed_loop_test and shape_controller_test pin it (docs/dough.md).

#include <Eigen/Core>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "actuation/shape_controller/shape_control.hpp"
#include "hwsim/dough_bench/dough_sim.hpp"
#include "planning/contact_planner/target_curve.hpp"

namespace pliant::hwsim {

struct ClosedLoopOptions {
  int contacts = 12;  // n, must divide the boundary node count (rings.back())
  /// "ellipse" (semi-axes 0.05 / 0.032 m), "diamond" (vertices at 0.05 m), both of area
  /// 0.005 m^2, or "file" (target_file: TargetCurve::FromContourFile).
  std::string target = "ellipse";
  std::string target_file;
  /// "optimisation" (ch. III: PD to c(sigma_i)) or "estimation" (ch. IV: the sigma^ estimator,
  /// started at sigma_i; the RMS is then taken to c(sigma^)).
  std::string planner = "optimisation";
  double duration = 200.0;  // s of sim time
  /// The plant: DoughMaterial::Nominal() or, task 2, DoughMaterial::Perturbed().
  DoughMaterial material = DoughMaterial::Nominal();
  // The bench's mesh and arms (DoughSimOptions; the rest of it stays at its defaults).
  std::vector<int> rings = DoughSimOptions{}.rings;
  mass_spring::RingTriangulation triangulation = DoughSimOptions{}.triangulation;
  int elbow = DoughSimOptions{}.elbow;  // +1 or -1, the arms' and the controllers' elbow branch
  /// The arms as built: each link mass times exp(mass_scatter * N(0, 1)) drawn from
  /// std::mt19937_64(seed), m1, m2 of arm 0 first (the bench component's scatter with its
  /// seed:=1). 0: every arm as specified.
  double mass_scatter = 0.05;
  std::uint64_t seed = 1;
  /// Every controller's law: robust.enabled is Delta v (eq. 3.25) on / off, g_observer the
  /// G^ observer's gain (0: G^ = 0), robust.lambda, anchor (ch. IV), ...
  shape_controller::ControllerOptions controller;
  contact_planner::PlanOptions plan;  // corners on / off
  /// Control every control_every physics steps (1: 100 Hz; the torque is held in between).
  int control_every = 1;
  /// Each torque acts one control period after the joint state it was computed from (the
  /// deployment's frame-to-command latency, docs/dough.md "Clock"); false: at once.
  bool one_sample_delay = false;
  /// reached_s is the first time the RMS contact error is <= tolerance (m).
  double tolerance = 1e-4;
  bool IsValid(std::string* why = nullptr) const;
};

/// The state before the controllers' update at each physics step (for a caller's trace).
struct ClosedLoopState {
  long step = 0;  // physics steps done; sim.time() = step * kClosedLoopStep
  const DoughSim& sim;
  const std::vector<shape_controller::ContactController>& controllers;
  const std::vector<contact_planner::FootPoint>& plan;  // sigma_i and c(sigma_i) per contact
  const contact_planner::TargetCurve& curve;
  bool estimation = false;
};

struct ClosedLoopRun {
  // Every 0.1 s of sim time (after each 10th step): RMS contact error (mm), |area - target
  // area| (m^2), the largest contact force at that step (N).
  std::vector<double> t, rms_mm, area_error_m2, peak_force_N;
  std::vector<Eigen::Vector2d> boundary0, boundary;  // the boundary at the start and at the end
  std::vector<Eigen::Vector2d> contacts, targets;    // at the end; targets c(sigma_i), or c(sigma^)
  std::vector<double> sigma_planned, sigma_end;      // sigma_i; sigma^ at the end (= sigma_i, ch. III)
  double rms_end_mm = 0;
  double reached_s = -1;       // first time RMS <= tolerance; -1: never
  double area_m2 = 0;          // the dough's area at the end
  double area_signed_m2 = 0;   // area_m2 - target area
  double dissimilarity_mm = 0; // eq. 4.41: RMS distance of the free boundary nodes to the target (NaN: none)
  double peak_force_N_max = 0; // largest contact force over the run
  double target_area_m2 = 0;
  std::uint64_t ik_failures = 0, newton_failures = 0;
};

/// The physics step (s): the bench's.
inline constexpr double kClosedLoopStep = 0.01;

/// The target curve options.target names. Throws std::invalid_argument (an unknown name) or
/// std::runtime_error (a contour file refused).
contact_planner::TargetCurve closed_loop_curve(const ClosedLoopOptions& options);

/// One run. on_step, when set, sees the state before each step's control. Throws
/// std::invalid_argument naming the field for options that are not IsValid, and what
/// closed_loop_curve throws. The run is deterministic (the same options give the same bits).
ClosedLoopRun run_closed_loop(const ClosedLoopOptions& options,
                              const std::function<void(const ClosedLoopState&)>& on_step = {});

}  // namespace pliant::hwsim
