#include "estimation/material_fit/material_fit.hpp"

#include <Eigen/LU>

#include <ceres/ceres.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "estimation/fem_deformation/corotational_fem.hpp"

namespace pliant::material_fit {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kScale = 1e4;  // Pa: the fit's parameter is E / kScale (well conditioned)
}  // namespace

void FitOptions::validate() const {
  if (!(youngs_modulus_initial > 0.0) || !std::isfinite(youngs_modulus_initial))
    throw std::invalid_argument("FitOptions: youngs_modulus_initial must be > 0 Pa");
  if (!(poisson_min >= -0.99 && poisson_min < poisson_max && poisson_max < 0.5))
    throw std::invalid_argument("FitOptions: need -0.99 <= poisson_min < poisson_max < 0.5");
  if (!(poisson_ratio >= poisson_min && poisson_ratio <= poisson_max))
    throw std::invalid_argument("FitOptions: poisson_ratio outside [poisson_min, poisson_max]");
  if (!(nu_step > 0.0 && nu_step < 0.05)) throw std::invalid_argument("FitOptions: nu_step must be in (0, 0.05)");
  if (max_iterations < 1) throw std::invalid_argument("FitOptions: max_iterations must be >= 1");
}

std::vector<int> ProbeModel::grasp_patch(const fem::BoxObject& object) {
  // The hand's pad (the rectangle the contact triangle spans). The triangle alone (half of it)
  // left the model's grasp free to tilt about the hypotenuse: softer than a rigid hand.
  return fem::grasp_pad(object);
}

ProbeModel::ProbeModel(fem::BoxObject object, ProbeGravity gravity) : object_(std::move(object)), gravity_(gravity) {
  patch_ = grasp_patch(object_);
  constrained_ = object_.fixed_nodes;
  constrained_.insert(constrained_.end(), patch_.begin(), patch_.end());
}

Eigen::Vector3d ProbeModel::force(const Eigen::Vector3d& d, double E, double nu) {
  fem::Material m;
  m.youngs_modulus = E;
  m.poisson_ratio = nu;
  fem::CorotationalFem model(object_.mesh, m, constrained_);
  for (int g : patch_) model.set_constrained_position(g, object_.mesh.nodes[g] + d);
  const fem::StaticStats s = model.solve_static(Eigen::VectorXd::Zero(model.dof_count()), 40, 1e-9);
  ++solves_;
  newton_ += s.iterations;
  if (!s.converged)
    throw std::runtime_error("ProbeModel: static solve did not converge for d = (" + std::to_string(d.x()) + ", " +
                             std::to_string(d.y()) + ", " + std::to_string(d.z()) + ") m");
  const Eigen::VectorXd f = model.internal_forces(model.positions());
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int g : patch_) sum += f.segment<3>(3 * g);
  return sum;
}

