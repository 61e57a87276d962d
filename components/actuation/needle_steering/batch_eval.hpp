#pragma once
// Batch evaluation of the needle steering law against the exact kinematic model (the
// random-target experiment of seed 000, sec. 6.10.2, Fig. 6.15), without DDS or noise:
// random targets in the far slab of a box-shaped medium, entry at the origin with the zero
// pose (heading +z), closed loop with the model propagated exactly on SE(3), insertion at
// constant u1 with u2 held constant over each step of arc length.
//
// Frame: the entry frame. The medium is |x|, |y| <= medium_half_width, 0 <= z <= medium_length.

#include "actuation/needle_steering/steering_law.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace pliant::needle {

struct BatchOptions {
  int num_targets = 1500;
  std::uint64_t seed = 20240601;
  double medium_half_width = 0.05;  // m (10 x 10 cm cross-section)
  double medium_length = 0.20;      // m
  double slab_z_min = 0.12;         // m: targets in the far 8 cm of the medium
  double slab_z_max = 0.20;         // m
  double kappa = 1.0 / 0.121;       // controller's curvature (1/m)
  double kappa_true_scale = 1.0;    // plant curvature = kappa * kappa_true_scale
  double step_length = 0.5e-3;      // m of arc per control step (u2 piecewise constant)
  double tolerance = 1.0e-3;        // m: "reached" threshold
  State entry_state = State::Zero();  // initial tip state (the paper's Fig. 6.16-6.18 use
                                      // (0, 0, 0, 3, 5, 5 deg))
  // Set law.stop_lead to step_length / 2, i.e. stop at the step nearest to the predicted
  // closest approach instead of the first one after it (halves the stop quantisation).
  bool stop_at_nearest_step = true;
  // Noise-free runs need no stop window.
  SteeringOptions law = [] {
    SteeringOptions o;
    o.stop_window = 1;
    return o;
  }();

  bool IsValid(std::string* why) const;
};

/// Workspace ("trumpet") test in the entry frame: the target is reachable without looping
/// back iff the circular arc tangent to +z at the origin through it has radius >= 1/kappa
/// (any smaller effective curvature is available by spinning the bevel) and arc length
/// <= max_arc_length. Points behind the entry plane (z <= 0) are outside.
bool in_workspace(const Eigen::Vector3d& target, double kappa, double max_arc_length);

struct TargetResult {
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
  bool in_workspace = false;
  double final_error = 0.0;   ///< |p - p_d| where insertion stopped (m)
  double min_error = 0.0;     ///< smallest error over the steps (m)
  double arc_length = 0.0;    ///< inserted length at stop (m)
  int steps = 0;
  int saturated_steps = 0;
  bool left_medium = false;   ///< the tip left the medium box before stopping
  SteeringReason reason = SteeringReason::kNone;
  State final_state = State::Zero();
};

/// One closed-loop insertion from o.entry_state to `target` with options o (o.law.robust
/// selects the robust variant). in_workspace is evaluated in the entry frame. Deterministic.
TargetResult run_target(const Eigen::Vector3d& target, const BatchOptions& o);

/// o.num_targets uniform targets in the slab, from a portable generator (mt19937_64 with
/// 53-bit mantissa extraction), so a seed gives the same targets on every platform.
std::vector<Eigen::Vector3d> sample_targets(const BatchOptions& o);

struct ErrorStats {
  int count = 0;
  int within_tolerance = 0;
  double share_within = 0.0;  ///< within_tolerance / count (0 if count == 0)
  double mean = 0.0, median = 0.0, p95 = 0.0, max = 0.0;  ///< m
};
ErrorStats error_stats(const std::vector<double>& errors, double tolerance);

struct BatchResult {
  std::vector<TargetResult> targets;
  ErrorStats reachable;    ///< targets inside the workspace
  ErrorStats unreachable;  ///< targets outside it, reported apart
  int left_medium = 0;
  int reason_counts[kNumSteeringReasons] = {};  ///< indexed by SteeringReason
};

/// Throws std::invalid_argument if !o.IsValid().
BatchResult run_batch(const BatchOptions& o);

}  // namespace pliant::needle
