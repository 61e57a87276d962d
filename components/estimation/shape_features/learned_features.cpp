#include "estimation/shape_features/learned_features.hpp"

#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace pliant::dlo {

bool LearnedOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!(explained_variance > 0.0 && explained_variance <= 1.0)) return fail("explained_variance must be in (0, 1]");
  if (min_dimension < 1) return fail("min_dimension must be >= 1");
  if (max_dimension < min_dimension) return fail("max_dimension must be >= min_dimension");
  if (min_pairs < 1) return fail("min_pairs must be >= 1");
  if (window < min_pairs) return fail("window must be >= min_pairs");
  if (max_window < window) return fail("max_window must be >= window");
  if (!(min_rcond > 0.0 && min_rcond < 1.0)) return fail("min_rcond must be in (0, 1)");
  if (!(length_scale > 0.0 && std::isfinite(length_scale))) return fail("length_scale must be > 0");
  if (!(min_motion >= 0.0)) return fail("min_motion must be >= 0");
  if (!(rank_tolerance > 0.0 && rank_tolerance < 1.0)) return fail("rank_tolerance must be in (0, 1)");
  return true;
}

int dimension_by_explained_variance(const Eigen::VectorXd& eigenvalues, double threshold, int kmin, int kmax,
                                    double tol) {
  if (!(threshold > 0.0 && threshold <= 1.0) || kmin < 1 || kmax < kmin)
    throw std::invalid_argument("dimension_by_explained_variance: need 0 < threshold <= 1 and 1 <= kmin <= kmax");
  if (eigenvalues.size() == 0 || !(eigenvalues(0) > 0.0)) return 0;
  const double total = eigenvalues.sum();
  int rank = 0;
  for (Eigen::Index j = 0; j < eigenvalues.size(); ++j)
    if (eigenvalues(j) > tol * eigenvalues(0)) ++rank;
  int k = 0;
  double acc = 0.0;
  for (Eigen::Index j = 0; j < eigenvalues.size(); ++j) {
    acc += eigenvalues(j);
    ++k;
    if (acc >= threshold * total * (1.0 - 1e-12)) break;
  }
  k = std::max(k, kmin);
  k = std::min({k, kmax, rank});
  return k;
}

LearnedFeatures::LearnedFeatures(const LearnedOptions& options) : options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("LearnedOptions: " + why);
}

void LearnedFeatures::reset() {
  data_.clear();
  K_ = 0;
  P_.resize(0, 0);
  mean_.resize(0);
  eigenvalues_.resize(0);
  transition_.resize(0, 0);
  explained_ = 0.0;
  dimension_ = 0;
  window_used_ = 0;
  previous_version_ = version_;
  reason_ = "reset";
}

bool LearnedFeatures::add_sample(const Contour& contour, const Pose& pose) {
  if (!contour.allFinite() || !pose.allFinite())
    throw std::invalid_argument("LearnedFeatures::add_sample: non-finite contour point or pose");
  if (contour.rows() < 2) throw std::invalid_argument("LearnedFeatures::add_sample: contour needs >= 2 points");
  if (K_ != 0 && contour.rows() != K_)
    throw std::invalid_argument("LearnedFeatures::add_sample: contour has " + std::to_string(contour.rows()) +
                                " points, model has " + std::to_string(K_) + " (reset first)");
  if (ready() && !options_.adapt) {
    reason_ = "model fixed (adapt = false)";
    return false;
  }
  Pose r = pose;
  for (int c : {0, 1, 3, 4}) r(c) /= options_.length_scale;
  if (!data_.empty()) {
    Pose d = r - data_.back().r;
    for (int c : {2, 5}) d(c) = std::remainder(d(c), 2.0 * M_PI);
    if (d.norm() < options_.min_motion || d.norm() == 0.0) {
      reason_ = "pose within min_motion of the newest kept sample";
      return false;
    }
    // Keep the angles continuous with the previous sample (differences are what matter).
    r(2) = data_.back().r(2) + d(2);
    r(5) = data_.back().r(5) + d(5);
  }
  K_ = static_cast<int>(contour.rows());
  data_.push_back({stack(contour), r});
  while (static_cast<int>(data_.size()) > options_.max_window + 1) data_.pop_front();
  const int pairs = static_cast<int>(data_.size()) - 1;
  if (pairs < options_.min_pairs) {
    reason_ = "collecting: " + std::to_string(pairs) + " of " + std::to_string(options_.min_pairs) + " pairs";
    return false;
  }
  return learn();
}