Eigen::VectorXd ProbeModel::response(const std::vector<Eigen::Vector3d>& d, double E, double nu) {
  Eigen::VectorXd out(3 * d.size());
  if (!has_gravity()) {
    for (size_t k = 0; k < d.size(); ++k) out.segment<3>(3 * k) = force(d[k], E, nu);
    return out;
  }
  if (d != gravity_cache_d_) {
    gravity_cache_.clear();
    gravity_cache_d_ = d;
    warm_probe_.clear();
  }
  for (const auto& c : gravity_cache_)
    if (c.E == E && c.nu == nu) return c.response;
  fem::Material m;
  m.youngs_modulus = E;
  m.poisson_ratio = nu;
  m.density = gravity_.density;
  fem::FemOptions fo;
  fo.gravity = gravity_.gravity;
  fem::CorotationalFem model(object_.mesh, m, constrained_, fo);
  const Eigen::VectorXd zero_v = Eigen::VectorXd::Zero(model.dof_count());
  const bool warm = warm_probe_.size() == d.size() && warm_nu_ == nu && warm_E_ > 0.0;
  if (warm) model.set_state(model.rest_positions() + (warm_E_ / E) * (warm_rest_ - model.rest_positions()), zero_v);
  const auto pad_force = [&](const Eigen::Vector3d& dk) {
    const fem::StaticStats s = model.solve_static(Eigen::VectorXd::Zero(model.dof_count()), 60, 1e-9);
    ++solves_;
    newton_ += s.iterations;
    if (!s.converged)
      throw std::runtime_error("ProbeModel: static solve with gravity did not converge for d = (" + std::to_string(dk.x()) +
                               ", " + std::to_string(dk.y()) + ", " + std::to_string(dk.z()) + ") m");
    const Eigen::VectorXd f = model.internal_forces(model.positions());
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (int g : patch_) sum += f.segment<3>(3 * g) - model.gravity_forces().segment<3>(3 * g);
    return sum;
  };
  const Eigen::Vector3d f0 = pad_force(Eigen::Vector3d::Zero());
  const Eigen::VectorXd q_rest = model.positions();
  std::vector<Eigen::VectorXd> probe_states(d.size());
  for (size_t k = 0; k < d.size(); ++k) {
    model.set_state(warm ? Eigen::VectorXd(q_rest + (warm_probe_[k] - warm_rest_)) : q_rest, zero_v);
    for (int g : patch_) model.set_constrained_position(g, object_.mesh.nodes[g] + d[k]);
    out.segment<3>(3 * k) = pad_force(d[k]) - f0;
    probe_states[k] = model.positions();
  }
  warm_E_ = E;
  warm_nu_ = nu;
  warm_rest_ = q_rest;
  warm_probe_ = std::move(probe_states);
  if (gravity_cache_.size() >= 4) gravity_cache_.erase(gravity_cache_.begin());
  gravity_cache_.push_back({E, nu, out});
  return out;
}

Eigen::Matrix3d pad_stiffness(ProbeModel& model, double E, double nu, double step) {
  if (!(step > 0.0)) throw std::invalid_argument("pad_stiffness: step must be > 0");
  std::vector<Eigen::Vector3d> d;
  for (int j = 0; j < 3; ++j) {
    const Eigen::Vector3d e = step * Eigen::Vector3d::Unit(j);
    d.push_back(e);
    d.push_back(-e);
  }
  const Eigen::VectorXd f = model.response(d, E, nu);
  Eigen::Matrix3d K;
  for (int j = 0; j < 3; ++j) K.col(j) = (f.segment<3>(6 * j) - f.segment<3>(6 * j + 3)) / (2.0 * step);
  return K;
}

Eigen::Matrix3d pad_force_correction(const Eigen::Matrix3d& k_estimator, const Eigen::Matrix3d& k_physical) {
  const Eigen::FullPivLU<Eigen::Matrix3d> lu(k_physical);
  if (!k_physical.allFinite() || lu.rank() < 3)
    throw std::runtime_error("pad_force_correction: the physical model's pad stiffness is singular");
  return k_estimator * lu.inverse();
}

int refinement_within(const std::string& object, int refine, long max_nodes) {
  if (refine < 1) throw std::invalid_argument("refinement_within: refine must be >= 1");
  if (max_nodes < 0) throw std::invalid_argument("refinement_within: max_nodes must be >= 0");
  while (refine > 1 && max_nodes > 0 && fem::make_object(object, refine).mesh.node_count() > max_nodes) --refine;
  return refine;
}

const Eigen::VectorXd& ProbeModel::unit_response(const std::vector<Eigen::Vector3d>& d, double nu) {
  bool same_d = d.size() == cache_d_.size();
  for (size_t k = 0; same_d && k < d.size(); ++k) same_d = d[k] == cache_d_[k];
  if (!same_d) {
    cache_.clear();
    cache_d_ = d;
  }
  for (const auto& [n, u] : cache_)
    if (n == nu) return u;
  Eigen::VectorXd u(3 * d.size());
  for (size_t k = 0; k < d.size(); ++k) u.segment<3>(3 * k) = force(d[k], kScale, nu) / kScale;
  if (cache_.size() >= 8) cache_.erase(cache_.begin());
  cache_.emplace_back(nu, std::move(u));
  return cache_.back().second;
}

