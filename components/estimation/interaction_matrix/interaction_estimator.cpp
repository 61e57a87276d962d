#include "estimation/interaction_matrix/interaction_estimator.hpp"

#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace pliant::dlo {

const char* to_string(EstimatorMode mode) {
  switch (mode) {
    case EstimatorMode::kInitialising: return "initialising";
    case EstimatorMode::kRecedingWindow: return "receding_window";
    case EstimatorMode::kWindowExtended: return "window_extended";
    case EstimatorMode::kTikhonov: return "tikhonov";
    case EstimatorMode::kBroyden: return "broyden";
  }
  return "?";
}

bool InteractionOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (window < 6) return fail("window must be >= 6 (6 gripper DOF), got " + std::to_string(window));
  if (max_window < window) return fail("max_window must be >= window");
  if (min_pairs < 1 || min_pairs > window) return fail("min_pairs must be in [1, window]");
  if (min_pairs < 6 && deficiency == Deficiency::kExtend)
    return fail("min_pairs < 6 needs Tikhonov regularisation (deficiency tikhonov or extend_then_tikhonov)");
  if (!(length_scale > 0.0 && std::isfinite(length_scale))) return fail("length_scale must be > 0");
  if (!(min_rcond > 0.0 && min_rcond < 1.0)) return fail("min_rcond must be in (0, 1)");
  if (!(tikhonov > 0.0 && std::isfinite(tikhonov))) return fail("tikhonov must be > 0");
  if (!(min_motion >= 0.0)) return fail("min_motion must be >= 0");
  if (!(broyden_beta > 0.0 && broyden_beta < 2.0)) return fail("broyden_beta must be in (0, 2)");
  return true;
}

InteractionEstimator::InteractionEstimator(const InteractionOptions& options) : options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("InteractionOptions: " + why);
}

Vector6 InteractionEstimator::scale(const Vector6& dr) const {
  Vector6 s = dr;
  const double l = options_.length_scale;
  s(0) /= l;
  s(1) /= l;
  s(3) /= l;
  s(4) /= l;
  return s;
}

Eigen::MatrixXd InteractionEstimator::L() const {
  if (!valid_) return {};
  Eigen::MatrixXd L = Ls_;
  const double l = options_.length_scale;
  for (int c : {0, 1, 3, 4}) L.col(c) /= l;
  return L;
}

Eigen::VectorXd InteractionEstimator::predict(const Vector6& dr) const {
  if (!valid_) throw std::logic_error("InteractionEstimator::predict: no estimate yet");
  return Ls_ * scale(dr);
}

void InteractionEstimator::reset() {
  ds_.clear();
  dr_.clear();
  Ls_.resize(0, 0);
  valid_ = false;
  broyden_started_ = false;
  mode_ = EstimatorMode::kInitialising;
  reason_ = "reset";
  rows_ = 0;
  cond_L_ = cond_R_ = lambda_ = 0.0;
  window_used_ = 0;
  pairs_ = 0;
}

void InteractionEstimator::remap(const Eigen::MatrixXd& T) {
  if (rows_ == 0) return;
  if (T.cols() != rows_ || T.rows() == 0 || !T.allFinite())
    throw std::invalid_argument("InteractionEstimator::remap: transition is " + std::to_string(T.rows()) + " x " +
                                std::to_string(T.cols()) + ", estimator has " + std::to_string(rows_) + " rows");
  for (auto& d : ds_) d = T * d;
  if (valid_) {
    Ls_ = T * Ls_;
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(Ls_);
    const auto& sv = svd.singularValues();
    cond_L_ = sv(sv.size() - 1) > 0 ? sv(0) / sv(sv.size() - 1) : std::numeric_limits<double>::infinity();
  }
  rows_ = static_cast<int>(T.rows());
}

PairUpdate InteractionEstimator::add_pair(const Eigen::VectorXd& ds, const Vector6& dr) {
  PairUpdate u;
  if (ds.size() == 0 || !ds.allFinite() || !dr.allFinite()) {
    u.reason = "non-finite or empty pair";
    return u;
  }
  if (rows_ != 0 && ds.size() != rows_)
    throw std::invalid_argument("InteractionEstimator::add_pair: delta_s has " + std::to_string(ds.size()) +
                                " values, estimator has " + std::to_string(rows_) + " (remap or reset first)");
  const Vector6 drs = scale(dr);
  if (drs.norm() < options_.min_motion || drs.norm() == 0.0) {
    u.reason = "motion below min_motion";
    return u;
  }
  rows_ = static_cast<int>(ds.size());
  if (valid_) {
    u.predicted = true;
    u.predicted_ds = Ls_ * drs;
    u.prediction_error = (ds - u.predicted_ds).norm();
    const double n = ds.norm();
    u.prediction_error_relative = n > 0 ? u.prediction_error / n : std::numeric_limits<double>::infinity();
  }
  ds_.push_back(ds);
  dr_.push_back(drs);
  while (static_cast<int>(ds_.size()) > options_.max_window) {
    ds_.pop_front();
    dr_.pop_front();
  }
  ++pairs_;
  u.accepted = true;
  if (options_.method == InteractionOptions::Method::kBroyden && broyden_started_) {
    const double nn = drs.squaredNorm();
    Ls_ += options_.broyden_beta * (ds - Ls_ * drs) * drs.transpose() / nn;
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(Ls_);
    const auto& sv = svd.singularValues();
    cond_L_ = sv(sv.size() - 1) > 0 ? sv(0) / sv(sv.size() - 1) : std::numeric_limits<double>::infinity();
    mode_ = EstimatorMode::kBroyden;
    reason_.clear();
    return u;
  }
  estimate();
  if (options_.method == InteractionOptions::Method::kBroyden && valid_ &&
      static_cast<int>(ds_.size()) >= options_.window)
    broyden_started_ = true;
  return u;
}

