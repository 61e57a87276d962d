#include "hwsim/foam_bench/foam_truth.hpp"

#include <random>

#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace pliant::hwsim {

struct FoamTruth::Element {
  std::array<int, 4> n{};
  Eigen::Matrix3d Dm_inv;
  double volume = 0.0;
  Eigen::Matrix3d Sv = Eigen::Matrix3d::Zero();      // viscous 2nd PK stress, committed
  Eigen::Matrix3d E_prev = Eigen::Matrix3d::Zero();  // Green strain, committed
  Eigen::Matrix3d Sv_trial = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d E_trial = Eigen::Matrix3d::Zero();
};

namespace {
bool fail(std::string* why, const std::string& s) {
  if (why) *why = s;
  return false;
}
}  // namespace

bool FoamMaterial::IsValid(std::string* why) const {
  if (!(youngs_modulus > 0) || !std::isfinite(youngs_modulus)) return fail(why, "youngs_modulus must be > 0");
  if (!(poisson_ratio > -0.9 && poisson_ratio < 0.49)) return fail(why, "poisson_ratio must be in (-0.9, 0.49)");
  if (!(density > 0)) return fail(why, "density must be > 0");
  if (!(prony_g >= 0 && prony_g < 10)) return fail(why, "prony_g must be in [0, 10)");
  if (!(prony_tau > 0)) return fail(why, "prony_tau must be > 0");
  if (!(air_damping >= 0)) return fail(why, "air_damping must be >= 0");
  return true;
}

FoamMaterial table_foam(const std::string& material, std::uint64_t seed, double scatter) {
  if (material != "soft" && material != "hard")
    throw std::invalid_argument("table_foam: material must be soft or hard, not '" + material + "'");
  if (!(scatter >= 0.0 && scatter <= 0.5)) throw std::invalid_argument("table_foam: scatter must be in [0, 0.5]");
  const bool soft = material == "soft";
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  FoamMaterial m;
  m.youngs_modulus = (soft ? 9000.0 : 18500.0) * std::exp(scatter * n01(rng) - 0.5 * scatter * scatter);
  m.poisson_ratio = 0.15;
  m.density = soft ? 26.0 : 45.0;
  return m;
}

bool FoamTruthOptions::IsValid(std::string* why) const {
  if (object != "bar" && object != "block" && object != "cube")
    return fail(why, "object must be bar, block or cube, not '" + object + "'");
  if (object == "cube" && !(cube_edge > 0.0 && cube_edge < 10.0)) return fail(why, "cube_edge must be in (0, 10) m");
  if (refine < 1 || refine > 6) return fail(why, "refine must be in [1, 6]");
  if (newton_iterations < 1) return fail(why, "newton_iterations must be >= 1");
  if (refactor_interval < 1) return fail(why, "refactor_interval must be >= 1");
  if (!gravity.allFinite()) return fail(why, "gravity must be finite");
  return material.IsValid(why);
}