double LearnedFeatures::rcond_of(int n) const {
  const int total = static_cast<int>(data_.size());
  Eigen::MatrixXd R(n, 6);
  for (int i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(total - n + i);
    R.row(i) = (data_[k].r - data_[k - 1].r).transpose();
  }
  const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXd>(R).singularValues();
  if (sv.size() < 6 || !(sv(0) > 0)) return 0.0;
  return sv(5) / sv(0);
}

bool LearnedFeatures::learn() {
  const int total_pairs = static_cast<int>(data_.size()) - 1;
  int n = std::min(options_.window, total_pairs);
  while (n < total_pairs && !(n >= 6 && rcond_of(n) >= options_.min_rcond)) ++n;
  const Eigen::Index d = 2 * K_;
  const int total = static_cast<int>(data_.size());
  Eigen::MatrixXd D(d, n);
  Eigen::VectorXd mean = data_[static_cast<std::size_t>(total - n - 1)].c;
  for (int i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(total - n + i);
    D.col(i) = (data_[k].c - data_[k - 1].c) / (data_[k].r - data_[k - 1].r).norm();
    mean += data_[k].c;
  }
  mean /= static_cast<double>(n + 1);
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(D, Eigen::ComputeThinU);
  const Eigen::VectorXd eig = svd.singularValues().array().square() / static_cast<double>(n);
  const int k = dimension_by_explained_variance(eig, options_.explained_variance, options_.min_dimension,
                                                options_.max_dimension,
                                                options_.rank_tolerance * options_.rank_tolerance);
  if (k == 0) {
    reason_ = "no variance in the samples: the contours did not change";
    return false;
  }
  Eigen::MatrixXd P = svd.matrixU().leftCols(k).transpose();
  if (ready()) {
    for (int j = 0; j < std::min<int>(k, static_cast<int>(P_.rows())); ++j)
      if (P.row(j).dot(P_.row(j)) < 0.0) P.row(j) *= -1.0;
    transition_ = P * P_.transpose();
    previous_version_ = version_;
  } else {
    transition_.resize(0, 0);
    previous_version_ = version_ + 1;
  }
  P_ = std::move(P);
  mean_ = std::move(mean);
  eigenvalues_ = eig;
  dimension_ = k;
  window_used_ = n;
  explained_ = eig.head(k).sum() / eig.sum();
  ++version_;
  reason_.clear();
  return true;
}

Eigen::VectorXd LearnedFeatures::project(const Contour& contour) const {
  if (!ready()) throw std::logic_error("LearnedFeatures::project: no model learned yet");
  if (contour.rows() != K_)
    throw std::invalid_argument("LearnedFeatures::project: contour has " + std::to_string(contour.rows()) +
                                " points, model has " + std::to_string(K_));
  if (!contour.allFinite()) throw std::invalid_argument("LearnedFeatures::project: non-finite contour point");
  return P_ * (stack(contour) - mean_);
}

Contour LearnedFeatures::reconstruct(const Eigen::VectorXd& s) const {
  if (!ready()) throw std::logic_error("LearnedFeatures::reconstruct: no model learned yet");
  if (s.size() != dimension_)
    throw std::invalid_argument("LearnedFeatures::reconstruct: expected " + std::to_string(dimension_) +
                                " features, got " + std::to_string(s.size()));
  return unstack(mean_ + P_.transpose() * s);
}

double LearnedFeatures::reconstruction_error(const Contour& contour) const {
  return rms_point_distance(contour, reconstruct(project(contour)));
}

}  // namespace pliant::dlo
