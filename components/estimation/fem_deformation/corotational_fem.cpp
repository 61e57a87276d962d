#include "estimation/fem_deformation/corotational_fem.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace pliant::fem {

void Material::validate() const {
  if (!std::isfinite(youngs_modulus) || youngs_modulus <= 0.0)
    throw std::invalid_argument("Material: youngs_modulus must be > 0 Pa, got " + std::to_string(youngs_modulus));
  if (!std::isfinite(poisson_ratio) || poisson_ratio <= -1.0 || poisson_ratio >= 0.5)
    throw std::invalid_argument("Material: poisson_ratio must be in (-1, 0.5), got " + std::to_string(poisson_ratio));
  if (!std::isfinite(density) || density <= 0.0)
    throw std::invalid_argument("Material: density must be > 0 kg/m^3, got " + std::to_string(density));
}

void FemOptions::validate() const {
  if (!std::isfinite(dt) || dt <= 0.0) throw std::invalid_argument("FemOptions: dt must be > 0 s");
  if (!std::isfinite(mass_damping) || mass_damping < 0.0) throw std::invalid_argument("FemOptions: mass_damping must be >= 0");
  if (!std::isfinite(stiffness_damping) || stiffness_damping < 0.0)
    throw std::invalid_argument("FemOptions: stiffness_damping must be >= 0");
  if (!gravity.allFinite()) throw std::invalid_argument("FemOptions: gravity must be finite");
  if (!std::isfinite(refactor_angle) || refactor_angle < 0.0 || refactor_angle > 3.14159)
    throw std::invalid_argument("FemOptions: refactor_angle must be in [0, pi] rad");
  if (max_pcg_iterations < 1) throw std::invalid_argument("FemOptions: max_pcg_iterations must be >= 1");
  if (!(pcg_tolerance > 0.0 && pcg_tolerance < 1.0)) throw std::invalid_argument("FemOptions: pcg_tolerance must be in (0, 1)");
}

Eigen::Matrix<double, 12, 12> linear_tet_stiffness(const Eigen::Matrix<double, 3, 4>& X, const Material& m) {
  Eigen::Matrix3d Dm;
  Dm << X.col(1) - X.col(0), X.col(2) - X.col(0), X.col(3) - X.col(0);
  const double vol = Dm.determinant() / 6.0;
  if (!(vol > 0.0)) throw std::invalid_argument("linear_tet_stiffness: tet is inverted or degenerate");
  const Eigen::Matrix3d Bm = Dm.inverse();
  // Shape-function gradients: grad N_a = Bm.row(a-1) (a = 1..3), grad N_0 = -sum.
  Eigen::Matrix<double, 3, 4> G;
  G.col(1) = Bm.row(0).transpose();
  G.col(2) = Bm.row(1).transpose();
  G.col(3) = Bm.row(2).transpose();
  G.col(0) = -(G.col(1) + G.col(2) + G.col(3));
  Eigen::Matrix<double, 6, 12> B = Eigen::Matrix<double, 6, 12>::Zero();
  for (int a = 0; a < 4; ++a) {
    const double gx = G(0, a), gy = G(1, a), gz = G(2, a);
    B(0, 3 * a + 0) = gx;
    B(1, 3 * a + 1) = gy;
    B(2, 3 * a + 2) = gz;
    B(3, 3 * a + 0) = gy;
    B(3, 3 * a + 1) = gx;
    B(4, 3 * a + 1) = gz;
    B(4, 3 * a + 2) = gy;
    B(5, 3 * a + 0) = gz;
    B(5, 3 * a + 2) = gx;
  }
  const double E = m.youngs_modulus, nu = m.poisson_ratio;
  const double lambda = E * nu / ((1 + nu) * (1 - 2 * nu)), mu = E / (2 * (1 + nu));
  Eigen::Matrix<double, 6, 6> C = Eigen::Matrix<double, 6, 6>::Zero();
  C.topLeftCorner<3, 3>().setConstant(lambda);
  C.topLeftCorner<3, 3>().diagonal().array() += 2 * mu;
  C.bottomRightCorner<3, 3>().diagonal().setConstant(mu);
  return vol * B.transpose() * C * B;
}