FoamTruth::FoamTruth(const FoamTruthOptions& options) : o_(options) {
  std::string why;
  if (!o_.IsValid(&why)) throw std::invalid_argument("FoamTruth: " + why);
  if (o_.object == "cube") {
    // The press's cube: bottom clamped (bonded to the base), the top face's corners as the
    // "grasp" triangle, so the patch below is the whole top face (bonded to the plate).
    const double a = o_.cube_edge;
    const int m = 4 * o_.refine + 1;
    object_.name = "cube";
    object_.size = Eigen::Vector3d(a, a, a);
    object_.grid = {m, m, m};
    object_.mesh = fem::make_box_mesh(object_.size, object_.grid);
    object_.fixed_nodes = object_.mesh.nodes_on_plane(2, 0.0);
    object_.grasp_nodes = {object_.mesh.nearest_node({0, 0, a}), object_.mesh.nearest_node({a, 0, a}),
                           object_.mesh.nearest_node({0, a, a})};
  } else {
    object_ = fem::make_object(o_.object, o_.refine);
  }
  const auto& mesh = object_.mesh;
  const int n = mesh.node_count();
  const double E = o_.material.youngs_modulus, nu = o_.material.poisson_ratio;
  mu_ = E / (2.0 * (1.0 + nu));
  lambda_ = E * nu / ((1.0 + nu) * (1.0 - 2.0 * nu));

  // Grasp patch: nodes on the grasp triangle's plane inside its bounding box.
  Eigen::Vector3d lo = mesh.nodes[object_.grasp_nodes[0]], hi = lo;
  for (int g : object_.grasp_nodes) {
    lo = lo.cwiseMin(mesh.nodes[g]);
    hi = hi.cwiseMax(mesh.nodes[g]);
  }
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d& p = mesh.nodes[i];
    if ((p.array() >= lo.array() - 1e-9).all() && (p.array() <= hi.array() + 1e-9).all()) patch_.push_back(i);
  }

  mass_ = Eigen::VectorXd::Zero(3 * n);
  elements_.resize(mesh.tets.size());
  for (std::size_t e = 0; e < mesh.tets.size(); ++e) {
    Element& el = elements_[e];
    el.n = mesh.tets[e];
    Eigen::Matrix3d Dm;
    for (int c = 0; c < 3; ++c) Dm.col(c) = mesh.nodes[el.n[c + 1]] - mesh.nodes[el.n[0]];
    el.volume = Dm.determinant() / 6.0;
    el.Dm_inv = Dm.inverse();
    const double m = o_.material.density * el.volume / 4.0;
    for (int a = 0; a < 4; ++a) mass_.segment<3>(3 * el.n[a]).array() += m;
    total_mass_ += 4.0 * m;
  }
  x_.resize(3 * n);
  for (int i = 0; i < n; ++i) x_.segment<3>(3 * i) = mesh.nodes[i];
  v_ = Eigen::VectorXd::Zero(3 * n);
  x_prev_ = x_;
  residual_ = Eigen::VectorXd::Zero(3 * n);

  // Free DOFs: all but the clamped nodes and the grasp patch.
  dof_to_free_.assign(3 * n, 0);
  for (int i : object_.fixed_nodes)
    for (int k = 0; k < 3; ++k) dof_to_free_[3 * i + k] = -1;
  for (int i : patch_)
    for (int k = 0; k < 3; ++k) dof_to_free_[3 * i + k] = -1;
  for (int d = 0; d < 3 * n; ++d)
    if (dof_to_free_[d] == 0) dof_to_free_[d] = n_free_++;
    else dof_to_free_[d] = -1;

  // Sparsity pattern once; per element the value slots of its 12 x 12 block.
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(elements_.size() * 144);
  for (const Element& el : elements_)
    for (int a = 0; a < 12; ++a)
      for (int b = 0; b < 12; ++b) {
        const int r = dof_to_free_[3 * el.n[a / 3] + a % 3], c = dof_to_free_[3 * el.n[b / 3] + b % 3];
        if (r >= 0 && c >= 0) trip.emplace_back(r, c, 1.0);
      }
  K_.resize(n_free_, n_free_);
  K_.setFromTriplets(trip.begin(), trip.end());
  K_.makeCompressed();
  slot_.resize(elements_.size());
  for (std::size_t e = 0; e < elements_.size(); ++e) {
    const Element& el = elements_[e];
    for (int a = 0; a < 12; ++a)
      for (int b = 0; b < 12; ++b) {
        const int r = dof_to_free_[3 * el.n[a / 3] + a % 3], c = dof_to_free_[3 * el.n[b / 3] + b % 3];
        int s = -1;
        if (r >= 0 && c >= 0) {
          const int* begin = K_.innerIndexPtr() + K_.outerIndexPtr()[c];
          const int* end = K_.innerIndexPtr() + K_.outerIndexPtr()[c + 1];
          s = static_cast<int>(std::lower_bound(begin, end, r) - K_.innerIndexPtr());
        }
        slot_[e][a * 12 + b] = s;
      }
  }
  // Settle under gravity, rig holding the patch.
  solve_static(12);
}

FoamTruth::~FoamTruth() = default;

void FoamTruth::close_hand() {
  closed_ = true;
  motion_.setIdentity();
  patch_at_close_.clear();
  for (int i : patch_) patch_at_close_.push_back(x_.segment<3>(3 * i));
}

void FoamTruth::open_hand() {
  // The rig takes the patch back where it is.
  closed_ = false;
}

void FoamTruth::set_grasp_motion(const Eigen::Isometry3d& T_motion) {
  if (closed_) motion_ = T_motion;
}