double InteractionEstimator::rcond_of(int n) const {
  const int total = static_cast<int>(dr_.size());
  Eigen::MatrixXd R(n, 6);
  for (int i = 0; i < n; ++i) R.row(i) = dr_[static_cast<std::size_t>(total - n + i)].transpose();
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(R);
  const auto& sv = svd.singularValues();
  if (sv.size() < 6 || !(sv(0) > 0)) return 0.0;
  return sv(5) / sv(0);
}

bool InteractionEstimator::solve_window(int n, double lambda_rel, Eigen::MatrixXd* Ls, double* cond_R) const {
  const int total = static_cast<int>(dr_.size());
  Eigen::MatrixXd R(n, 6), S(n, rows_);
  for (int i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(total - n + i);
    R.row(i) = dr_[k].transpose();
    S.row(i) = ds_[k].transpose();
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(R, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::VectorXd sv = svd.singularValues();
  if (!(sv(0) > 0)) return false;
  *cond_R = sv.size() >= 6 && sv(5) > 0 ? sv(0) / sv(5) : std::numeric_limits<double>::infinity();
  // (R^T R + lambda I)^-1 R^T S = V diag(sigma / (sigma^2 + lambda)) U^T S; lambda = 0: pinv.
  const double lambda = lambda_rel * sv(0) * sv(0);
  Eigen::VectorXd w(sv.size());
  for (Eigen::Index j = 0; j < sv.size(); ++j) {
    const double den = sv(j) * sv(j) + lambda;
    w(j) = den > 0 ? sv(j) / den : 0.0;
  }
  const Eigen::MatrixXd LsT = svd.matrixV() * w.asDiagonal() * svd.matrixU().transpose() * S;  // 6 x rows
  *Ls = LsT.transpose();
  return true;
}

void InteractionEstimator::estimate() {
  const int total = static_cast<int>(dr_.size());
  if (total < options_.min_pairs) {
    reason_ = "collecting pairs: " + std::to_string(total) + " of " + std::to_string(options_.min_pairs);
    return;
  }
  using D = InteractionOptions::Deficiency;
  const int M = std::min(options_.window, total);
  int n = M;
  bool rank_ok = n >= 6 && rcond_of(n) >= options_.min_rcond;
  EstimatorMode mode = EstimatorMode::kRecedingWindow;
  if (!rank_ok && options_.deficiency != D::kTikhonov) {
    while (!rank_ok && n < total) {
      ++n;
      rank_ok = n >= 6 && rcond_of(n) >= options_.min_rcond;
    }
    if (rank_ok) mode = EstimatorMode::kWindowExtended;
  }
  double lambda_rel = 0.0;
  if (!rank_ok) {
    if (options_.deficiency == D::kExtend) {
      reason_ = "rank test failed on all " + std::to_string(total) + " pairs (sigma6/sigma1 = " +
                std::to_string(rcond_of(total)) + " < min_rcond): estimate kept";
      return;
    }
    if (options_.deficiency == D::kTikhonov) n = M;
    lambda_rel = options_.tikhonov;
    mode = EstimatorMode::kTikhonov;
  }
  Eigen::MatrixXd Ls;
  double cond_R = 0.0;
  if (!solve_window(n, lambda_rel, &Ls, &cond_R)) {
    reason_ = "degenerate window (no motion)";
    return;
  }
  Ls_ = std::move(Ls);
  cond_R_ = cond_R;
  window_used_ = n;
  mode_ = mode;
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(Ls_);
  const auto& sv = svd.singularValues();
  cond_L_ = sv(sv.size() - 1) > 0 ? sv(0) / sv(sv.size() - 1) : std::numeric_limits<double>::infinity();
  lambda_ = lambda_rel;  // relative: lambda / sigma_1(R)^2
  valid_ = true;
  reason_ = mode == EstimatorMode::kRecedingWindow ? ""
            : mode == EstimatorMode::kWindowExtended
                ? "rank test failed on " + std::to_string(M) + " pairs: window extended to " + std::to_string(n)
                : "rank test failed: Tikhonov-regularised on " + std::to_string(n) + " pairs";
}

}  // namespace pliant::dlo
