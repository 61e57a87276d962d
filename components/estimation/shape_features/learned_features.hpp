#pragma once
// Learned shape features: a PCA subspace of the stacked contour, learned online from the
// contours observed at the rest points of the gripper motions, i.e. from the same data as the
// interaction matrix (seed 001 ch. 5; the seed has only the chapter's captions, so this is a
// documented reconstruction: README.md section 3). Pure Eigen, no DDS.
//
// Data: rest samples (contour c_j in R^{2K} stacked as in contour.hpp, gripper pose r_j). A
// sample whose pose moved less than min_motion (scaled norm, translations / length_scale) from
// the newest kept one is not kept (no new information; motions accumulate).
// Window: like the interaction matrix (ch. 4.3), the newest `window` consecutive differences
// (delta_c_j, delta_r_j), extended into older ones (up to max_window) until the scaled motions
// pass the rank test sigma_6 / sigma_1 >= min_rcond (the robot moved in every direction).
// Subspace: principal directions of the motion-normalised contour changes
// d_j = delta_c_j / |delta_r~_j|, i.e. the left singular vectors of D = [d_1 .. d_n]; their
// second moment is J W J^T with J the contour Jacobian and W the (unit-direction) excitation,
// so span(P) estimates the range of the local contour Jacobian, and the path the robot took
// (which dominates the variance of the positions c_j themselves) does not crowd out the
// small-but-controllable directions. Eigenvalues lambda_j = sigma_j(D)^2 / n (px^2 per unit
// scaled motion squared).
// Dimension: the smallest k with explained variance Upsilon(k) = sum_{j<=k} lambda_j / sum_j
// lambda_j >= explained_variance, clamped to [min_dimension, max_dimension] and to the numerical
// rank of D. Features: s = P (c - c_bar), c_bar = mean of the window's contours (an offset:
// only differences of s matter). Rows of P are orthonormal, so s* - s = P (c* - c).
// Adaptation (adapt = true): every kept sample re-learns (c_bar, P, k) once min_pairs pairs
// exist; version() increments and transition() = P_new P_old^T (k_new x k_old) maps feature
// *differences* of the old model into the new one (exact for differences inside the old
// subspace). Each new direction's sign is aligned with the old one so features stay continuous.
//
// Thread-safety: plain value; one per thread.

#include "estimation/shape_features/contour.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <deque>
#include <string>

namespace pliant::dlo {

struct LearnedOptions {
  double explained_variance = 0.99999;  // Upsilon threshold, in (0, 1] (README section 3: why so high)
  int min_dimension = 1;              // k >= this (>= 1)
  int max_dimension = 6;              // k <= this: 6 gripper DOF span the local contour changes
  int window = 10;                    // nominal pairs in the window (>= min_pairs)
  int max_window = 40;                // pairs kept for window extension (>= window)
  int min_pairs = 6;                  // pairs needed for the first model (>= 1)
  double min_rcond = 1e-2;            // rank test of the window's scaled motions, (0, 1)
  double length_scale = 0.5;          // m, translations / length_scale (use the cable length), > 0
  double min_motion = 3e-3;           // scaled motion below which a sample is not kept, >= 0
  bool adapt = true;                  // re-learn on every kept sample after the first model
  double rank_tolerance = 1e-9;       // sigma_j / sigma_1 below this counts as rank-deficient
  bool IsValid(std::string* why = nullptr) const;
};

/// Chooses k from eigenvalues sorted in decreasing order: smallest k with Upsilon(k) >=
/// threshold, clamped to [kmin, min(kmax, number of eigenvalues > tol * lambda_1)].
/// Returns 0 if every eigenvalue is zero. Throws std::invalid_argument on bad arguments.
int dimension_by_explained_variance(const Eigen::VectorXd& eigenvalues, double threshold, int kmin, int kmax,
                                    double tol = 1e-18);

class LearnedFeatures {
 public:
  using Pose = Eigen::Matrix<double, 6, 1>;  // [x1 y1 theta1 x2 y2 theta2], m and rad

  /// Throws std::invalid_argument if !options.IsValid().
  explicit LearnedFeatures(const LearnedOptions& options = {});

  /// Offers a rest sample. Returns true if it (re)learned the model (version() changed).
  /// Returns false (last_reason() says why) when the pose moved less than min_motion from the
  /// newest kept sample, when fewer than min_pairs pairs exist, when the model exists and adapt
  /// is false, or when the contours did not change. Throws std::invalid_argument on non-finite
  /// input or a K different from the first sample's (call reset() first).
  bool add_sample(const Contour& contour, const Pose& pose);
  /// Forgets the data and the model (version() keeps counting up).
  void reset();

  bool ready() const { return dimension_ > 0; }
  int dimension() const { return dimension_; }
  int points() const { return K_; }
  std::uint32_t version() const { return version_; }
  std::size_t samples() const { return data_.size(); }
  /// Pairs used by the last learn (window, possibly extended).
  int window_used() const { return window_used_; }
  const Eigen::MatrixXd& basis() const { return P_; }   // k x 2K, orthonormal rows
  const Eigen::VectorXd& mean() const { return mean_; }  // 2K
  /// Upsilon(k) of the current model, in [0, 1].
  double explained_variance() const { return explained_; }
  /// Eigenvalues of the last learn, decreasing.
  const Eigen::VectorXd& eigenvalues() const { return eigenvalues_; }
  /// P_new P_old^T of the last re-learn (k_new x k_old); empty after the first learn or reset.
  const Eigen::MatrixXd& transition() const { return transition_; }
  std::uint32_t previous_version() const { return previous_version_; }
  /// Why the last add_sample did not (re)learn, or "" if it did.
  const std::string& last_reason() const { return reason_; }

  /// s = P (c - c_bar). Throws std::logic_error if !ready(), std::invalid_argument on K mismatch
  /// or non-finite points.
  Eigen::VectorXd project(const Contour& contour) const;
  /// c_bar + P^T s as a contour. Throws like project (and on s.size() != dimension()).
  Contour reconstruct(const Eigen::VectorXd& s) const;
  /// RMS point distance (px) between a contour and the reconstruction of its projection. Note
  /// that the subspace models contour *changes*: this measures how far the contour is from the
  /// affine subspace c_bar + span(P^T), which grows with the distance from the window's shapes.
  double reconstruction_error(const Contour& contour) const;

 private:
  struct Sample {
    Eigen::VectorXd c;
    Pose r;  // scaled
  };
  bool learn();
  double rcond_of(int n) const;

  LearnedOptions options_;
  int K_ = 0;
  std::deque<Sample> data_;
  Eigen::MatrixXd P_;
  Eigen::VectorXd mean_;
  Eigen::VectorXd eigenvalues_;
  Eigen::MatrixXd transition_;
  double explained_ = 0.0;
  int dimension_ = 0, window_used_ = 0;
  std::uint32_t version_ = 0;
  std::uint32_t previous_version_ = 0;
  std::string reason_;
};

}  // namespace pliant::dlo
