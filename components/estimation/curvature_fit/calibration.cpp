#include "estimation/curvature_fit/calibration.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

namespace pliant::curvature_fit {

namespace {

std::string fmt(const char* format, double value) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, value);
  return buf;
}

// Lag-1 autocorrelation rho of the noise in the in-plane point-to-circle residuals, points in
// arrival order, from differences so that a smooth misfit (a path that is not one arc, which
// the split-half check exists to catch) does not pass for correlated noise. For AR(1) noise
// of variance s2, D(L) = mean (r[k+L] - r[k])^2 = 2 s2 (1 - rho^L): D(1) = 2 s2 (1 - rho), and
// at a lag far beyond the correlation length D(kLag) = 2 s2, so 1 - rho = D(1) / D(kLag)
// (precise to a few % over a few hundred points, where the lag-2 / lag-1 ratio is not). kLag =
// 20 samples: 5x a tracker's correlation length (4 frames at 40 Hz) and 0.5 mm of arc at
// 1 mm/s, over which a misfit adds nothing. Residuals beyond 4 sigma (tracker outliers, which
// the robust loss down-weights) are clipped first. Clamped to [0, 0.95]: a negative estimate
// is noise around 0, and the cap bounds the inflation at ~6.2.
double residual_lag1(const std::vector<Eigen::Vector3d>& points, const CircleFitSummary& fit) {
  constexpr size_t kLag = 20;
  if (points.size() < 4 * kLag || !fit.center.allFinite() || !fit.normal.allFinite() || !std::isfinite(fit.radius))
    return std::numeric_limits<double>::quiet_NaN();
  const double sigma = std::isfinite(fit.sigma_hat) && fit.sigma_hat > 0.0 ? fit.sigma_hat : fit.rms_residual;
  const double clip = std::isfinite(sigma) && sigma > 0.0 ? 4.0 * sigma : std::numeric_limits<double>::infinity();
  std::vector<double> r;
  r.reserve(points.size());
  for (const auto& p : points) {
    Eigen::Vector3d d = p - fit.center;
    d -= d.dot(fit.normal) * fit.normal;
    r.push_back(std::clamp(d.norm() - fit.radius, -clip, clip));
  }
  double d1 = 0.0, dl = 0.0;
  for (size_t i = 0; i + kLag < r.size(); ++i) {
    d1 += (r[i + 1] - r[i]) * (r[i + 1] - r[i]);
    dl += (r[i + kLag] - r[i]) * (r[i + kLag] - r[i]);
  }
  if (!(dl > 0.0)) return 0.0;
  return std::clamp(1.0 - d1 / dl, 0.0, 0.95);
}

}  // namespace

bool CalibrationOptions::IsValid(std::string* why) const {
  auto fail = [why](const std::string& msg) {
    if (why != nullptr) *why = msg;
    return false;
  };
  std::string fit_why;
  if (!fit.IsValid(&fit_why)) return fail("fit." + fit_why);
  if (!(min_depth >= 0.0) || !std::isfinite(min_depth)) {
    return fail("min_depth must be finite and >= 0 (m), got " + fmt("%g", min_depth));
  }
  if (!(min_depth_span >= 0.0) || !std::isfinite(min_depth_span)) {
    return fail("min_depth_span must be finite and >= 0 (m), got " + fmt("%g", min_depth_span));
  }
  if (!(max_curvature_mismatch_z > 0.0)) {
    return fail("max_curvature_mismatch_z must be > 0 (+inf disables the check), got " +
                fmt("%g", max_curvature_mismatch_z));
  }
  if (!(max_rms_residual > 0.0)) {
    return fail("max_rms_residual must be > 0 (m; +inf disables the check), got " +
                fmt("%g", max_rms_residual));
  }
  if (min_insertions < 1) {
    return fail("min_insertions must be >= 1, got " + std::to_string(min_insertions));
  }
  return true;
}

CurvatureCalibration::CurvatureCalibration(const CalibrationOptions& options)
    : options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) {
    throw std::invalid_argument("CurvatureCalibration: invalid options: " + why);
  }
}

void CurvatureCalibration::begin_insertion() {
  if (open_) ++aborted_;
  open_ = true;
  points_.clear();
  depths_.clear();
  shallow_ = 0;
  nonfinite_ = 0;
  min_depth_kept_ = std::numeric_limits<double>::infinity();
  max_depth_kept_ = -std::numeric_limits<double>::infinity();
}

bool CurvatureCalibration::add_point(const Eigen::Vector3d& position, double depth) {
  if (!open_) {
    ++outside_;
    return false;
  }
  if (!position.allFinite() || !std::isfinite(depth)) {
    ++nonfinite_;
    return false;
  }
  if (depth < options_.min_depth) {
    ++shallow_;
    return false;
  }
  points_.push_back(position);
  depths_.push_back(depth);
  min_depth_kept_ = std::min(min_depth_kept_, depth);
  max_depth_kept_ = std::max(max_depth_kept_, depth);
  return true;
}

