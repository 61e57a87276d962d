#pragma once
// Interaction-matrix (deformation Jacobian) estimation for shape servoing (seed 001 ch. 4.3,
// eqs. 4.8-4.11, and the Broyden baseline of Fig. 5.8). Pure Eigen, no DDS.
//
// Model: delta_s = L delta_r (eq. 4.8), delta_s in R^m (features, px), delta_r in R^6 =
// [x1 y1 theta1 x2 y2 theta2] (m, m, rad) of the two grippers. Internally every delta_r is
// scaled, delta_r~ = D^-1 delta_r with D = diag(l, l, 1, l, l, 1) and l = length_scale (m), so
// that translations (as a fraction of the cable length) and rotations (rad) are commensurate
// for the rank test, the regularisation and Broyden; L = L~ D^-1 is what L() returns (px/m,
// px/rad).
//
// Receding window (ch. 4.3.4): pairs (delta_s, delta_r) are appended; the estimate uses the
// newest M = options.window of them, R = [delta_r~^T ...] (n x 6), Sigma = [delta_s^T ...]
// (n x m), L~^T = (R^T R)^-1 R^T Sigma (eq. 4.10, solved by SVD). Rank test: n >= 6 and
// sigma_6(R) / sigma_1(R) >= options.min_rcond (the robot moved in every direction within the
// window). When it fails, per options.deficiency:
//   kExtend:             take older pairs (up to max_window) until it passes; else keep the
//                        previous estimate (mode unchanged, reason set);
//   kTikhonov:           L~^T = (R^T R + lambda I)^-1 R^T Sigma on the M pairs (eq. 4.11),
//                        lambda = options.tikhonov * sigma_1(R)^2;
//   kExtendThenTikhonov: extend; if max_window still fails, Tikhonov on the extended window.
// Broyden (comparison): once the first window estimate exists (after `window` pairs), each new
// pair updates L~ <- L~ + beta (delta_s - L~ dr~) dr~^T / |dr~|^2 instead of re-solving.
// One-step prediction error: before each update, |delta_s - L_prev delta_r| (px) and its ratio
// to |delta_s| (Fig. 5.8's comparison).
//
// Thread-safety: plain value; one per thread.

#include <Eigen/Core>

#include <cstdint>
#include <deque>
#include <string>

namespace pliant::dlo {

using Vector6 = Eigen::Matrix<double, 6, 1>;

enum class EstimatorMode { kInitialising, kRecedingWindow, kWindowExtended, kTikhonov, kBroyden };
const char* to_string(EstimatorMode mode);

struct InteractionOptions {
  enum class Method { kRecedingWindow, kBroyden };
  enum class Deficiency { kExtend, kTikhonov, kExtendThenTikhonov };
  Method method = Method::kRecedingWindow;
  int window = 10;            // M, pairs in the nominal window (>= 6)
  int max_window = 40;        // pairs kept for window extension (>= window)
  int min_pairs = 6;          // no estimate before this many pairs (>= 6 unless Tikhonov only)
  double length_scale = 0.5;  // m, l of the scaling D (the cable length is a good choice), > 0
  double min_rcond = 1e-2;    // rank test threshold on sigma_6 / sigma_1 of the scaled R, (0, 1)
  Deficiency deficiency = Deficiency::kExtendThenTikhonov;
  double tikhonov = 1e-3;     // lambda / sigma_1(R)^2 of eq. 4.11, > 0
  double min_motion = 3e-3;   // pairs with |delta_r~| below this are refused: noise-dominated (README)
  double broyden_beta = 0.5;  // Broyden gain, (0, 2)
  bool IsValid(std::string* why = nullptr) const;
};

/// What add_pair did.
struct PairUpdate {
  bool accepted = false;          // false: refused (reason says why), state unchanged
  std::string reason;
  bool predicted = false;         // an estimate existed before the pair: the fields below are set
  Eigen::VectorXd predicted_ds;   // px, L_prev delta_r
  double prediction_error = 0.0;  // px, |delta_s - L_prev delta_r|
  double prediction_error_relative = 0.0;  // 1
};

class InteractionEstimator {
 public:
  /// Throws std::invalid_argument if !options.IsValid().
  explicit InteractionEstimator(const InteractionOptions& options = {});

  /// Appends a pair and re-estimates. Refuses (accepted = false) non-finite values, a motion
  /// below min_motion, or (throws std::invalid_argument) a delta_s whose size differs from
  /// the previous pairs' (call remap() or reset() when the feature model changes).
  PairUpdate add_pair(const Eigen::VectorXd& ds, const Vector6& dr);
  /// Re-expresses every stored delta_s and the estimate in a new feature basis: delta_s <- T
  /// delta_s, L <- T L (T: m_new x m_old, e.g. LearnedFeatures::transition()). Throws
  /// std::invalid_argument if T.cols() != rows() (with rows() > 0).
  void remap(const Eigen::MatrixXd& T);
  /// Forgets every pair and the estimate.
  void reset();

  bool valid() const { return valid_; }
  EstimatorMode mode() const { return mode_; }
  const std::string& reason() const { return reason_; }
  int rows() const { return rows_; }
  /// L (rows x 6): px/m in the x, y columns, px/rad in the theta columns. Empty if !valid().
  Eigen::MatrixXd L() const;
  /// L~ = L D (rows x 6), the estimate in scaled units.
  const Eigen::MatrixXd& L_scaled() const { return Ls_; }
  /// delta_s predicted for a motion delta_r (SI). Throws std::logic_error if !valid().
  Eigen::VectorXd predict(const Vector6& dr) const;
  double condition_number() const { return cond_L_; }        // of L~
  double window_condition_number() const { return cond_R_; }  // of the scaled R last used
  int window_size() const { return window_used_; }
  std::uint64_t pairs() const { return pairs_; }
  /// Tikhonov lambda of the last estimate relative to sigma_1(R)^2 (0 if none).
  double regularisation() const { return lambda_; }
  const InteractionOptions& options() const { return options_; }

  /// D^-1 delta_r.
  Vector6 scale(const Vector6& dr) const;

 private:
  void estimate();
  bool solve_window(int n, double lambda, Eigen::MatrixXd* Ls, double* cond_R) const;
  double rcond_of(int n) const;

  InteractionOptions options_;
  std::deque<Eigen::VectorXd> ds_;  // newest at the back
  std::deque<Vector6> dr_;          // scaled
  Eigen::MatrixXd Ls_;
  bool valid_ = false;
  bool broyden_started_ = false;
  EstimatorMode mode_ = EstimatorMode::kInitialising;
  std::string reason_ = "no pairs yet";
  int rows_ = 0;
  double cond_L_ = 0.0, cond_R_ = 0.0, lambda_ = 0.0;
  int window_used_ = 0;
  std::uint64_t pairs_ = 0;
};

}  // namespace pliant::dlo