void FoamTruth::assemble(double dt, bool with_tangent) {
  const double g = o_.material.prony_g;
  double relax = 0.0, gamma = 1.0;
  if (dt > 0) {
    relax = std::exp(-dt / o_.material.prony_tau);
    gamma = (1.0 - relax) * o_.material.prony_tau / dt;
  }
  const bool viscous = dt > 0 && g > 0;
  const double gg = g * gamma;
  residual_.setZero();
  if (with_tangent) std::fill(K_.valuePtr(), K_.valuePtr() + K_.nonZeros(), 0.0);
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  auto svk = [&](const Eigen::Matrix3d& E) -> Eigen::Matrix3d { return lambda_ * E.trace() * I + 2.0 * mu_ * E; };

  for (std::size_t e = 0; e < elements_.size(); ++e) {
    Element& el = elements_[e];
    Eigen::Matrix3d Ds;
    const Eigen::Vector3d x0 = x_.segment<3>(3 * el.n[0]);
    for (int c = 0; c < 3; ++c) Ds.col(c) = x_.segment<3>(3 * el.n[c + 1]) - x0;
    const Eigen::Matrix3d F = Ds * el.Dm_inv;
    double J = F.determinant();
    if (J <= 0.05) {
      ++counters_.inverted_elements;
      J = 0.05;  // keep ln J finite; the tangent below stays usable
    }
    const Eigen::Matrix3d Finv = F.inverse();
    const Eigen::Matrix3d FinvT = Finv.transpose();
    const double lnJ = std::log(J);
    Eigen::Matrix3d P = mu_ * (F - FinvT) + lambda_ * lnJ * FinvT;
    if (viscous) {
      el.E_trial = 0.5 * (F.transpose() * F - I);
      el.Sv_trial = relax * el.Sv + gg * (svk(el.E_trial) - svk(el.E_prev));
      P += F * el.Sv_trial;
    }
    // Nodal internal forces: node c+1 gets column c of V P Dm^-T, node 0 minus their sum.
    const Eigen::Matrix3d H = el.volume * P * el.Dm_inv.transpose();
    Eigen::Matrix<double, 12, 1> fe;
    fe.segment<3>(0) = -(H.col(0) + H.col(1) + H.col(2));
    for (int c = 0; c < 3; ++c) fe.segment<3>(3 * (c + 1)) = H.col(c);
    for (int a = 0; a < 4; ++a) residual_.segment<3>(3 * el.n[a]) += fe.segment<3>(3 * a);
    if (!with_tangent) continue;

    // Tangent column by column: dF for a unit move of DOF b.
    const double mlj = mu_ - lambda_ * lnJ;
    for (int b = 0; b < 12; ++b) {
      const int node = b / 3, k = b % 3;
      Eigen::Matrix3d dDs = Eigen::Matrix3d::Zero();
      if (node == 0) dDs.row(k).setConstant(-1.0);
      else dDs(k, node - 1) = 1.0;
      const Eigen::Matrix3d dF = dDs * el.Dm_inv;
      Eigen::Matrix3d dP = mu_ * dF + mlj * FinvT * dF.transpose() * FinvT + lambda_ * (Finv * dF).trace() * FinvT;
      if (viscous) {
        const Eigen::Matrix3d FtdF = F.transpose() * dF;
        const Eigen::Matrix3d dE = 0.5 * (FtdF + FtdF.transpose());
        dP += dF * el.Sv_trial + F * (gg * svk(dE));
      }
      const Eigen::Matrix3d dH = el.volume * dP * el.Dm_inv.transpose();
      Eigen::Matrix<double, 12, 1> col;
      col.segment<3>(0) = -(dH.col(0) + dH.col(1) + dH.col(2));
      for (int c = 0; c < 3; ++c) col.segment<3>(3 * (c + 1)) = dH.col(c);
      const auto& sl = slot_[e];
      for (int a = 0; a < 12; ++a) {
        const int s = sl[a * 12 + b];
        if (s >= 0) K_.valuePtr()[s] += col(a);
      }
    }
  }
  // Gravity, inertia and air damping (lumped).
  for (int d = 0; d < residual_.size(); ++d) residual_(d) -= mass_(d) * o_.gravity(d % 3);
  if (dt > 0) {
    const double c_in = 1.0 / (dt * dt) + o_.material.air_damping / dt;
    for (int d = 0; d < residual_.size(); ++d) {
      residual_(d) += mass_(d) * ((x_(d) - x_prev_(d) - dt * v_(d)) / (dt * dt) +
                                  o_.material.air_damping * (x_(d) - x_prev_(d)) / dt);
      const int f = dof_to_free_[d];
      if (with_tangent && f >= 0) K_.coeffRef(f, f) += mass_(d) * c_in;
    }
  }
}