void CurvatureCalibration::abort_insertion() {
  if (!open_) return;
  open_ = false;
  ++aborted_;
  points_.clear();
  depths_.clear();
}

std::optional<InsertionResult> CurvatureCalibration::end_insertion() {
  if (!open_) return std::nullopt;
  open_ = false;
  InsertionResult ins;
  ins.index = static_cast<int>(insertions_.size());
  ins.num_points_kept = static_cast<int>(points_.size());
  ins.num_points_shallow = shallow_;
  ins.num_points_nonfinite = nonfinite_;
  ins.depth_span = points_.empty() ? 0.0 : max_depth_kept_ - min_depth_kept_;

  // Cheap checks first: an insertion that cannot qualify is not worth a fit.
  if (ins.num_points_kept < options_.fit.min_points) {
    ins.reason = "too few points deeper than min_depth: " + std::to_string(ins.num_points_kept) +
                 " < " + std::to_string(options_.fit.min_points);
  } else if (ins.depth_span < options_.min_depth_span) {
    ins.reason = "depth span " + fmt("%.4g", ins.depth_span) + " m < min_depth_span " +
                 fmt("%.4g", options_.min_depth_span) + " m";
  } else {
    ins.fit = fit_circle(points_, options_.fit);
    ins.residual_lag1 = residual_lag1(points_, ins.fit);
    if (std::isfinite(ins.residual_lag1))
      ins.se_inflation = std::sqrt((1.0 + ins.residual_lag1) / (1.0 - ins.residual_lag1));
    ins.radius_se = ins.fit.radius_se * ins.se_inflation;
    if (!ins.fit.ok()) {
      ins.reason = std::string("fit ") + to_string(ins.fit.status) + ": " + ins.fit.message;
    } else if (ins.fit.rms_residual > options_.max_rms_residual) {
      ins.reason = "RMS residual " + fmt("%.4g", ins.fit.rms_residual) + " m > max_rms_residual " +
                   fmt("%.4g", options_.max_rms_residual) + " m: path is not one circular arc";
    } else if (!split_half_consistent(&ins)) {
      char buf[200];
      std::snprintf(buf, sizeof buf,
                    "curvature changes along the insertion: %.4g +- %.2g (shallow half) vs "
                    "%.4g +- %.2g 1/m (deep half), %.1f SE > %.1f",
                    ins.half_curvature[0], ins.half_curvature_se[0], ins.half_curvature[1],
                    ins.half_curvature_se[1], ins.curvature_mismatch_z,
                    options_.max_curvature_mismatch_z);
      ins.reason = buf;
    } else {
      ins.accepted = true;
    }
  }
  points_.clear();
  depths_.clear();
  insertions_.push_back(ins);
  return ins;
}

bool CurvatureCalibration::split_half_consistent(InsertionResult* ins) const {
  if (!std::isfinite(options_.max_curvature_mismatch_z)) return true;
  // Halves by depth, not by arrival order: the insertion unit may pause or back off.
  std::vector<size_t> order(points_.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [this](size_t a, size_t b) { return depths_[a] < depths_[b]; });
  const size_t mid = order.size() / 2;
  if (static_cast<int>(mid) < options_.fit.min_points) return true;  // too short to test
  CircleFitOptions half_options = options_.fit;
  half_options.min_curvature_significance = 0.0;  // a nearly straight half still has a kappa
  for (int h = 0; h < 2; ++h) {
    std::vector<Eigen::Vector3d> half;
    for (size_t k = (h == 0 ? 0 : mid); k < (h == 0 ? mid : order.size()); ++k) {
      half.push_back(points_[order[k]]);
    }
    // In the whole insertion's plane: a half's own SVD plane is unreliable when its sagitta
    // (~5 mm over 70 mm) is comparable to the tracker noise, and a wrong plane flips the sign.
    const CircleFitSummary f = fit_circle_in_plane(ins->fit.plane, half, half_options);
    double kappa = f.curvature;
    if (f.center.allFinite() && std::isfinite(kappa)) {
      // Bending the same way as the whole insertion iff the half's centre lies on the same
      // side of the half's points as the overall centre.
      Eigen::Vector3d m = Eigen::Vector3d::Zero();
      for (const auto& q : half) m += q / static_cast<double>(half.size());
      if ((f.center - m).dot(ins->fit.center - m) < 0.0) kappa = -kappa;
    }
    ins->half_curvature[static_cast<size_t>(h)] = kappa;
    ins->half_curvature_se[static_cast<size_t>(h)] = f.curvature_se;
  }
  // The halves' noise is as correlated as the whole insertion's.
  for (double& se : ins->half_curvature_se) se *= ins->se_inflation;
  double se0 = ins->half_curvature_se[0], se1 = ins->half_curvature_se[1];
  // The halves have equal length and noise, hence nearly equal curvature SEs: a half whose
  // SE is unavailable (near-straight, r not identifiable) borrows the other's.
  if (!std::isfinite(se0)) se0 = se1;
  if (!std::isfinite(se1)) se1 = se0;
  const double k0 = ins->half_curvature[0], k1 = ins->half_curvature[1];
  if (!std::isfinite(se0) || !std::isfinite(k0) || !std::isfinite(k1)) return true;
  const double se = std::hypot(se0, se1);
  ins->curvature_mismatch_z = se > 0.0 ? std::abs(k0 - k1) / se
                                       : (k0 == k1 ? 0.0 : std::numeric_limits<double>::infinity());
  return ins->curvature_mismatch_z <= options_.max_curvature_mismatch_z;
}

