#pragma once
// The bench's compression press (seed 002 §4: "a programmable vertical press with a force
// sensor compressed the cube to about 36 mm, released to about 4 mm, then compressed to 44 mm").
// A foam cube (edge `edge`, the truth's law: neo-Hookean + viscous branch, FoamTruth object
// "cube") stands on the press base (bottom face bonded) under the plate (top face bonded); the
// plate moves at `speed` through the protocol's targets (compression from the touching
// position) and the press's load cell samples force and plate travel at `sample_rate`, tared
// with the plate touching, with Gaussian noise `force_noise`. No gravity (the cube's 0.25 N
// weight is tared away). Truth side: the material is the bench's; only the curve leaves.
//
// Units SI (m, N, s); force > 0 in compression, displacement > 0 downwards.
#include <cstdint>
#include <vector>

#include "hwsim/foam_bench/foam_truth.hpp"

namespace pliant::hwsim {

struct PressOptions {
  FoamMaterial material;                            // the cube's (truth)
  double edge = 0.1;                                // m, cube edge
  int refine = 2;                                   // cube grid (4 refine + 1)^3 nodes
  std::vector<double> targets = {0.036, 0.004, 0.044};  // m, plate travel targets in turn
  double speed = 0.002;                             // m/s, plate speed (120 mm/min)
  double dt = 0.02;                                 // s, FEM step
  double sample_rate = 10.0;                        // Hz, load-cell samples
  double force_noise = 0.005;                       // N, load-cell noise SD
  std::uint64_t noise_seed = 1;
  /// Throws std::invalid_argument naming the bad field.
  void validate() const;
};

struct PressSample {
  double t;             // s
  double displacement;  // m, plate travel from touching (compression > 0)
  double force;         // N, compressive force on the cube (tared, noisy)
};

/// Runs the protocol on a fresh cube; throws std::runtime_error if the truth's solver fails.
std::vector<PressSample> run_press(const PressOptions& options);

}  // namespace pliant::hwsim
