#pragma once
// Closed-loop simulation of one needle insertion, in one process and without DDS, over the
// libraries the needle_insertion deployment runs (so that many seeds can be evaluated in
// seconds):
//   plant       hwsim::NeedleTissueSim (exact SE(3) arcs, insertion-unit limits, encoders),
//   tracker     hwsim::CoilMeasurementModel (the Aurora emulator's distortion, AR(1) noise,
//               latency and TX quantisation, 5-DOF coil coil_offset behind the tip, field
//               volume) and tracker::to_task_frame (the driver's registration and tip offset),
//   estimator   estimation::NeedleEkf fed as the needle_ekf component feeds it (predict with
//               the encoder odometry to the sample time, then a 5-DOF update),
//   controller  needle::SteeringLaw at the control rate on the latest estimate.
// Rates are the deployment's defaults: physics 200 Hz, encoders 100 Hz, tracker 40 Hz,
// control 40 Hz. Left out: DDS latency and the pty's polling jitter. Deterministic per seed.
#include <Eigen/Core>

#include "actuation/needle_steering/reference_trials.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace pliant::needle_mc {

using needle::ReferenceTrial;  // Table 6.1 / 6.2 targets: needle::table_6_1(), table_6_2()
inline Eigen::Vector3d target_m(const ReferenceTrial& t) {
  return Eigen::Vector3d(t.target_mm[0], t.target_mm[1], t.target_mm[2]) * 1e-3;
}

/// The deployment's defaults (needle_insertion.xml; liver = needle_insertion_liver.xml).
struct ClosedLoopOptions {
  bool liver = false;             ///< liver bench: r = 25 cm nominal, depth-varying profile
  std::string noise = "spec";     ///< bench's tracker noise: spec (1 mm / 0.5 deg), paper (3 mm / 1.5 deg), none
  /// The EKF's R: from a device specification (spec = Aurora 5-DOF), never from what the
  /// bench injects; "paper" reproduces the dissertation's simulations (filter told 3 mm).
  std::string filter_noise = "spec";
  /// The bench's documented effects (hwsim TissueEffects defaults; the Aurora's distortion,
  /// AR(1) noise and latency, hwsim::bench_tracker_options). false: the kinematic bench of
  /// issue 3 (white tracker noise, no effects) — for the filter-consistency regressions.
  bool honest_bench = true;
  double speed = 0.001;           ///< m/s insertion speed
  std::string variant = "nominal";  ///< steering law: nominal | robust
  std::vector<double> poles = {80, 40, 0.5};  ///< c w0 zeta
  int stop_window = 3;
  double stop_hysteresis = 0.002;    ///< m
  double max_rotation_speed = 2.0;   ///< rad/s
  double kappa_scale = 1.0;          ///< true mean curvature / the controller's
  double radius_sd = -1.0;           ///< m, run-to-run SD of the true radius; < 0: the deployment's
  Eigen::Vector3d entry_angles_deg{3.0, 5.0, 5.0};  ///< bench entry orientation (alpha beta gamma)
  double max_time = 600.0;           ///< s of sim time before giving up
  double coil_offset = 0.005;        ///< m, coil behind the tip (bench, driver and EKF)
  bool filter_models_coil = true;    ///< false: the EKF takes the report as at the tip (coil_offset 0)
  std::vector<double> process_noise = {1e-10, 1e-10, 1e-10, 1e-6, 1e-6, 3e-6};  ///< EKF Q diagonal
  /// Each prediction starts at the encoder position the last one ended at (the component's
  /// rule); false: re-interpolated from the readbacks (the component before 2026-12-15).
  bool telescoping_odometry = true;
  bool curvature_state = false;      ///< EKF estimates the relative curvature error (7th state)
  double curvature_sd = 0.0035 / 0.121;  ///< its prior SD (1)
  double curvature_psd = 0.0;        ///< its random walk, 1/m (variance per metre inserted)
  /// False (and *why) for an unknown noise/variant name or wrong list sizes.
  bool IsValid(std::string* why) const;
};