void CurvatureCalibration::reset() {
  open_ = false;
  points_.clear();
  depths_.clear();
  insertions_.clear();
  outside_ = 0;
  aborted_ = 0;
  shallow_ = 0;
  nonfinite_ = 0;
}

CalibrationResult CurvatureCalibration::result() const {
  CalibrationResult res;
  res.insertions = insertions_;
  res.num_insertions = static_cast<int>(insertions_.size());
  res.num_points_outside_insertion = outside_;
  res.num_aborted_insertions = aborted_;

  std::vector<double> r, se;
  for (const auto& ins : insertions_) {
    if (!ins.accepted) continue;
    r.push_back(ins.fit.radius);
    se.push_back(ins.radius_se);
  }
  res.num_accepted = static_cast<int>(r.size());
  const double n = static_cast<double>(r.size());
  if (!r.empty()) {
    double sum = 0.0, sum_se2 = 0.0;
    for (size_t i = 0; i < r.size(); ++i) {
      sum += r[i];
      sum_se2 += se[i] * se[i];
    }
    res.mean_radius = sum / n;
    res.rms_fit_se = std::sqrt(sum_se2 / n);
    res.curvature = 1.0 / res.mean_radius;
  }
  if (r.size() >= 2) {
    double ss = 0.0;
    for (double x : r) ss += (x - res.mean_radius) * (x - res.mean_radius);
    res.radius_sd = std::sqrt(ss / (n - 1.0));
    res.radius_sem = res.radius_sd / std::sqrt(n);
    res.curvature_se = res.radius_sem / (res.mean_radius * res.mean_radius);
    res.excess_sd = std::sqrt(std::max(0.0, res.radius_sd * res.radius_sd -
                                                res.rms_fit_se * res.rms_fit_se));
  } else if (r.size() == 1) {
    // One insertion: the only available uncertainty is its own fit SE, which ignores
    // run-to-run variation; it is reported, but result().ok stays false below 2 insertions
    // unless min_insertions was set to 1 deliberately.
    res.radius_sem = se[0];
    res.curvature_se = se[0] / (res.mean_radius * res.mean_radius);
  }
  if (res.num_accepted >= options_.min_insertions) {
    res.ok = true;
  } else {
    res.message = std::to_string(res.num_accepted) + " accepted insertion(s) of " +
                  std::to_string(res.num_insertions) + ", need " +
                  std::to_string(options_.min_insertions);
  }
  return res;
}

std::string CalibrationResult::BriefReport() const {
  char buf[320];
  std::snprintf(buf, sizeof buf,
                "Curvature calibration: %s, %d/%d insertions, mean r = %.5g m (SD %.3g, SEM %.3g), "
                "kappa = %.5g +- %.3g 1/m",
                ok ? "OK" : "NOT_OK", num_accepted, num_insertions, mean_radius, radius_sd,
                radius_sem, curvature, curvature_se);
  std::string s = buf;
  if (!ok && !message.empty()) s += " (" + message + ")";
  return s;
}

std::string CalibrationResult::FullReport() const {
  std::ostringstream o;
  o << BriefReport() << "\n";
  o << "  fit-noise SE (RMS over insertions) " << fmt("%.4g", rms_fit_se) << " m, excess SD "
    << fmt("%.4g", excess_sd) << " m\n";
  o << "  points outside an insertion " << num_points_outside_insertion
    << ", aborted insertions " << num_aborted_insertions << "\n";
  for (const auto& ins : insertions) {
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "  #%d %s kept %d (shallow %d, non-finite %d), span %.4g m, r = %.5g +- %.2g m, "
                  "rms %.3g m, noise lag-1 %.2f (SE x %.2f), split-half z %.2f",
                  ins.index, ins.accepted ? "accepted" : "REJECTED", ins.num_points_kept,
                  ins.num_points_shallow, ins.num_points_nonfinite, ins.depth_span,
                  ins.fit.radius, ins.radius_se, ins.fit.rms_residual, ins.residual_lag1,
                  ins.se_inflation, ins.curvature_mismatch_z);
    o << buf;
    if (!ins.accepted) o << ": " << ins.reason;
    o << "\n";
  }
  return o.str();
}

}  // namespace pliant::curvature_fit