void FoamTruth::newton(double dt, int iterations) {
  const auto free_norm = [&] {
    double rn = 0.0;
    for (int d = 0; d < residual_.size(); ++d)
      if (dof_to_free_[d] >= 0) rn += residual_(d) * residual_(d);
    return std::sqrt(rn);
  };
  if (dt != factor_dt_ || steps_since_factor_ >= o_.refactor_interval) factor_valid_ = false;
  double first = -1.0;
  for (int it = 0; it < iterations; ++it) {
    const bool refactor = !factor_valid_;
    assemble(dt, refactor);
    const double rn = free_norm();
    if (first < 0) first = rn;
    counters_.last_residual = rn;
    if (rn < o_.newton_tolerance) return;
    if (refactor) {
      if (!analysed_) {
        ldlt_.analyzePattern(K_);
        analysed_ = true;
      }
      ldlt_.factorize(K_);
      ++counters_.factorizations;
      if (ldlt_.info() != Eigen::Success) {
        ++counters_.solver_failures;
        return;
      }
      factor_valid_ = true;
      factor_dt_ = dt;
      steps_since_factor_ = 0;
    }
    Eigen::VectorXd r(n_free_);
    for (int d = 0; d < residual_.size(); ++d)
      if (dof_to_free_[d] >= 0) r(dof_to_free_[d]) = residual_(d);
    const Eigen::VectorXd dx = ldlt_.solve(r);
    // Step limit: no node moves more than 1 cm per iteration (keeps a poor tangent from
    // inverting elements).
    double scale = 1.0;
    const double m = dx.cwiseAbs().maxCoeff();
    if (m > 0.01) scale = 0.01 / m;
    for (int d = 0; d < residual_.size(); ++d)
      if (dof_to_free_[d] >= 0) x_(d) -= scale * dx(dof_to_free_[d]);
  }
  // Residual at the final iterate (the patch reaction is read from it).
  assemble(dt, false);
  counters_.last_residual = free_norm();
  // A stale tangent that no longer contracts well: refresh it next step.
  if (counters_.last_residual > o_.newton_tolerance && counters_.last_residual > 0.05 * first) factor_valid_ = false;
}

void FoamTruth::solve_static(int iterations) {
  for (int k = 0; k < iterations; ++k) {
    factor_valid_ = false;  // full Newton
    newton(0.0, 1);
  }
  factor_valid_ = false;
  for (Element& el : elements_) {
    el.Sv.setZero();
    Eigen::Matrix3d Ds;
    for (int c = 0; c < 3; ++c) Ds.col(c) = x_.segment<3>(3 * el.n[c + 1]) - x_.segment<3>(3 * el.n[0]);
    const Eigen::Matrix3d F = Ds * el.Dm_inv;
    el.E_prev = 0.5 * (F.transpose() * F - Eigen::Matrix3d::Identity());
  }
  // Reaction at the patch (the rig's) from the static residual.
  patch_wrench_.setZero();
  for (int i : patch_) {
    const Eigen::Vector3d r = residual_.segment<3>(3 * i);
    patch_wrench_.head<3>() += r;
    patch_wrench_.tail<3>() += x_.segment<3>(3 * i).cross(r);
  }
  v_.setZero();
  x_prev_ = x_;
}

void FoamTruth::step(double dt) {
  if (!(dt > 0)) throw std::invalid_argument("FoamTruth::step: dt must be > 0");
  x_prev_ = x_;
  // Prescribed patch positions; free DOFs predicted with the current velocity.
  if (closed_) {
    for (std::size_t k = 0; k < patch_.size(); ++k) x_.segment<3>(3 * patch_[k]) = motion_ * patch_at_close_[k];
  }
  for (int d = 0; d < x_.size(); ++d)
    if (dof_to_free_[d] >= 0) x_(d) += dt * v_(d);
  newton(dt, o_.newton_iterations);
  ++steps_since_factor_;
  if (o_.material.prony_g > 0)
    for (Element& el : elements_) {
      el.Sv = el.Sv_trial;
      el.E_prev = el.E_trial;
    }
  v_ = (x_ - x_prev_) / dt;
  // The reaction at the prescribed patch: what holds it there (hand or rig).
  patch_wrench_.setZero();
  for (int i : patch_) {
    const Eigen::Vector3d r = residual_.segment<3>(3 * i);
    patch_wrench_.head<3>() += r;
    patch_wrench_.tail<3>() += x_.segment<3>(3 * i).cross(r);
  }
  ++counters_.steps;
}

Vector6d FoamTruth::hand_wrench() const { return closed_ ? patch_wrench_ : Vector6d::Zero(); }

double FoamTruth::kinetic_energy() const { return 0.5 * (mass_.array() * v_.array().square()).sum(); }

}  // namespace pliant::hwsim
