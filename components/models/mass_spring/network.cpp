#include "models/mass_spring/network.hpp"

#include <Eigen/SparseLU>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace pliant::mass_spring {

namespace {
bool fail(std::string* why, const std::string& msg) {
  if (why) *why = msg;
  return false;
}
constexpr double kMinLength = 1e-12;
}  // namespace

bool ElementParams::IsValid(std::string* why) const {
  if (!(k > 0) || !std::isfinite(k)) return fail(why, "element stiffness k must be finite and > 0");
  if (!(c >= 0) || !std::isfinite(c)) return fail(why, "element damping c must be finite and >= 0");
  if (law == ElementLaw::kThreeElement) {
    if (!(c2 > 0) || !std::isfinite(c2)) return fail(why, "three-element series damping c2 must be finite and > 0");
    if (!(alpha > 0 && alpha < 1)) return fail(why, "three-element alpha must lie in (0, 1)");
  }
  return true;
}

bool NetworkOptions::IsValid(std::string* why) const {
  if (!(ground_stiffness >= 0) || !std::isfinite(ground_stiffness)) return fail(why, "ground_stiffness must be >= 0");
  if (!(ground_damping >= 0) || !std::isfinite(ground_damping)) return fail(why, "ground_damping must be >= 0");
  for (const auto* v : {&ground_stiffness_scale, &ground_damping_scale})
    for (std::size_t i = 0; i < v->size(); ++i)
      if (!((*v)[i] >= 0) || !std::isfinite((*v)[i]))
        return fail(why, std::string(v == &ground_stiffness_scale ? "ground_stiffness_scale" : "ground_damping_scale") + "[" +
                             std::to_string(i) + "] must be finite and >= 0");
  if (!(velocity_tolerance > 0)) return fail(why, "velocity_tolerance must be > 0");
  if (max_newton_iterations < 1) return fail(why, "max_newton_iterations must be >= 1");
  return true;
}