Eigen::Matrix3d extract_rotation(const Eigen::Matrix3d& F, Eigen::Quaterniond& q, int max_iterations) {
  // Maximise tr(R^T F) over rotations (its maximiser is the polar rotation when det F > 0).
  // With B = R^T F, a = axial(B - B^T) / 2 and H = tr(B) I - sym(B), the objective near R is
  // tr(B) + 2 a.d - d^T H d / 2 for R <- R exp([d]x), so Newton's step is d = 2 H^-1 a
  // (quadratic convergence: 2-3 iterations from a warm start). Where H is not safely positive
  // definite (far from the solution, inverted elements) the step of Müller et al. 2016,
  // d = 2 a / |tr B|, is taken instead (always an ascent direction). Stops when that step is
  // <= 1e-7 rad: the rotation error changes the element force by O(error) relative only (an
  // infinitesimal rotation of an element is a null mode of K_e).
  // The update quaternion (1, d / 2) rotates by 2 atan(|d| / 2): no trigonometry.
  Eigen::Matrix3d R = q.toRotationMatrix();
  for (int it = 0; it < max_iterations; ++it) {
    const Eigen::Matrix3d B = R.transpose() * F;
    const Eigen::Vector3d a(0.5 * (B(2, 1) - B(1, 2)), 0.5 * (B(0, 2) - B(2, 0)), 0.5 * (B(1, 0) - B(0, 1)));
    const double tr = B.trace();
    if (!(a.squaredNorm() > 2.5e-15 * tr * tr)) break;  // |2a / tr| <= 1e-7 rad: converged (or NaN)
    Eigen::Matrix3d H = -0.5 * (B + B.transpose());
    H.diagonal().array() += tr;
    Eigen::Vector3d d;
    const double det = H.determinant();
    const double scale = std::abs(tr) + 1e-12;
    if (tr > 0.0 && det > 1e-3 * scale * scale * scale && H(0, 0) > 0.0 &&
        H(0, 0) * H(1, 1) - H(0, 1) * H(1, 0) > 0.0) {
      d = 2.0 * H.inverse() * a;
    } else {
      d = 2.0 * a / scale;
    }
    const Eigen::Vector3d h = 0.5 * d;
    q = q * Eigen::Quaterniond(1.0, h.x(), h.y(), h.z());
    q.normalize();
    R = q.toRotationMatrix();
  }
  return R;
}

CorotationalFem::CorotationalFem(TetMesh mesh, Material material, std::vector<int> constrained, FemOptions options)
    : mesh_(std::move(mesh)), material_(material), options_(options) {
  mesh_.validate();
  material_.validate();
  options_.validate();
  constrained_.assign(mesh_.node_count(), 0);
  for (int c : constrained) {
    if (c < 0 || c >= mesh_.node_count())
      throw std::invalid_argument("CorotationalFem: constrained node " + std::to_string(c) + " out of range");
    constrained_[c] = 1;
  }
  for (int i = 0; i < mesh_.node_count(); ++i)
    if (constrained_[i]) constrained_list_.push_back(i);
  const int n = mesh_.node_count();
  X_.resize(3 * n);
  for (int i = 0; i < n; ++i) X_.segment<3>(3 * i) = mesh_.nodes[i];
  q_ = X_;
  v_ = Eigen::VectorXd::Zero(3 * n);
  R_.assign(mesh_.tet_count(), Eigen::Matrix3d::Identity());
  R_factor_ = R_;
  q_rot_.assign(mesh_.tet_count(), Eigen::Quaterniond::Identity());
  precompute();
}

CorotationalFem::~CorotationalFem() = default;

void CorotationalFem::set_material(const Material& m) {
  m.validate();
  material_ = m;
  factor_valid_ = false;
  precompute();
}

