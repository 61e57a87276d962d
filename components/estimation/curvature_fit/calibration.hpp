#pragma once
// The curvature-calibration protocol of seed 000 (ch. VI): several insertions of the same
// needle, each without shaft rotation to a fixed depth (150 mm at 1 mm/s in the reference
// work); each insertion is fitted with fit_circle() and the radii are combined into a mean,
// its spread over insertions, and kappa = 1 / mean radius. Reference result: mean radius
// 12.1 cm, SD 0.35 cm over 10 trials.
//
// Units: metres (positions, depths, radii), 1/m (curvature). Not thread-safe: feed it from
// one thread (the component's activity).

#include <Eigen/Core>
#include <array>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "estimation/curvature_fit/circle_fit.hpp"

namespace pliant::curvature_fit {

struct CalibrationOptions {
  CircleFitOptions fit;  // per-insertion circle fit
  // Points shallower than this are ignored: at entry the tip dimples the surface and the
  // bevel has not yet engaged the tissue, so the path is not yet the steady-state arc.
  double min_depth = 0.010;  // m
  // An insertion whose kept points cover less depth than this is rejected: on a short arc
  // the radius is poorly determined (its SE grows roughly as 1/arc_length^2).
  double min_depth_span = 0.050;  // m
  // An insertion whose plain RMS point-to-circle residual exceeds this is rejected: the path
  // was not one circular arc (e.g. the shaft rotated). Generous against tracker outliers.
  double max_rms_residual = 0.010;  // m
  // Constant-curvature check: the kept points are split at the median depth, each half is
  // fitted in the insertion's plane, and the insertion is rejected when the two signed
  // curvatures differ by more than this many combined SEs. It catches a bevel rotated
  // mid-insertion: a single circle fits such an S-curve with a plausible RMS residual
  // (~2 mm) but a radius off by ~1.5x. Simulated (seed 000 two-curve run, flip at 60 mm of
  // 170 mm): z ~ 17 at 1 mm noise, ~ 9 at 2 mm, ~ 6 at 3 mm (86 % caught); good insertions
  // exceeded 4 once in 1600 at 3 mm noise (white noise, one point per mm). +inf disables the
  // check. The SEs are those of serially correlated noise (InsertionResult::se_inflation):
  // with the fit's white-noise SEs, a tracker whose noise is correlated over frames (an
  // Aurora's; the bench's AR(1), tau = 0.1 s, lag-1 0.78 at 40 Hz) made this bound ~1.8 true
  // SEs and rejected ~8 % of good insertions. With one point per mm the noise estimate's lag
  // spans 20 mm of arc, where a flip's misfit counts partly as noise (the 1 mm flip: z 15.7
  // -> 6.8); at the tracker's 40 Hz (25 um per frame at 1 mm/s) it does not (AR(1) noise,
  // 0.2 mm steps: z 10.1, SE factor 3.4 against 2.6-3.3 for good insertions).
  double max_curvature_mismatch_z = 5.0;
  // Accepted insertions needed for result().ok (2 is the minimum for an SD).
  int min_insertions = 2;