Network::Network(Mesh mesh, const std::vector<double>& masses, const std::vector<ElementParams>& params,
                 NetworkOptions options)
    : mesh_(std::move(mesh)), options_(options) {
  const int n = mesh_.node_count(), ne = mesh_.element_count();
  if (n < 2 || ne < 1) throw std::invalid_argument("Network: the mesh needs >= 2 nodes and >= 1 element");
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("Network options: " + why);
  if (masses.size() != 1 && static_cast<int>(masses.size()) != n)
    throw std::invalid_argument("Network: masses must have 1 or " + std::to_string(n) + " entries, got " +
                                std::to_string(masses.size()));
  if (params.size() != 1 && static_cast<int>(params.size()) != ne)
    throw std::invalid_argument("Network: params must have 1 or " + std::to_string(ne) + " entries, got " +
                                std::to_string(params.size()));
  masses_.resize(n);
  params_.resize(ne);
  for (int i = 0; i < n; ++i) {
    masses_[i] = masses.size() == 1 ? masses[0] : masses[i];
    if (!(masses_[i] > 0) || !std::isfinite(masses_[i]))
      throw std::invalid_argument("Network: mass of node " + std::to_string(i) + " must be finite and > 0");
  }
  rest_.resize(ne);
  r1_.resize(ne);
  for (int e = 0; e < ne; ++e) {
    params_[e] = params.size() == 1 ? params[0] : params[e];
    if (!params_[e].IsValid(&why)) throw std::invalid_argument("Network: element " + std::to_string(e) + ": " + why);
    const auto [i, j] = mesh_.elements[e];
    if (i < 0 || j < 0 || i >= n || j >= n || i == j)
      throw std::invalid_argument("Network: element " + std::to_string(e) + " has bad node indices");
    rest_[e] = (mesh_.nodes[i] - mesh_.nodes[j]).norm();
    if (!(rest_[e] > kMinLength)) throw std::invalid_argument("Network: element " + std::to_string(e) + " has zero length");
    r1_[e] = params_[e].alpha * rest_[e];
  }
  for (const auto* v : {&options_.ground_stiffness_scale, &options_.ground_damping_scale})
    if (!v->empty() && static_cast<int>(v->size()) != n)
      throw std::invalid_argument("Network: ground scale vectors must be empty or have " + std::to_string(n) +
                                  " entries, got " + std::to_string(v->size()));
  ground_k_.resize(n);
  ground_c_.resize(n);
  for (int i = 0; i < n; ++i) {
    ground_k_[i] = options_.ground_stiffness * (options_.ground_stiffness_scale.empty() ? 1.0 : options_.ground_stiffness_scale[i]);
    ground_c_[i] = options_.ground_damping * (options_.ground_damping_scale.empty() ? 1.0 : options_.ground_damping_scale[i]);
  }
  pinned_.assign(n, 0);
  x0_.resize(2 * n);
  for (int i = 0; i < n; ++i) x0_.segment<2>(2 * i) = mesh_.nodes[i];
  x_ = x0_;
  v_ = Eigen::VectorXd::Zero(2 * n);
  f_ext_ = Eigen::VectorXd::Zero(2 * n);
  vn_ = xn_ = res_ = dv_ = Eigen::VectorXd::Zero(2 * n);

  // Sparsity pattern of the Newton matrix: node diagonal blocks + element coupling blocks.
  std::vector<Eigen::Triplet<double>> trip;
  for (int i = 0; i < n; ++i)
    for (int a = 0; a < 2; ++a)
      for (int b = 0; b < 2; ++b) trip.emplace_back(2 * i + a, 2 * i + b, 1.0);
  for (const auto& [i, j] : mesh_.elements)
    for (int a = 0; a < 2; ++a)
      for (int b = 0; b < 2; ++b) {
        trip.emplace_back(2 * i + a, 2 * j + b, 1.0);
        trip.emplace_back(2 * j + a, 2 * i + b, 1.0);
      }
  jac_.resize(2 * n, 2 * n);
  jac_.setFromTriplets(trip.begin(), trip.end());
  jac_.makeCompressed();
  auto slot = [&](int r, int c) { return static_cast<int>(&jac_.coeffRef(r, c) - jac_.valuePtr()); };
  node_slots_.resize(n);
  for (int i = 0; i < n; ++i)
    node_slots_[i] = {slot(2 * i, 2 * i), slot(2 * i, 2 * i + 1), slot(2 * i + 1, 2 * i), slot(2 * i + 1, 2 * i + 1)};
  elem_slots_.resize(ne);
  for (int e = 0; e < ne; ++e) {
    const auto [i, j] = mesh_.elements[e];
    const int rows[4][2] = {{i, i}, {i, j}, {j, i}, {j, j}};
    for (int blk = 0; blk < 4; ++blk)
      for (int a = 0; a < 2; ++a)
        for (int b = 0; b < 2; ++b) elem_slots_[e][blk * 4 + a * 2 + b] = slot(2 * rows[blk][0] + a, 2 * rows[blk][1] + b);
  }
  ldlt_.analyzePattern(jac_);
}

void Network::pin(int node) {
  if (node < 0 || node >= mesh_.node_count()) throw std::out_of_range("Network::pin: no node " + std::to_string(node));
  pinned_[node] = 1;
  v_.segment<2>(2 * node).setZero();
}

void Network::add_force(const MaterialPoint& p, const Eigen::Vector2d& f) {
  for (int k = 0; k < 3; ++k)
    if (p.weights[k] != 0.0) f_ext_.segment<2>(2 * p.nodes[k]) += p.weights[k] * f;
}