void CorotationalFem::precompute() {
  const int n = mesh_.node_count(), ne = mesh_.tet_count();
  Ke_.resize(ne);
  Bm_.resize(ne);
  f_gravity_ = Eigen::VectorXd::Zero(3 * n);
  std::vector<Eigen::Triplet<double>> mt;
  mt.reserve(static_cast<size_t>(ne) * 48);
  for (int e = 0; e < ne; ++e) {
    const Tet& t = mesh_.tets[e];
    Eigen::Matrix<double, 3, 4> X;
    for (int a = 0; a < 4; ++a) X.col(a) = mesh_.nodes[t[a]];
    Ke_[e] = linear_tet_stiffness(X, material_);
    Eigen::Matrix3d Dm;
    Dm << X.col(1) - X.col(0), X.col(2) - X.col(0), X.col(3) - X.col(0);
    Bm_[e] = Dm.inverse();
    const double vol = mesh_.volume(e), mass = material_.density * vol;
    for (int a = 0; a < 4; ++a) {
      f_gravity_.segment<3>(3 * t[a]) += mass / 4.0 * options_.gravity;
      for (int b = 0; b < 4; ++b) {
        const double mab = mass / 20.0 * (a == b ? 2.0 : 1.0);
        for (int d = 0; d < 3; ++d) mt.emplace_back(3 * t[a] + d, 3 * t[b] + d, mab);
      }
    }
  }
  M_.resize(3 * n, 3 * n);
  M_.setFromTriplets(mt.begin(), mt.end());
  M_.makeCompressed();

  if (solver_) return;  // the pattern does not depend on the material
  // Pattern of A: element couplings between free DOFs, plus the whole diagonal.
  std::vector<Eigen::Triplet<double>> at;
  at.reserve(static_cast<size_t>(ne) * 144 + 3 * n);
  const auto free_dof = [&](int dof) { return !constrained_[dof / 3]; };
  for (int e = 0; e < ne; ++e) {
    const Tet& t = mesh_.tets[e];
    for (int a = 0; a < 4; ++a)
      for (int b = 0; b < 4; ++b)
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j) {
            const int r = 3 * t[a] + i, c = 3 * t[b] + j;
            if (free_dof(r) && free_dof(c)) at.emplace_back(r, c, 0.0);
          }
  }
  for (int d = 0; d < 3 * n; ++d) at.emplace_back(d, d, 0.0);
  A_.resize(3 * n, 3 * n);
  A_.setFromTriplets(at.begin(), at.end());
  A_.makeCompressed();
  const auto slot_of = [&](int r, int c) -> int {
    const int* begin = A_.innerIndexPtr() + A_.outerIndexPtr()[c];
    const int* end = A_.innerIndexPtr() + A_.outerIndexPtr()[c + 1];
    const int* it = std::lower_bound(begin, end, r);
    return (it != end && *it == r) ? static_cast<int>(it - A_.innerIndexPtr()) : -1;
  };
  slot_.resize(ne);
  for (int e = 0; e < ne; ++e) {
    const Tet& t = mesh_.tets[e];
    for (int a = 0; a < 4; ++a)
      for (int b = 0; b < 4; ++b)
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j) {
            const int r = 3 * t[a] + i, c = 3 * t[b] + j;
            slot_[e][(3 * a + i) * 12 + 3 * b + j] = (free_dof(r) && free_dof(c)) ? slot_of(r, c) : -1;
          }
  }
  mass_slot_.clear();
  for (int c = 0; c < M_.outerSize(); ++c)
    for (Eigen::SparseMatrix<double>::InnerIterator it(M_, c); it; ++it)
      mass_slot_.push_back((free_dof(static_cast<int>(it.row())) && free_dof(c)) ? slot_of(static_cast<int>(it.row()), c) : -1);
  diag_slot_constrained_.clear();
  for (int i : constrained_list_)
    for (int d = 0; d < 3; ++d) diag_slot_constrained_.push_back(slot_of(3 * i + d, 3 * i + d));
  solver_ = std::make_unique<Solver>();
  solver_->analyzePattern(A_);
}

