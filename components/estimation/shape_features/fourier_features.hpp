#pragma once
// Fourier shape features of an open contour (seed 001 eqs. 4.2-4.7). Pure Eigen, no DDS.
//
// Model, for the K ordered points i = 1..K with rho_i = (i-1) pi / K (half period: open curve):
//   u(i) = sum_{j=1..N} a_j cos(j rho_i) + b_j sin(j rho_i) + e
//   v(i) = sum_{j=1..N} c_j cos(j rho_i) + d_j sin(j rho_i) + f
// Feature vector (eq. 4.3): s = [a1 b1 .. aN bN e  c1 d1 .. cN dN f]^T in R^{4N+2}, px.
// Eq. 4.6 stacks C' = G s with block rows G_i = [f(i) 0; 0 f(i)], f(i) = [cos rho_i sin rho_i
// .. cos N rho_i sin N rho_i 1] (eq. 4.5). G is block-diagonal after permuting rows, so the
// least-squares solution s = G^+ C' is exactly [F^+ u; F^+ v] with F the K x (2N+1) matrix
// of rows f(i): that is what fit() computes (one factorisation of F, reused for every frame).
//
// Rank (eq. 4.7): rank(G) = 4N+2 iff rank(F) = 2N+1, which needs K >= 2N+1 (a non-zero
// trigonometric polynomial of degree N has at most 2N roots in [0, 2 pi)). Numerically the
// conditioning degrades as 2N+1 approaches K; the basis is accepted only if
// sigma_min(F) / sigma_max(F) >= options.min_rcond, checked once per K.
//
// Conditioning: on a half period the 2N+1 functions are far from orthogonal; cond(F) grows
// about 5.7x per order (K = 100: 119 at N = 3, 652 at N = 4, 2.1e4 at N = 6), so pixel noise
// sigma on the contour becomes up to sigma / sigma_min(F) on single coefficients although the
// fitted curve is accurate. options.orthonormal = true expresses the same least-squares fit in
// an orthonormal basis of span(F): with F = Q R (thin QR), s_u = R a_u = Q^T u (likewise for v),
// so the feature metric equals the pixel metric on the fitted curve and noise stays sigma per
// feature. Same span, same reconstruction, same rank test; only the coordinates differ (this
// is our addition, not the thesis's; README.md section 2).
//
// Thread-safety: a FourierFeatures is a plain value (fit() reuses internal buffers); one per thread.

#include "estimation/shape_features/contour.hpp"

#include <Eigen/Core>
#include <Eigen/QR>

#include <string>

namespace pliant::dlo {

struct FourierOptions {
  int order = 6;            // N >= 1; features have 4N+2 values
  double min_rcond = 1e-8;  // accept F only if sigma_min / sigma_max >= this (0 < min_rcond < 1)
  bool orthonormal = false;  // false: coefficients of eq. 4.3; true: Q^T coordinates (see above)
  /// True if the options are usable; otherwise *why (if given) names the offending field.
  bool IsValid(std::string* why = nullptr) const;
};

/// Result of one fit.
struct FourierFit {
  Eigen::VectorXd s;                   // 4N+2 features, px (ordering of eq. 4.3)
  double reconstruction_error_px = 0;  // RMS point distance contour -> G s
};

class FourierFeatures {
 public:
  /// Throws std::invalid_argument if !options.IsValid().
  explicit FourierFeatures(const FourierOptions& options = {});

  int order() const { return options_.order; }
  int dimension() const { return 4 * options_.order + 2; }
  /// Smallest K for which G can have full rank: 2N+1.
  int min_points() const { return 2 * options_.order + 1; }

  /// Whether a contour of K points gives a full-rank G (eq. 4.7) under min_rcond; *why explains
  /// a refusal (K too small, or F ill-conditioned with its reciprocal condition number).
  bool CheckRank(int K, std::string* why = nullptr) const;

  /// Least-squares features of a contour (K x 2, px). Throws std::invalid_argument if the
  /// contour has non-finite points or if CheckRank(K) fails (message says why). The basis is
  /// factorised once per distinct K and cached.
  FourierFit fit(const Contour& contour);

  /// The curve of features s sampled at K points with rho_i = (i-1) pi / K (eq. 4.6); in
  /// orthonormal mode K must be one for which the basis can be built (CheckRank).
  /// Throws std::invalid_argument if s.size() != dimension() or K < 1.
  Contour reconstruct(const Eigen::VectorXd& s, int K) const;

  /// The regressor F (K x (2N+1)) of rows f(i) (eq. 4.5); G of eq. 4.6 is F (x) I_2 permuted.
  Eigen::MatrixXd regressor(int K) const;
  /// The full G of eq. 4.6 (2K x (4N+2)) with interleaved rows [u_i; v_i]: for tests and docs.
  Eigen::MatrixXd stacked_regressor(int K) const;
  /// The K x (2N+1) basis in which features are coordinates: F, or Q of F = Q R (orthonormal).
  /// Throws std::invalid_argument if CheckRank(K) fails.
  Eigen::MatrixXd basis(int K) const;

 private:
  void prepare(int K);

  FourierOptions options_;
  int K_ = 0;                                      // K the cached factorisation is for
  Eigen::MatrixXd F_;                              // K x (2N+1), basis(K_)
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr_;  // of F_ (coefficients mode)
};

}  // namespace pliant::dlo
