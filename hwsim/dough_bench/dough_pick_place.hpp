#pragma once
// Simulation set 2 (seed 000 ch. III, pick-and-place) in one process, without DDS: three
// fingers (the bench's arms at 0, 120, 240 deg) under the gripper's closing force
// f_n = M g / (3 mu) = 1.78 N and rails (GripperOptions), with or without the three shape
// controllers holding sigma_i on the initial circle. The same model as
// deployments/dough_pick_place.xml; dough_eval prints and plots it, dough_pick_place_test pins
// it (docs/dough.md, "Simulation set 2").

#include <Eigen/Core>

#include <cstdint>
#include <vector>

#include "hwsim/dough_bench/dough_sim.hpp"

namespace pliant::hwsim {

struct PickPlaceOptions {
  bool shape_control = true;
  bool robust = true;       // Delta v (eq. 3.25)
  // G^ off by default, as in dough_pick_place.xml: the momentum observer takes the gripper's
  // closing force (the drive adds it; the controller does not know it) for an unmodelled load
  // and cancels it, and a finger then pulls (docs/dough.md).
  double g_observer = 0.0;
  double duration = 10.0;   // s
  bool one_sample_delay = false;  // each torque acts one control period late (docs/dough.md "Clock")
  mass_spring::RingTriangulation triangulation = DoughSimOptions{}.triangulation;  // the bench's mesh
};

struct PickPlaceRun {
  std::vector<double> t, shape_mm;  // every 0.1 s
  std::vector<Eigen::Vector2d> boundary0, boundary, contacts;
  double shape_end_mm = 0, shape_max_mm = 0, rms_end_mm = 0;
  double grip_end = 0, grip_min = 0;  // N, the smallest finger's inward normal force: at the end, over the run
  std::uint64_t newton_failures = 0, ik_failures = 0;
};

/// The smallest finger's inward normal force on the dough, towards the contacts' centroid
/// (N; < 0: a finger pulls).
double grip_force(const DoughSim& sim);

/// One run of set 2 at 100 Hz (the bench's arm-mass scatter of seed 1). Throws
/// std::invalid_argument for a duration that is not finite and > 0.
PickPlaceRun run_pick_place(const PickPlaceOptions& options);

}  // namespace pliant::hwsim