void Network::set_added_mass(int node, const Eigen::Matrix2d& m) {
  if (node < 0 || node >= mesh_.node_count())
    throw std::out_of_range("Network::set_added_mass: no node " + std::to_string(node));
  if (!m.allFinite() || std::abs(m(0, 1) - m(1, 0)) > 1e-12 * (1.0 + m.cwiseAbs().maxCoeff()) || m(0, 0) < 0 || m(1, 1) < 0)
    throw std::invalid_argument("Network::set_added_mass: node " + std::to_string(node) +
                                ": needs a finite symmetric positive semi-definite 2x2 matrix");
  if (added_mass_.empty()) added_mass_.assign(mesh_.node_count(), Eigen::Matrix2d::Zero());
  added_mass_[node] = m;
}

void Network::set_state(const Eigen::VectorXd& x, const Eigen::VectorXd& v) {
  if (x.size() != dof() || v.size() != dof() || !x.allFinite() || !v.allFinite())
    throw std::invalid_argument("Network::set_state: needs finite vectors of size " + std::to_string(dof()));
  x_ = x;
  v_ = v;
  for (int i = 0; i < mesh_.node_count(); ++i)
    if (pinned_[i]) v_.segment<2>(2 * i).setZero();
}

Eigen::Vector2d Network::position(const MaterialPoint& p) const {
  Eigen::Vector2d r = Eigen::Vector2d::Zero();
  for (int k = 0; k < 3; ++k) r += p.weights[k] * x_.segment<2>(2 * p.nodes[k]);
  return r;
}

Eigen::Vector2d Network::velocity(const MaterialPoint& p) const {
  Eigen::Vector2d r = Eigen::Vector2d::Zero();
  for (int k = 0; k < 3; ++k) r += p.weights[k] * v_.segment<2>(2 * p.nodes[k]);
  return r;
}

// Tension s, its rate coefficient eta (ds/dDdot), direction e and length D of element e at
// the trial state, for a (sub)step h (three-element: implicit Euler on R1 over h).
void Network::element_terms(int e, const Eigen::VectorXd& x, const Eigen::VectorXd& v, double h, double* s,
                            double* eta, Eigen::Vector2d* dir, double* length) const {
  const auto [i, j] = mesh_.elements[e];
  const Eigen::Vector2d d = x.segment<2>(2 * i) - x.segment<2>(2 * j);
  double D = d.norm();
  if (D < kMinLength) {
    ++degenerate_;
    *dir = Eigen::Vector2d::UnitX();
    D = kMinLength;
  } else {
    *dir = d / D;
  }
  *length = D;
  const double Ddot = dir->dot(v.segment<2>(2 * i) - v.segment<2>(2 * j));
  const ElementParams& p = params_[e];
  if (p.law == ElementLaw::kVoigt) {
    *s = p.k * (D - rest_[e]) + p.c * Ddot;
    *eta = p.c;
  } else {
    const double L1 = p.alpha * rest_[e];
    const double beta = h / (p.c + p.c2), gamma = 1.0 / (1.0 + beta * p.k);
    const double a = p.c2 * (p.c + p.k * gamma * beta * p.c2) / (p.c + p.c2);
    const double b = p.c2 * p.k * gamma * (r1_[e] - L1) / (p.c + p.c2);
    *s = a * Ddot + b;
    *eta = a;
  }
}

