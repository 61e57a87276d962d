#include "estimation/shape_features/fourier_features.hpp"

#include <Eigen/SVD>

#include <cmath>
#include <stdexcept>

namespace pliant::dlo {

bool FourierOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (order < 1 || order > 200) return fail("order must be in [1, 200], got " + std::to_string(order));
  if (!(min_rcond > 0.0 && min_rcond < 1.0)) return fail("min_rcond must be in (0, 1)");
  return true;
}

FourierFeatures::FourierFeatures(const FourierOptions& options) : options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("FourierOptions: " + why);
}

Eigen::MatrixXd FourierFeatures::regressor(int K) const {
  const int N = options_.order;
  Eigen::MatrixXd F(K, 2 * N + 1);
  for (int i = 0; i < K; ++i) {
    const double rho = M_PI * static_cast<double>(i) / static_cast<double>(K);
    for (int j = 1; j <= N; ++j) {
      F(i, 2 * (j - 1)) = std::cos(j * rho);
      F(i, 2 * (j - 1) + 1) = std::sin(j * rho);
    }
    F(i, 2 * N) = 1.0;
  }
  return F;
}

Eigen::MatrixXd FourierFeatures::stacked_regressor(int K) const {
  const Eigen::MatrixXd F = regressor(K);
  const Eigen::Index m = F.cols();
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(2 * K, 2 * m);
  for (int i = 0; i < K; ++i) {
    G.block(2 * i, 0, 1, m) = F.row(i);
    G.block(2 * i + 1, m, 1, m) = F.row(i);
  }
  return G;
}

bool FourierFeatures::CheckRank(int K, std::string* why) const {
  if (K < min_points()) {
    if (why)
      *why = "rank(G) < 4N+2: " + std::to_string(K) + " contour points < 2N+1 = " + std::to_string(min_points()) +
             " for order N = " + std::to_string(options_.order);
    return false;
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(regressor(K));
  const auto& sv = svd.singularValues();
  const double rcond = sv(sv.size() - 1) / sv(0);
  if (!(rcond >= options_.min_rcond)) {
    if (why)
      *why = "rank(G) < 4N+2 numerically: reciprocal condition number of F " + std::to_string(rcond) + " < " +
             std::to_string(options_.min_rcond) + " (K = " + std::to_string(K) + ", N = " +
             std::to_string(options_.order) + ")";
    return false;
  }
  return true;
}

Eigen::MatrixXd FourierFeatures::basis(int K) const {
  std::string why;
  if (!CheckRank(K, &why)) throw std::invalid_argument("FourierFeatures: " + why);
  const Eigen::MatrixXd F = regressor(K);
  if (!options_.orthonormal) return F;
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(F);
  Eigen::MatrixXd Q = qr.householderQ() * Eigen::MatrixXd::Identity(K, F.cols());
  // Fix the signs so that R has a positive diagonal (a unique, reproducible basis).
  const Eigen::MatrixXd R = qr.matrixQR().topRows(F.cols()).triangularView<Eigen::Upper>();
  for (Eigen::Index j = 0; j < F.cols(); ++j)
    if (R(j, j) < 0) Q.col(j) *= -1.0;
  return Q;
}

void FourierFeatures::prepare(int K) {
  if (K == K_) return;
  F_ = basis(K);  // throws with the rank test's reason
  if (!options_.orthonormal) qr_.compute(F_);
  K_ = K;
}

FourierFit FourierFeatures::fit(const Contour& contour) {
  if (!contour.allFinite()) throw std::invalid_argument("FourierFeatures::fit: non-finite contour point");
  prepare(static_cast<int>(contour.rows()));
  const Eigen::Index m = F_.cols();
  FourierFit out;
  out.s.resize(2 * m);
  if (options_.orthonormal) {
    out.s.head(m) = F_.transpose() * contour.col(0);
    out.s.tail(m) = F_.transpose() * contour.col(1);
  } else {
    out.s.head(m) = qr_.solve(contour.col(0));
    out.s.tail(m) = qr_.solve(contour.col(1));
  }
  const Eigen::VectorXd du = F_ * out.s.head(m) - contour.col(0);
  const Eigen::VectorXd dv = F_ * out.s.tail(m) - contour.col(1);
  out.reconstruction_error_px = std::sqrt((du.squaredNorm() + dv.squaredNorm()) / static_cast<double>(contour.rows()));
  return out;
}

Contour FourierFeatures::reconstruct(const Eigen::VectorXd& s, int K) const {
  if (s.size() != dimension())
    throw std::invalid_argument("FourierFeatures::reconstruct: expected " + std::to_string(dimension()) +
                                " features, got " + std::to_string(s.size()));
  if (K < 1) throw std::invalid_argument("FourierFeatures::reconstruct: K must be >= 1");
  const Eigen::MatrixXd F = options_.orthonormal ? basis(K) : regressor(K);
  const Eigen::Index m = F.cols();
  Contour out(K, 2);
  out.col(0) = F * s.head(m);
  out.col(1) = F * s.tail(m);
  return out;
}

}  // namespace pliant::dlo