namespace {

// Residuals r = (E/kScale) * kScale * U(nu) - F, parameters [e = E/kScale] and optionally [nu].
class ProbeCost : public ceres::CostFunction {
 public:
  ProbeCost(ProbeModel& model, std::vector<Eigen::Vector3d> d, Eigen::VectorXd f, bool fit_nu, double nu_fixed,
            double nu_step)
      : model_(model), d_(std::move(d)), f_(std::move(f)), fit_nu_(fit_nu), nu_fixed_(nu_fixed), h_(nu_step) {
    set_num_residuals(static_cast<int>(f_.size()));
    mutable_parameter_block_sizes()->push_back(1);
    if (fit_nu_) mutable_parameter_block_sizes()->push_back(1);
  }
  bool Evaluate(double const* const* p, double* residuals, double** jacobians) const override {
    const double e = p[0][0];
    const double nu = fit_nu_ ? p[1][0] : nu_fixed_;
    try {
      if (model_.has_gravity()) {
        const Eigen::VectorXd r = model_.response(d_, e * kScale, nu);
        Eigen::Map<Eigen::VectorXd>(residuals, f_.size()) = r - f_;
        if (jacobians && jacobians[0]) Eigen::Map<Eigen::VectorXd>(jacobians[0], f_.size()) = r / e;
        return true;
      }
      const Eigen::VectorXd u = model_.unit_response(d_, nu);  // copy: the cache may move
      Eigen::Map<Eigen::VectorXd>(residuals, f_.size()) = e * kScale * u - f_;
      if (jacobians && jacobians[0]) Eigen::Map<Eigen::VectorXd>(jacobians[0], f_.size()) = kScale * u;
      if (fit_nu_ && jacobians && jacobians[1]) {
        const Eigen::VectorXd up = model_.unit_response(d_, nu + h_);
        const Eigen::VectorXd um = model_.unit_response(d_, nu - h_);
        Eigen::Map<Eigen::VectorXd>(jacobians[1], f_.size()) = e * kScale * (up - um) / (2 * h_);
      }
    } catch (const std::exception&) {
      return false;  // Ceres shortens the step
    }
    return true;
  }

 private:
  ProbeModel& model_;
  std::vector<Eigen::Vector3d> d_;
  Eigen::VectorXd f_;
  bool fit_nu_;
  double nu_fixed_, h_;
};

}  // namespace