void CorotationalFem::set_state(const Eigen::VectorXd& q, const Eigen::VectorXd& v) {
  if (q.size() != dof_count() || v.size() != dof_count())
    throw std::invalid_argument("CorotationalFem::set_state: expected vectors of size " + std::to_string(dof_count()));
  if (!q.allFinite() || !v.allFinite()) throw std::invalid_argument("CorotationalFem::set_state: non-finite state");
  q_ = q;
  v_ = v;
}

void CorotationalFem::reset() {
  q_ = X_;
  v_.setZero();
  for (auto& r : q_rot_) r.setIdentity();
  for (auto& r : R_) r.setIdentity();
}

void CorotationalFem::set_constrained_position(int node, const Eigen::Vector3d& p) {
  if (node < 0 || node >= node_count() || !constrained_[node])
    throw std::invalid_argument("CorotationalFem::set_constrained_position: node " + std::to_string(node) +
                                " is not constrained");
  if (!p.allFinite()) throw std::invalid_argument("CorotationalFem::set_constrained_position: non-finite position");
  q_.segment<3>(3 * node) = p;
  v_.segment<3>(3 * node).setZero();
}

void CorotationalFem::update_rotations(const Eigen::VectorXd& x) {
  for (int e = 0; e < mesh_.tet_count(); ++e) {
    const Tet& t = mesh_.tets[e];
    const Eigen::Vector3d x0 = x.segment<3>(3 * t[0]);
    Eigen::Matrix3d Ds;
    Ds << x.segment<3>(3 * t[1]) - x0, x.segment<3>(3 * t[2]) - x0, x.segment<3>(3 * t[3]) - x0;
    R_[e] = extract_rotation(Ds * Bm_[e], q_rot_[e], 50);
  }
}

int CorotationalFem::inverted_elements(const Eigen::VectorXd& x, double min_det) const {
  if (x.size() != dof_count()) throw std::invalid_argument("CorotationalFem::inverted_elements: positions have the wrong size");
  int n = 0;
  for (int e = 0; e < mesh_.tet_count(); ++e) {
    const Tet& t = mesh_.tets[e];
    const Eigen::Vector3d x0 = x.segment<3>(3 * t[0]);
    Eigen::Matrix3d Ds;
    Ds << x.segment<3>(3 * t[1]) - x0, x.segment<3>(3 * t[2]) - x0, x.segment<3>(3 * t[3]) - x0;
    if (!((Ds * Bm_[e]).determinant() > min_det)) ++n;
  }
  return n;
}

void CorotationalFem::accumulate_internal(const Eigen::VectorXd& x, Eigen::VectorXd& f, const Eigen::VectorXd* v,
                                          double c) const {
  Eigen::Matrix<double, 12, 1> u, fe;
  for (int e = 0; e < mesh_.tet_count(); ++e) {
    const Tet& t = mesh_.tets[e];
    const Eigen::Matrix3d& R = R_[e];
    if (v) {
      for (int a = 0; a < 4; ++a)
        u.segment<3>(3 * a) =
            R.transpose() * (x.segment<3>(3 * t[a]) + c * v->segment<3>(3 * t[a])) - mesh_.nodes[t[a]];
    } else {
      for (int a = 0; a < 4; ++a) u.segment<3>(3 * a) = R.transpose() * x.segment<3>(3 * t[a]) - mesh_.nodes[t[a]];
    }
    fe.noalias() = Ke_[e].lazyProduct(u);
    for (int a = 0; a < 4; ++a) f.segment<3>(3 * t[a]) += R * fe.segment<3>(3 * a);
  }
}

