#pragma once
// Library-level closed loop of the shape-servoing chain (features -> interaction matrix ->
// servo) around any quasi-static plant r -> contour, one decision per rest, exactly as the
// components sequence it (README.md section 4): for tests, the Jacobian evaluation (receding
// window versus Broyden shadows fed the same pairs, Fig. 5.8) and the figures. Pure Eigen.

#include "actuation/shape_servo/servo_law.hpp"
#include "estimation/interaction_matrix/interaction_estimator.hpp"
#include "estimation/shape_features/fourier_features.hpp"
#include "estimation/shape_features/learned_features.hpp"

#include <functional>
#include <string>
#include <vector>

namespace pliant::dlo {

enum class FeatureKind { kFourier, kLearned };

struct LoopConfig {
  FeatureKind features = FeatureKind::kFourier;
  FourierOptions fourier;
  LearnedOptions learned;
  InteractionOptions interaction;          // the estimator that drives the servo
  std::vector<InteractionOptions> shadows;  // evaluated on the same pairs, not driving
  ShapeServoOptions servo;
  double noise_px = 0.0;                   // Gaussian noise added to every contour point (px)
  std::uint32_t noise_seed = 7;
  int keep_contours_every = 0;             // > 0: store every n-th rest contour (figures)
};

struct LoopResult {
  bool converged = false;
  std::string reason;
  int iterations = 0;
  int init_motions = 0;
  double final_ase_px = 0.0;
  std::vector<double> ase_px;              // at every rest, the first one included
  std::vector<ServoPhase> phases;          // phase at every rest
  std::vector<int> feature_dimension;      // feature dimension at every rest (0: none yet)
  // One-step prediction errors |delta_s - L_prev delta_r| (px) and relative, per accepted
  // pair once an estimate existed: [0] = the driving estimator, [1..] = shadows. The true
  // delta_s comes from the plant (noise-free features when noise_px = 0).
  std::vector<std::vector<double>> prediction_error;
  std::vector<std::vector<double>> prediction_error_relative;
  std::vector<Contour> contours;           // kept rest contours (keep_contours_every)
  std::vector<int> contour_rest_index;     // rest index of each kept contour
  Contour final_contour;
};

using Plant = std::function<Contour(const Pose6&)>;

/// Runs the loop from `start` towards `target` (contour with the plant's K) until CONVERGED or
/// FAILED. Learned features: the learned subspace is fitted to the rest contours, re-learned at
/// every rest (adapt), the estimators remapped with the transition. Throws
/// std::invalid_argument on invalid options (from the libraries).
LoopResult run_loop(const Plant& plant, const Pose6& start, const Contour& target, const LoopConfig& config);

}  // namespace pliant::dlo