void Network::assemble(const Eigen::VectorXd& x, const Eigen::VectorXd& v, double h) {
  // res_ = M (v - v_old) - h F(x, v);  jac_ = M + h dF/dv + h^2 dF/dx (signs: -dF).
  const int n = mesh_.node_count();
  double* val = jac_.valuePtr();
  std::fill(val, val + jac_.nonZeros(), 0.0);
  for (int i = 0; i < n; ++i) {
    const double mi = masses_[i], kg = ground_k_[i], cg = ground_c_[i];
    res_.segment<2>(2 * i) = mi * (v.segment<2>(2 * i) - v_.segment<2>(2 * i)) -
                             h * (f_ext_.segment<2>(2 * i) - kg * (x.segment<2>(2 * i) - x0_.segment<2>(2 * i)) -
                                  cg * v.segment<2>(2 * i));
    const double diag = mi + h * cg + h * h * kg;
    val[node_slots_[i][0]] += diag;
    val[node_slots_[i][3]] += diag;
    if (!added_mass_.empty()) {
      const Eigen::Matrix2d& a = added_mass_[i];
      res_.segment<2>(2 * i) += a * (v.segment<2>(2 * i) - v_.segment<2>(2 * i));
      for (int k = 0; k < 4; ++k) val[node_slots_[i][k]] += a(k / 2, k % 2);
    }
  }
  for (int e = 0; e < mesh_.element_count(); ++e) {
    double s, eta, D;
    Eigen::Vector2d dir;
    element_terms(e, x, v, h, &s, &eta, &dir, &D);
    const auto [i, j] = mesh_.elements[e];
    // Force on i is -s dir: residual gets +h s dir on i, -h s dir on j.
    res_.segment<2>(2 * i) += h * s * dir;
    res_.segment<2>(2 * j) -= h * s * dir;
    const double kappa = params_[e].law == ElementLaw::kVoigt ? params_[e].k : 0.0;
    const Eigen::Matrix2d eeT = dir * dir.transpose();
    const Eigen::Matrix2d P = Eigen::Matrix2d::Identity() - eeT;
    const Eigen::Matrix2d B = (h * eta + h * h * kappa) * eeT + (h * h * std::max(s, 0.0) / D) * P;
    const auto& sl = elem_slots_[e];
    for (int a = 0; a < 2; ++a)
      for (int b = 0; b < 2; ++b) {
        const double bv = B(a, b);
        val[sl[0 + a * 2 + b]] += bv;
        val[sl[4 + a * 2 + b]] -= bv;
        val[sl[8 + a * 2 + b]] -= bv;
        val[sl[12 + a * 2 + b]] += bv;
      }
  }
  // Pinned nodes: identity rows/columns, zero residual.
  for (int i = 0; i < n; ++i) {
    if (!pinned_[i]) continue;
    res_.segment<2>(2 * i).setZero();
    for (int a = 0; a < 2; ++a) {
      const int col = 2 * i + a;
      for (Eigen::SparseMatrix<double>::InnerIterator it(jac_, col); it; ++it) {
        it.valueRef() = 0.0;
      }
    }
  }
  bool any_pinned = false;
  for (int i = 0; i < n; ++i) any_pinned |= pinned_[i] != 0;
  if (any_pinned) {
    for (int col = 0; col < jac_.outerSize(); ++col)
      for (Eigen::SparseMatrix<double>::InnerIterator it(jac_, col); it; ++it)
        if (pinned_[it.row() / 2]) it.valueRef() = (it.row() == it.col()) ? 1.0 : 0.0;
    for (int i = 0; i < n; ++i)
      if (pinned_[i]) {
        val[node_slots_[i][0]] = 1.0;
        val[node_slots_[i][1]] = 0.0;
        val[node_slots_[i][2]] = 0.0;
        val[node_slots_[i][3]] = 1.0;
      }
  }
}