void CorotationalFem::rotate_and_accumulate(const Eigen::VectorXd& x, Eigen::VectorXd& f, const Eigen::VectorXd& v,
                                            double c) {
  Eigen::Matrix<double, 12, 1> u, fe;
  Eigen::Matrix<double, 3, 4> xe;
  for (int e = 0; e < mesh_.tet_count(); ++e) {
    const Tet& t = mesh_.tets[e];
    for (int a = 0; a < 4; ++a) xe.col(a) = x.segment<3>(3 * t[a]);
    Eigen::Matrix3d Ds;
    Ds << xe.col(1) - xe.col(0), xe.col(2) - xe.col(0), xe.col(3) - xe.col(0);
    const Eigen::Matrix3d R = extract_rotation(Ds * Bm_[e], q_rot_[e], 50);
    R_[e] = R;
    for (int a = 0; a < 4; ++a)
      u.segment<3>(3 * a) = R.transpose() * (xe.col(a) + c * v.segment<3>(3 * t[a])) - mesh_.nodes[t[a]];
    fe.noalias() = Ke_[e].lazyProduct(u);
    for (int a = 0; a < 4; ++a) f.segment<3>(3 * t[a]) += R * fe.segment<3>(3 * a);
  }
}

Eigen::VectorXd CorotationalFem::internal_forces(const Eigen::VectorXd& x) {
  if (x.size() != dof_count()) throw std::invalid_argument("CorotationalFem::internal_forces: wrong size");
  update_rotations(x);
  Eigen::VectorXd f = Eigen::VectorXd::Zero(dof_count());
  accumulate_internal(x, f);
  return f;
}

double CorotationalFem::kinetic_energy() const { return 0.5 * v_.dot(M_ * v_); }

double CorotationalFem::elastic_energy(const Eigen::VectorXd& x) {
  update_rotations(x);
  double energy = 0.0;
  Eigen::Matrix<double, 12, 1> u;
  for (int e = 0; e < mesh_.tet_count(); ++e) {
    const Tet& t = mesh_.tets[e];
    for (int a = 0; a < 4; ++a) u.segment<3>(3 * a) = R_[e].transpose() * x.segment<3>(3 * t[a]) - mesh_.nodes[t[a]];
    energy += 0.5 * u.dot(Ke_[e] * u);
  }
  return energy;
}

void CorotationalFem::apply_stiffness(const Eigen::VectorXd& x, Eigen::VectorXd& y) const {
  y.setZero(dof_count());
  Eigen::Matrix<double, 12, 1> u, fe;
  for (int e = 0; e < mesh_.tet_count(); ++e) {
    const Tet& t = mesh_.tets[e];
    const Eigen::Matrix3d& R = R_[e];
    for (int a = 0; a < 4; ++a) u.segment<3>(3 * a) = R.transpose() * x.segment<3>(3 * t[a]);
    fe.noalias() = Ke_[e].lazyProduct(u);
    for (int a = 0; a < 4; ++a) y.segment<3>(3 * t[a]) += R * fe.segment<3>(3 * a);
  }
}

void CorotationalFem::mask(Eigen::VectorXd& x) const {
  for (int i : constrained_list_) x.segment<3>(3 * i).setZero();
}

void CorotationalFem::apply_step_matrix(const Eigen::VectorXd& x, Eigen::VectorXd& y) const {
  // x is masked; the Dirichlet rows are identity, so y_c = x_c = 0.
  apply_stiffness(x, y);
  y *= factor_stiffness_coeff_;
  if (factor_mass_coeff_ != 0.0) y += factor_mass_coeff_ * (M_ * x);
  mask(y);
}

void CorotationalFem::factorise(double cm, double ck) {
  double* val = A_.valuePtr();
  std::fill(val, val + A_.nonZeros(), 0.0);
  for (int e = 0; e < mesh_.tet_count(); ++e) {
    const Eigen::Matrix3d& R = R_[e];
    const auto& slots = slot_[e];
    for (int a = 0; a < 4; ++a)
      for (int b = 0; b < 4; ++b) {
        const Eigen::Matrix3d blk = ck * (R * Ke_[e].block<3, 3>(3 * a, 3 * b) * R.transpose());
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j) {
            const int s = slots[(3 * a + i) * 12 + 3 * b + j];
            if (s >= 0) val[s] += blk(i, j);
          }
      }
  }
  if (cm != 0.0) {
    const double* mv = M_.valuePtr();
    for (size_t k = 0; k < mass_slot_.size(); ++k)
      if (mass_slot_[k] >= 0) val[mass_slot_[k]] += cm * mv[k];
  }
  for (int s : diag_slot_constrained_) val[s] = 1.0;
  solver_->factorize(A_);
  if (solver_->info() != Eigen::Success) throw std::runtime_error("CorotationalFem: factorisation failed (not positive definite?)");
  R_factor_ = R_;
  factor_mass_coeff_ = cm;
  factor_stiffness_coeff_ = ck;
  factor_valid_ = true;
  ++factorisations_;
}

