#pragma once
// Internal to pliant_cable_model: the one equality-constrained Newton (SQP) step both solvers
// take — the plain elastica (planar_cable.cpp) and the contact / sliding-jaw solver
// (planar_cable_contact.cpp). Null-space method: Householder QR of the constraint gradients A
// (nv x m, one column per constraint), range-space step from the linearised constraints, the
// reduced Hessian Z^T W Z factorised by Cholesky and shifted (W + shift I) until positive
// definite, so every step is a descent direction towards a local minimum; multipliers by least
// squares of g + W d = A nu.
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/QR>

#include <cmath>

namespace pliant::cable::detail {

enum class StepStatus {
  kOk,
  kSingular,    ///< the first two columns (the end position) are rank deficient: cable straight and taut
  kDegenerate,  ///< a further column (a contact) is implied by the others: `degenerate` names it (0-based, after the 2)
  kNotPd,       ///< no shift up to 30 tries made the reduced Hessian positive definite
};

struct NullSpaceStep {
  StepStatus status = StepStatus::kOk;
  int degenerate = -1;
  Eigen::VectorXd d;    ///< step (nv)
  Eigen::VectorXd nu;   ///< multipliers (m)
  bool unshifted_pd = true;
  double shift = 0.0;
};

/// Solves  min g.d + d.W d / 2  s.t.  A^T d = -c.  apply_w(X, shift, &Y): Y = (W + shift I) X.
/// `scale`: the column-norm scale of A (segment length h) for the rank tests; `shift0`: the
/// first non-zero shift tried (then x10 per try); `shift_min`: the smallest shift used (a QP's
/// sequence of working sets keeps the shift it once needed).
template <class ApplyW>
NullSpaceStep null_space_step(const Eigen::MatrixXd& A, const Eigen::VectorXd& c, const Eigen::VectorXd& g,
                              ApplyW&& apply_w, double scale, double shift0, double shift_min = 0.0) {
  NullSpaceStep out;
  const Eigen::Index nv = A.rows(), m = A.cols();
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(A);
  const Eigen::MatrixXd R = qr.matrixQR().topRows(m).triangularView<Eigen::Upper>();
  if (std::abs(R(0, 0)) < 1e-14 * scale || std::abs(R(1, 1)) < 1e-12 * scale) {
    out.status = StepStatus::kSingular;
    return out;
  }
  for (Eigen::Index k = 2; k < m; ++k)
    if (std::abs(R(k, k)) < 1e-9 * scale) {
      out.status = StepStatus::kDegenerate;
      out.degenerate = static_cast<int>(k - 2);
      return out;
    }
  const Eigen::MatrixXd Q = qr.householderQ();
  const auto Y = Q.leftCols(m);
  const auto Z = Q.rightCols(nv - m);
  const Eigen::VectorXd py = R.transpose().triangularView<Eigen::Lower>().solve(-c);
  const Eigen::VectorXd yp = Y * py;
  Eigen::MatrixXd WZ, Wr;
  Eigen::LLT<Eigen::MatrixXd> llt;
  double shift = shift_min;
  out.unshifted_pd = shift_min == 0.0;
  for (int attempt = 0; attempt < 30; ++attempt) {
    apply_w(Z, shift, &WZ);
    Wr.noalias() = Z.transpose() * WZ;
    llt.compute(Wr);
    if (llt.info() == Eigen::Success) break;
    out.unshifted_pd = false;
    shift = (shift == 0.0) ? shift0 : shift * 10.0;
  }
  if (llt.info() != Eigen::Success) {
    out.status = StepStatus::kNotPd;
    return out;
  }
  Eigen::MatrixXd wyp;
  apply_w(yp, shift, &wyp);
  const Eigen::VectorXd pz = llt.solve(-(Z.transpose() * (g + wyp.col(0))));
  out.d = yp + Z * pz;
  Eigen::MatrixXd wd;
  apply_w(out.d, shift, &wd);
  out.nu = R.triangularView<Eigen::Upper>().solve(Eigen::VectorXd(Y.transpose() * (g + wd.col(0))));
  out.shift = shift;
  return out;
}

}  // namespace pliant::cable::detail