  // False (and *why names the field, "fit.<field>" for the nested options) when invalid.
  bool IsValid(std::string* why) const;
};

struct InsertionResult {
  int index = -1;  // 0-based, in the order the insertions ended
  bool accepted = false;
  std::string reason;  // why rejected; empty when accepted
  int num_points_kept = 0;
  int num_points_shallow = 0;    // depth < min_depth
  int num_points_nonfinite = 0;  // NaN/inf position or depth: dropped
  double depth_span = 0.0;       // m, max - min depth of the kept points
  // Serial correlation of the tracker noise. The circle fit's SEs assume independent points;
  // consecutive tracker samples are not (the noise of an Aurora, and of the bench's emulator,
  // is correlated over a few frames). residual_lag1 is the lag-1 autocorrelation of the noise
  // in the whole fit's point-to-circle residuals in arrival order, estimated from their lag-1
  // and lag-20 differences so that a smooth misfit does not count as noise (clamped to
  // [0, 0.95]; NaN when no fit ran or under 80 points kept: factor 1), and se_inflation = sqrt((1 + rho) / (1 - rho)) the AR(1) factor by which the
  // variance of an average (and of the fit's smooth functionals: radius, a half's curvature)
  // exceeds the independent-sample one. radius_se = fit.radius_se * se_inflation; the
  // split-half SEs carry the same factor.
  double residual_lag1 = std::numeric_limits<double>::quiet_NaN();
  double se_inflation = 1.0;
  double radius_se = std::numeric_limits<double>::quiet_NaN();  // m
  // Split-half check (NaN when not run): signed curvatures of the shallow and deep halves
  // (positive = bending the same way as the whole insertion), their SEs, and
  // |k0 - k1| / sqrt(se0^2 + se1^2).
  std::array<double, 2> half_curvature{{std::numeric_limits<double>::quiet_NaN(),
                                        std::numeric_limits<double>::quiet_NaN()}};
  std::array<double, 2> half_curvature_se{{std::numeric_limits<double>::quiet_NaN(),
                                           std::numeric_limits<double>::quiet_NaN()}};
  double curvature_mismatch_z = std::numeric_limits<double>::quiet_NaN();
  CircleFitSummary fit;          // empty (kTooFewPoints) if no fit was attempted
};

struct CalibrationResult {
  bool ok = false;      // at least min_insertions accepted
  std::string message;  // why not ok
  int num_insertions = 0;  // ended insertions (accepted or not)
  int num_accepted = 0;
  // Over accepted insertions (unweighted, as in the reference protocol: the run-to-run
  // variation, not the per-fit noise, dominates).
  double mean_radius = std::numeric_limits<double>::quiet_NaN();  // m
  double radius_sd = std::numeric_limits<double>::quiet_NaN();    // m, sample SD (n - 1)
  double radius_sem = std::numeric_limits<double>::quiet_NaN();   // m, radius_sd / sqrt(n)
  // kappa = 1 / mean_radius; curvature_se = radius_sem / mean_radius^2 (delta method).
  double curvature = std::numeric_limits<double>::quiet_NaN();     // 1/m
  double curvature_se = std::numeric_limits<double>::quiet_NaN();  // 1/m
  // RMS of the per-insertion fit SEs (InsertionResult::radius_se, serial correlation
  // included): the part of radius_sd explained by tracker noise.
  double rms_fit_se = std::numeric_limits<double>::quiet_NaN();  // m
  // sqrt(max(0, radius_sd^2 - rms_fit_se^2)): variation of the needle path itself between
  // insertions (tissue, needle), beyond what the fits' noise accounts for.
  double excess_sd = std::numeric_limits<double>::quiet_NaN();  // m
  std::vector<InsertionResult> insertions;  // all ended insertions, in order

  long num_points_outside_insertion = 0;  // add_point() with no insertion open: ignored
  int num_aborted_insertions = 0;         // abort_insertion() or begin_insertion() twice

  std::string BriefReport() const;
  std::string FullReport() const;  // adds one line per insertion
};

class CurvatureCalibration {
 public:
  // Throws std::invalid_argument (naming the field) if !options.IsValid().
  explicit CurvatureCalibration(const CalibrationOptions& options = CalibrationOptions());

  // Starts collecting an insertion. If one is already open it is discarded and counted as
  // aborted: a missed "end" means its extent is unknown and its points are suspect.
  void begin_insertion();
  // One tracked tip position (m, world frame) at insertion depth `depth` (m, from the entry
  // point along the insertion axis). Returns true if the point was kept. Points outside an
  // insertion, shallower than min_depth, or non-finite are dropped and counted.
  bool add_point(const Eigen::Vector3d& position, double depth);
  // Fits and validates the open insertion and records it; nullopt if none was open.
  std::optional<InsertionResult> end_insertion();
  // Discards the open insertion (if any) without recording it.
  void abort_insertion();
  bool in_insertion() const { return open_; }

  // Combination over the insertions ended so far.
  CalibrationResult result() const;
  const std::vector<InsertionResult>& insertions() const { return insertions_; }
  const CalibrationOptions& options() const { return options_; }
  // Forgets all insertions and counters.
  void reset();

 private:
  // Runs the split-half constant-curvature check on the open insertion; false = reject.
  bool split_half_consistent(InsertionResult* ins) const;

  CalibrationOptions options_;
  bool open_ = false;
  std::vector<Eigen::Vector3d> points_;
  std::vector<double> depths_;
  double min_depth_kept_ = 0.0;
  double max_depth_kept_ = 0.0;
  int shallow_ = 0;
  int nonfinite_ = 0;
  std::vector<InsertionResult> insertions_;
  long outside_ = 0;
  int aborted_ = 0;
};

}  // namespace pliant::curvature_fit