bool CorotationalFem::rotations_drifted() const {
  // ||R - R_f||_F = 2 sqrt(2) sin(theta / 2) for the relative rotation angle theta.
  const double limit = 2.0 * std::sqrt(2.0) * std::sin(0.5 * options_.refactor_angle);
  const double limit2 = limit * limit;
  for (size_t e = 0; e < R_.size(); ++e)
    if ((R_[e] - R_factor_[e]).squaredNorm() > limit2) return true;
  return false;
}

int CorotationalFem::pcg(double cm, double ck, const Eigen::VectorXd& b, Eigen::VectorXd& x, double& rel) const {
  // Uses the current rotations for the operator, the stored factorisation as preconditioner.
  // factor_*_coeff_ equal cm / ck here (checked by the callers).
  (void)cm;
  (void)ck;
  x.setZero(b.size());
  const double bnorm = b.norm();
  rel = 0.0;
  if (bnorm == 0.0) return 0;
  Eigen::VectorXd r = b, z = solver_->solve(r), p = z, Ap(b.size());
  double rz = r.dot(z);
  for (int k = 1; k <= options_.max_pcg_iterations; ++k) {
    apply_step_matrix(p, Ap);
    const double pAp = p.dot(Ap);
    if (!(pAp > 0.0)) {
      rel = r.norm() / bnorm;
      return -1;
    }
    const double alpha = rz / pAp;
    x += alpha * p;
    r -= alpha * Ap;
    rel = r.norm() / bnorm;
    if (rel <= options_.pcg_tolerance) return k;
    z = solver_->solve(r);
    const double rz_new = r.dot(z);
    p = z + (rz_new / rz) * p;
    rz = rz_new;
  }
  return -1;
}

StepStats CorotationalFem::step(const Eigen::VectorXd& f_ext) {
  if (f_ext.size() != dof_count())
    throw std::invalid_argument("CorotationalFem::step: f_ext has size " + std::to_string(f_ext.size()) + ", expected " +
                                std::to_string(dof_count()));
  if (!f_ext.allFinite()) throw std::invalid_argument("CorotationalFem::step: non-finite external force");
  StepStats stats;
  const double dt = options_.dt, alpha = options_.mass_damping, beta = options_.stiffness_damping;
  const double cm = 1.0 + alpha * dt, ck = beta * dt + dt * dt;
  // rhs = dt (f_ext + g - f_int - alpha M v - (beta + dt) K v); rotations, f_int and K v in
  // one element pass.
  Eigen::VectorXd rhs = f_ext + f_gravity_ - alpha * (M_ * v_);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(dof_count());
  rotate_and_accumulate(q_, g, v_, beta + dt);
  rhs -= g;
  rhs *= dt;
  mask(rhs);
  if (!factor_valid_ || factor_mass_coeff_ != cm || factor_stiffness_coeff_ != ck || rotations_drifted()) {
    factorise(cm, ck);
    stats.refactorised = true;
  }
  Eigen::VectorXd dv;
  if (!options_.exact_solve) {
    dv = solver_->solve(rhs);
    stats.pcg_iterations = 0;
  } else {
    int it = pcg(cm, ck, rhs, dv, stats.residual);
    if (it < 0) {
      factorise(cm, ck);
      stats.refactorised = true;
      it = pcg(cm, ck, rhs, dv, stats.residual);
      if (it < 0) throw std::runtime_error("CorotationalFem::step: linear solve did not converge after refactorisation");
    }
    stats.pcg_iterations = it;
  }
  if (!dv.allFinite()) throw std::runtime_error("CorotationalFem::step: the linear solve returned non-finite values");
  v_ += dv;
  mask(v_);
  q_ += dt * v_;
  return stats;
}