FitResult fit_material(ProbeModel& model, const std::vector<ProbeSample>& samples, const FitOptions& o) {
  o.validate();
  FitResult res;
  std::vector<Eigen::Vector3d> d;
  std::vector<Eigen::Vector3d> f;
  double dmax = 0.0;
  for (const auto& s : samples) {
    if (!s.displacement.allFinite() || !s.force.allFinite()) {
      ++res.dropped;
      continue;
    }
    d.push_back(s.displacement);
    f.push_back(s.force);
    dmax = std::max(dmax, s.displacement.norm());
  }
  if (d.size() < 2 || !(dmax > 0.0))
    throw std::invalid_argument("fit_material: need >= 2 finite probes with a non-zero displacement, got " +
                                std::to_string(d.size()));
  res.samples = static_cast<int>(d.size());
  Eigen::VectorXd fobs(3 * d.size());
  for (size_t k = 0; k < d.size(); ++k) fobs.segment<3>(3 * k) = f[k];

  if (o.fit_poisson && model.has_gravity())
    throw std::invalid_argument("fit_material: fit_poisson with a gravity model is not supported");
  double e = o.youngs_modulus_initial / kScale;
  double nu = o.poisson_ratio;
  // For a fixed nu (no gravity) the problem is linear in E: start from its closed form (one
  // evaluation); with gravity from the same projection at the initial E.
  if (model.has_gravity()) {
    // The Gauss-Newton iteration with the Jacobian R(E)/E, E <- E (R.F)/(R.R), until the step
    // is below 1e-5 E (it contracts ~100x per step: E is then within ~1e-7, its SE ~1e-2).
    // Each response starts from the last one's states (ProbeModel), and Ceres below starts at
    // the fixed point and only confirms it. Ceres from the projection took 12 cold responses
    // on the block's r2 model (its last steps ~1e-5 apart, each a full set of static solves).
    for (int it = 0; it < o.max_iterations; ++it) {
      const Eigen::VectorXd r = model.response(d, e * kScale, nu);
      if (!(r.squaredNorm() > 0.0)) break;
      const double next = std::max(e * r.dot(fobs) / r.squaredNorm(), 1e-6);
      const bool done = std::abs(next - e) <= 1e-5 * e;
      e = next;
      if (done) break;
    }
  } else {
    const Eigen::VectorXd u = kScale * model.unit_response(d, nu);
    if (u.squaredNorm() > 0.0) e = std::max(u.dot(fobs) / u.squaredNorm(), 1e-6);
  }
  ceres::Problem problem;
  auto* cost = new ProbeCost(model, d, fobs, o.fit_poisson, o.poisson_ratio, o.nu_step);
  if (o.fit_poisson) {
    problem.AddResidualBlock(cost, nullptr, &e, &nu);
    problem.SetParameterLowerBound(&nu, 0, o.poisson_min + o.nu_step);
    problem.SetParameterUpperBound(&nu, 0, o.poisson_max - o.nu_step);
  } else {
    problem.AddResidualBlock(cost, nullptr, &e);
  }
  problem.SetParameterLowerBound(&e, 0, 1e-6);
  ceres::Solver::Options so;
  so.max_num_iterations = o.max_iterations;
  so.linear_solver_type = ceres::DENSE_QR;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  res.converged = summary.IsSolutionUsable() && summary.termination_type == ceres::CONVERGENCE;
  res.youngs_modulus = e * kScale;
  res.poisson_ratio = nu;
  const int m = static_cast<int>(fobs.size()), p = o.fit_poisson ? 2 : 1;
  const double ssr = 2.0 * summary.final_cost;
  res.residual_rms = std::sqrt(ssr / m);
  const double s2 = m > p ? ssr / (m - p) : kNaN;

  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.num_threads = 1;
  ceres::Covariance cov(co);
  std::vector<std::pair<const double*, const double*>> blocks = {{&e, &e}};
  if (o.fit_poisson) blocks.emplace_back(&nu, &nu);
  res.youngs_modulus_se = kNaN;
  res.poisson_ratio_se = o.fit_poisson ? kNaN : 0.0;
  if (cov.Compute(blocks, &problem)) {
    double ce = 0.0;
    if (cov.GetCovarianceBlock(&e, &e, &ce)) res.youngs_modulus_se = std::sqrt(ce * s2) * kScale;
    double cn = 0.0;
    if (o.fit_poisson && cov.GetCovarianceBlock(&nu, &nu, &cn)) res.poisson_ratio_se = std::sqrt(cn * s2);
  }
  char line[256];
  std::snprintf(line, sizeof line, "E %.1f +- %.1f Pa, nu %.3f +- %.3f%s, residual %.4f N RMS, %d probes, %d dropped, %s",
                res.youngs_modulus, res.youngs_modulus_se, res.poisson_ratio, res.poisson_ratio_se,
                o.fit_poisson ? "" : " (fixed)", res.residual_rms, res.samples, res.dropped,
                res.converged ? "converged" : "NOT converged");
  res.report = line;
  return res;
}

}  // namespace pliant::material_fit