StepReport Network::step(double h) {
  if (!(h > 0) || !std::isfinite(h)) throw std::invalid_argument("Network::step: h must be finite and > 0");
  const bool midpoint = options_.integrator == Integrator::kImplicitMidpoint;
  const double hs = midpoint ? 0.5 * h : h;  // Newton on v' with x' = x + hs v'
  StepReport rep;
  vn_ = v_;
  for (int it = 0; it < options_.max_newton_iterations; ++it) {
    xn_ = x_ + hs * vn_;
    assemble(xn_, vn_, hs);
    if (it == 0 || !options_.chord_newton) {
      ldlt_.factorize(jac_);
      if (ldlt_.info() != Eigen::Success) break;
    }
    dv_ = ldlt_.solve(res_);
    vn_ -= dv_;
    rep.iterations = it + 1;
    rep.last_correction = dv_.lpNorm<Eigen::Infinity>();
    if (!std::isfinite(rep.last_correction)) break;
    if (rep.last_correction <= options_.velocity_tolerance) {
      rep.converged = true;
      break;
    }
  }
  if (!vn_.allFinite()) {
    rep.converged = false;
    return rep;  // keep the old state
  }
  xn_ = x_ + hs * vn_;
  // Three-element internal states at the converged iterate.
  for (int e = 0; e < mesh_.element_count(); ++e) {
    const ElementParams& p = params_[e];
    if (p.law != ElementLaw::kThreeElement) continue;
    const auto [i, j] = mesh_.elements[e];
    const Eigen::Vector2d d = xn_.segment<2>(2 * i) - xn_.segment<2>(2 * j);
    const double D = std::max(d.norm(), kMinLength);
    const double Ddot = (d / D).dot(vn_.segment<2>(2 * i) - vn_.segment<2>(2 * j));
    const double L1 = p.alpha * rest_[e];
    const double beta = hs / (p.c + p.c2), gamma = 1.0 / (1.0 + beta * p.k);
    const double r1n = L1 + gamma * (r1_[e] - L1 + beta * p.c2 * Ddot);
    r1_[e] = midpoint ? 2.0 * r1n - r1_[e] : r1n;
  }
  if (midpoint) {
    x_ += h * vn_;
    v_ = 2.0 * vn_ - v_;
  } else {
    x_ = xn_;
    v_ = vn_;
  }
  for (int i = 0; i < mesh_.node_count(); ++i)
    if (pinned_[i]) v_.segment<2>(2 * i).setZero();
  time_ += h;
  return rep;
}

double Network::element_tension(int e) const {
  if (e < 0 || e >= mesh_.element_count()) throw std::out_of_range("Network::element_tension: no element " + std::to_string(e));
  const auto [i, j] = mesh_.elements[e];
  const Eigen::Vector2d d = x_.segment<2>(2 * i) - x_.segment<2>(2 * j);
  const double D = std::max(d.norm(), kMinLength);
  const double Ddot = (d / D).dot(v_.segment<2>(2 * i) - v_.segment<2>(2 * j));
  const ElementParams& p = params_[e];
  if (p.law == ElementLaw::kVoigt) return p.k * (D - rest_[e]) + p.c * Ddot;
  return p.c2 * (p.c * Ddot + p.k * (r1_[e] - p.alpha * rest_[e])) / (p.c + p.c2);
}

double Network::element_r1(int e) const {
  if (e < 0 || e >= mesh_.element_count()) throw std::out_of_range("Network::element_r1: no element " + std::to_string(e));
  if (params_[e].law == ElementLaw::kThreeElement) return r1_[e];
  const auto [i, j] = mesh_.elements[e];
  return (x_.segment<2>(2 * i) - x_.segment<2>(2 * j)).norm();
}

double Network::kinetic_energy() const {
  double t = 0.0;
  for (int i = 0; i < mesh_.node_count(); ++i) t += 0.5 * masses_[i] * v_.segment<2>(2 * i).squaredNorm();
  return t;
}

double Network::potential_energy() const {
  double u = 0.0;
  for (int i = 0; i < mesh_.node_count(); ++i) u += 0.5 * ground_k_[i] * (x_ - x0_).segment<2>(2 * i).squaredNorm();
  for (int e = 0; e < mesh_.element_count(); ++e) {
    const auto [i, j] = mesh_.elements[e];
    const ElementParams& p = params_[e];
    if (p.law == ElementLaw::kVoigt) {
      const double D = (x_.segment<2>(2 * i) - x_.segment<2>(2 * j)).norm();
      u += 0.5 * p.k * (D - rest_[e]) * (D - rest_[e]);
    } else {
      const double dr = r1_[e] - p.alpha * rest_[e];
      u += 0.5 * p.k * dr * dr;
    }
  }
  return u;
}