StaticStats CorotationalFem::relax_static(const Eigen::VectorXd& f_ext, int iterations) {
  if (f_ext.size() != dof_count()) throw std::invalid_argument("CorotationalFem::relax_static: f_ext has the wrong size");
  if (!f_ext.allFinite()) throw std::invalid_argument("CorotationalFem::relax_static: non-finite external force");
  StaticStats stats;
  v_.setZero();
  const Eigen::VectorXd load = f_ext + f_gravity_;
  for (int it = 0; it < iterations; ++it) {
    Eigen::VectorXd f = Eigen::VectorXd::Zero(dof_count());
    update_rotations(q_);
    accumulate_internal(q_, f);
    Eigen::VectorXd r = load - f;
    mask(r);
    if (!factor_valid_ || factor_mass_coeff_ != 0.0 || factor_stiffness_coeff_ != 1.0 || rotations_drifted())
      factorise(0.0, 1.0);
    const Eigen::VectorXd dq = solver_->solve(r);
    if (!dq.allFinite()) throw std::runtime_error("CorotationalFem::relax_static: the linear solve returned non-finite values");
    q_ += dq;
    stats.iterations = it + 1;
    stats.residual_norm = r.norm();
  }
  stats.converged = true;
  return stats;
}

StaticStats CorotationalFem::solve_static(const Eigen::VectorXd& f_ext, int max_iterations, double tolerance) {
  if (f_ext.size() != dof_count()) throw std::invalid_argument("CorotationalFem::solve_static: f_ext has the wrong size");
  if (!f_ext.allFinite()) throw std::invalid_argument("CorotationalFem::solve_static: non-finite external force");
  StaticStats stats;
  v_.setZero();
  const Eigen::VectorXd load = f_ext + f_gravity_;
  const auto residual = [&](const Eigen::VectorXd& x, double& scale) {
    update_rotations(x);
    Eigen::VectorXd f = Eigen::VectorXd::Zero(dof_count());
    accumulate_internal(x, f);
    scale = std::max({f.norm(), load.norm(), 1e-12});
    Eigen::VectorXd r = load - f;
    mask(r);
    return r;
  };
  double scale = 0.0;
  Eigen::VectorXd r = residual(q_, scale);
  double rnorm = r.norm();
  for (int it = 0; it < max_iterations; ++it) {
    stats.iterations = it;
    if (rnorm <= tolerance * scale) {
      stats.converged = true;
      break;
    }
    factorise(0.0, 1.0);
    const Eigen::VectorXd dq = solver_->solve(r);
    // Backtracking on the residual norm keeps large prescribed moves from inverting elements.
    double step = 1.0;
    Eigen::VectorXd q_try, r_try;
    double rn_try = 0.0, scale_try = 0.0;
    for (int ls = 0; ls < 8; ++ls, step *= 0.5) {
      q_try = q_ + step * dq;
      r_try = residual(q_try, scale_try);
      rn_try = r_try.norm();
      if (rn_try < rnorm) break;
    }
    q_ = q_try;
    r = r_try;
    rnorm = rn_try;
    scale = scale_try;
    stats.iterations = it + 1;
  }
  if (!stats.converged && rnorm <= tolerance * scale) stats.converged = true;
  stats.residual_norm = rnorm;
  return stats;
}

Eigen::SparseMatrix<double> CorotationalFem::stiffness_matrix() const {
  std::vector<Eigen::Triplet<double>> t;
  t.reserve(static_cast<size_t>(mesh_.tet_count()) * 144);
  for (int e = 0; e < mesh_.tet_count(); ++e) {
    const Tet& tet = mesh_.tets[e];
    for (int a = 0; a < 4; ++a)
      for (int b = 0; b < 4; ++b) {
        const Eigen::Matrix3d blk = R_[e] * Ke_[e].block<3, 3>(3 * a, 3 * b) * R_[e].transpose();
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j) t.emplace_back(3 * tet[a] + i, 3 * tet[b] + j, blk(i, j));
      }
  }
  Eigen::SparseMatrix<double> K(dof_count(), dof_count());
  K.setFromTriplets(t.begin(), t.end());
  return K;
}