struct InsertionOutcome {
  double tip_error = 0.0;        ///< m, true tip to target at the end
  /// m, the dissertation's metric: the last raw tracker sample's tip (registration and tip
  /// offset applied, no filter) to the target.
  double sensor_tip_error = 0.0;
  double rotation_limit_share = 0.0;  ///< share of the control steps whose u2 the law clamped to the limit
  double estimated_error = 0.0;  ///< m, estimated tip to target at the end
  double depth = 0.0;            ///< m inserted
  double duration = 0.0;         ///< s of sim time
  bool stopped = false;          ///< the stop rule fired (else the time limit)
  std::string reason;            ///< stop reason
  std::vector<double> nees;      ///< EKF NEES after each accepted update, in order
  Eigen::Matrix<double, 6, 1> component_nees = Eigen::Matrix<double, 6, 1>::Zero();  ///< mean e_i^2 / P_ii
  std::vector<Eigen::Matrix<double, 6, 1>> state_ratio;  ///< e_i^2 / P_ii after each accepted update
  int gated = 0;                 ///< updates refused by the innovation gate
  double true_curvature_scale = 1.0;       ///< needle's mean curvature over the filter's nominal
  double estimated_curvature_scale = 1.0;  ///< the EKF's curvature_scale() at the end (1: 6-state)
  double curvature_scale_sd = 0.0;         ///< its SD at the end
};

/// One insertion towards target_m (task frame, m). The seed draws the needle's curvature
/// (bench) and, with seed + 1, the tracker noise, as the deployment's `seed` arg does.
/// Throws std::invalid_argument if !o.IsValid().
InsertionOutcome run_insertion(const ClosedLoopOptions& o, const Eigen::Vector3d& target_m, std::uint64_t seed);

/// Seed of run r (0-based) towards target number `target_index` (0-based) of a Monte Carlo
/// from `base`: base + 1000 r + 10 target_index. Every insertion of an ensemble must have
/// its own seed: the seed fixes the curvature draw and the whole tracker-noise sequence, so
/// two targets run with the same seed see the same noise at every update, and their NEES
/// are far from independent (with the 9 Table 6.1 targets x 10 seeds that made the
/// ensemble of 90 worth ~10 runs, and the per-update 95 % region of 90 far too narrow).
/// Seeds are spaced by 10, so that no run's tracker stream (seed + 1) is another's curvature
/// stream. same_seeds: base + 1000 r for every target (needle_mc before 2026-12-15).
inline std::uint64_t insertion_seed(std::uint64_t base, int r, int target_index, bool same_seeds = false) {
  return base + 1000u * static_cast<std::uint64_t>(r) + (same_seeds ? 0u : 10u * static_cast<std::uint64_t>(target_index));
}

/// Ensemble NEES of R runs (Bar-Shalom, Li, Kirubarajan 2001, sec. 5.4.2): at update k,
/// R times the mean over the runs is chi2(6R) for a consistent filter, so the 95 % region
/// of the run mean is [chi2_{6R}(0.025), chi2_{6R}(0.975)] / R. Runs are cut to the
/// shortest of the runs with at least min_updates updates; shorter ones (an insertion the
/// steering stopped at the entry) are left out and counted in `excluded`.
struct NeesSummary {
  int runs = 0;
  int excluded = 0;               ///< runs with fewer than min_updates updates
  std::size_t updates = 0;        ///< per run, after cutting to the shortest
  double mean = 0.0;              ///< over updates and runs (6 for a consistent filter)
  double step_lo = 0.0, step_hi = 0.0;  ///< 95 % region of one update's ensemble mean
  double share_inside = 0.0;      ///< of the updates whose ensemble mean is inside it
  std::vector<double> profile;    ///< ensemble mean at 10 evenly spaced updates
};
NeesSummary ensemble_nees(const std::vector<std::vector<double>>& runs, std::size_t min_updates = 100);

}  // namespace pliant::needle_mc