Eigen::Vector2d Network::momentum() const {
  Eigen::Vector2d p = Eigen::Vector2d::Zero();
  for (int i = 0; i < mesh_.node_count(); ++i) p += masses_[i] * v_.segment<2>(2 * i);
  return p;
}

Eigen::SparseMatrix<double> Network::static_stiffness() const {
  const int n = mesh_.node_count();
  std::vector<Eigen::Triplet<double>> trip;
  for (int i = 0; i < 2 * n; ++i) trip.emplace_back(i, i, ground_k_[i / 2]);
  for (int e = 0; e < mesh_.element_count(); ++e) {
    const ElementParams& p = params_[e];
    if (p.law != ElementLaw::kVoigt) continue;
    const auto [i, j] = mesh_.elements[e];
    const Eigen::Vector2d d = x_.segment<2>(2 * i) - x_.segment<2>(2 * j);
    const double D = std::max(d.norm(), kMinLength);
    const Eigen::Vector2d dir = d / D;
    const double s = p.k * (D - rest_[e]);
    const Eigen::Matrix2d B = p.k * dir * dir.transpose() + (s / D) * (Eigen::Matrix2d::Identity() - dir * dir.transpose());
    for (int a = 0; a < 2; ++a)
      for (int b = 0; b < 2; ++b) {
        trip.emplace_back(2 * i + a, 2 * i + b, B(a, b));
        trip.emplace_back(2 * j + a, 2 * j + b, B(a, b));
        trip.emplace_back(2 * i + a, 2 * j + b, -B(a, b));
        trip.emplace_back(2 * j + a, 2 * i + b, -B(a, b));
      }
  }
  for (int i = 0; i < n; ++i)
    if (pinned_[i]) {
      // Pinned: replace the rows/columns by identity (the displacement there is zero).
      for (auto& t : trip)
        if (t.row() / 2 == i || t.col() / 2 == i) t = Eigen::Triplet<double>(t.row(), t.col(), 0.0);
      trip.emplace_back(2 * i, 2 * i, 1.0);
      trip.emplace_back(2 * i + 1, 2 * i + 1, 1.0);
    }
  Eigen::SparseMatrix<double> K(2 * n, 2 * n);
  K.setFromTriplets(trip.begin(), trip.end());
  return K;
}

Eigen::Matrix2d Network::point_stiffness(const MaterialPoint& p) const {
  // Rigid-body modes are only suppressed by the table springs or by two distinct pins.
  int pins = 0;
  for (char c : pinned_) pins += c != 0;
  if (!(*std::min_element(ground_k_.begin(), ground_k_.end()) > 0) && pins < 2)
    throw std::runtime_error(
        "Network::point_stiffness: the network is not supported (no ground springs and fewer than 2 pinned nodes)");
  const Eigen::SparseMatrix<double> K = static_stiffness();
  Eigen::MatrixXd W = Eigen::MatrixXd::Zero(dof(), 2);
  for (int k = 0; k < 3; ++k)
    if (!pinned_[p.nodes[k]]) W.block<2, 2>(2 * p.nodes[k], 0) += p.weights[k] * Eigen::Matrix2d::Identity();
  Eigen::SparseLU<Eigen::SparseMatrix<double>> lu(K);
  if (lu.info() != Eigen::Success) throw std::runtime_error("Network::point_stiffness: the network is not supported (K singular)");
  const Eigen::MatrixXd X = lu.solve(W);
  if (!X.allFinite() || (K * X - W).norm() > 1e-8 * W.norm())
    throw std::runtime_error("Network::point_stiffness: the static stiffness is singular (mechanism in the mesh?)");
  const Eigen::Matrix2d C = W.transpose() * X;
  if (!C.allFinite() || !(std::abs(C.determinant()) > 1e-30))
    throw std::runtime_error("Network::point_stiffness: the network is not supported at this point (K singular)");
  return C.inverse();
}

}  // namespace pliant::mass_spring