Eigen::SparseMatrix<double> CorotationalFem::step_matrix() const {
  const double dt = options_.dt;
  Eigen::SparseMatrix<double> A =
      (1.0 + options_.mass_damping * dt) * M_ + (options_.stiffness_damping * dt + dt * dt) * stiffness_matrix();
  std::vector<Eigen::Triplet<double>> t;
  for (int c = 0; c < A.outerSize(); ++c)
    for (Eigen::SparseMatrix<double>::InnerIterator it(A, c); it; ++it) {
      const bool rc = constrained_[it.row() / 3], cc = constrained_[c / 3];
      if (!rc && !cc) t.emplace_back(static_cast<int>(it.row()), c, it.value());
    }
  for (int i : constrained_list_)
    for (int d = 0; d < 3; ++d) t.emplace_back(3 * i + d, 3 * i + d, 1.0);
  Eigen::SparseMatrix<double> out(dof_count(), dof_count());
  out.setFromTriplets(t.begin(), t.end());
  return out;
}

Eigen::Vector3d barycentric_weights(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                                    const Eigen::Vector3d& p) {
  const Eigen::Vector3d n = (b - a).cross(c - a);
  const double area2 = n.squaredNorm();
  if (!(area2 > 0.0)) throw std::invalid_argument("barycentric_weights: degenerate triangle");
  const double wa = (c - b).cross(p - b).dot(n) / area2;
  const double wb = (a - c).cross(p - c).dot(n) / area2;
  return {wa, wb, 1.0 - wa - wb};
}

Eigen::VectorXd spread_force(int node_count, const std::array<int, 3>& nodes, const Eigen::Vector3d& weights,
                             const Eigen::Vector3d& force) {
  Eigen::VectorXd f = Eigen::VectorXd::Zero(3 * node_count);
  for (int k = 0; k < 3; ++k) {
    if (nodes[k] < 0 || nodes[k] >= node_count) throw std::invalid_argument("spread_force: node index out of range");
    f.segment<3>(3 * nodes[k]) += weights(k) * force;
  }
  return f;
}

Eigen::VectorXd spread_wrench(int node_count, const std::vector<int>& nodes, const Eigen::VectorXd& positions,
                              const Eigen::Vector3d& force, const Eigen::Vector3d& torque) {
  if (nodes.size() < 3) throw std::invalid_argument("spread_wrench: needs >= 3 nodes");
  if (positions.size() != 3 * node_count) throw std::invalid_argument("spread_wrench: positions must have 3n entries");
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (int i : nodes) {
    if (i < 0 || i >= node_count) throw std::invalid_argument("spread_wrench: node index out of range");
    c += positions.segment<3>(3 * i);
  }
  c /= static_cast<double>(nodes.size());
  Eigen::Matrix3d J = Eigen::Matrix3d::Zero();
  for (int i : nodes) {
    const Eigen::Vector3d r = positions.segment<3>(3 * i) - c;
    J += r.squaredNorm() * Eigen::Matrix3d::Identity() - r * r.transpose();
  }
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(J);
  const double scale = J.trace();
  if (!(scale > 0.0) || ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 1e-9 * scale))
    throw std::invalid_argument("spread_wrench: the nodes are collinear (no moment can be carried)");
  const Eigen::Vector3d w = ldlt.solve(torque - c.cross(force));
  Eigen::VectorXd f = Eigen::VectorXd::Zero(3 * node_count);
  for (int i : nodes) f.segment<3>(3 * i) += force / static_cast<double>(nodes.size()) + w.cross(positions.segment<3>(3 * i) - c);
  return f;
}

}  // namespace pliant::fem
