#include "estimation/fem_deformation/rigid_grasp.hpp"

#include <Eigen/Dense>

#include <cmath>
#include <stdexcept>
#include <string>

namespace pliant::fem {
namespace {

// The moment about c of a wrench w = [F; T about the origin]: T - c x F.
Eigen::Vector3d moment_about(const Eigen::Vector3d& c, const Eigen::Matrix<double, 6, 1>& w) {
  return w.tail<3>() - c.cross(Eigen::Vector3d(w.head<3>()));
}

// The mean of the listed nodes in stacked positions q (3 per node).
Eigen::Vector3d node_centroid(const Eigen::VectorXd& q, const std::vector<int>& nodes) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (int i : nodes) c += q.segment<3>(3 * i);
  return c / static_cast<double>(nodes.size());
}

}  // namespace

void RigidGraspOptions::validate() const {
  fem.validate();
  if (!(gain > 0.0 && gain <= 1.0)) throw std::invalid_argument("RigidGraspOptions: gain must be in (0, 1]");
  if (!(max_step > 0.0 && std::isfinite(max_step))) throw std::invalid_argument("RigidGraspOptions: max_step must be > 0 m");
  if (!(probe > 0.0 && std::isfinite(probe))) throw std::invalid_argument("RigidGraspOptions: probe must be > 0 m");
  if (relax_iterations < 1) throw std::invalid_argument("RigidGraspOptions: relax_iterations must be >= 1");
  if (!(tangent_refresh >= 0.0 && std::isfinite(tangent_refresh)))
    throw std::invalid_argument("RigidGraspOptions: tangent_refresh must be >= 0 m");
  if (!(tangent_probe > 0.0 && std::isfinite(tangent_probe)))
    throw std::invalid_argument("RigidGraspOptions: tangent_probe must be > 0 m");
  if (tangent_relax_iterations < 1) throw std::invalid_argument("RigidGraspOptions: tangent_relax_iterations must be >= 1");
  if (!(regularisation >= 0.0 && std::isfinite(regularisation)))
    throw std::invalid_argument("RigidGraspOptions: regularisation must be >= 0");
  if (!(torque_weight >= 0.0 && std::isfinite(torque_weight)))
    throw std::invalid_argument("RigidGraspOptions: torque_weight must be >= 0 1/m^2");
  if (!(max_displacement > 0.0)) throw std::invalid_argument("RigidGraspOptions: max_displacement must be > 0 m");
  if (!(max_residual > 0.0)) throw std::invalid_argument("RigidGraspOptions: max_residual must be > 0 N");
  if (!(residual_fraction >= 0.0 && std::isfinite(residual_fraction)))
    throw std::invalid_argument("RigidGraspOptions: residual_fraction must be >= 0");
  if (residual_samples < 1) throw std::invalid_argument("RigidGraspOptions: residual_samples must be >= 1");
}

RigidGraspModel::RigidGraspModel(const BoxObject& object, const Material& material, const RigidGraspOptions& options)
    : object_(object), options_(options) {
  options_.validate();
  pad_ = grasp_pad(object_);
  if (pad_.size() < 3) throw std::invalid_argument("RigidGraspModel: the grasp pad has fewer than 3 nodes");
  std::vector<int> constrained = object_.fixed_nodes;
  constrained.insert(constrained.end(), pad_.begin(), pad_.end());
  fem_ = std::make_unique<CorotationalFem>(object_.mesh, material, constrained, options_.fem);
  solve_rest();
}

RigidGraspModel::~RigidGraspModel() = default;

void RigidGraspModel::place_pad(const Eigen::Vector3d& u) {
  for (int i : pad_) fem_->set_constrained_position(i, object_.mesh.nodes[i] + u);
}

Eigen::Vector3d RigidGraspModel::reaction() {
  const Eigen::VectorXd f = fem_->internal_forces(fem_->positions());
  const Eigen::VectorXd& g = fem_->gravity_forces();
  Eigen::Vector3d r = Eigen::Vector3d::Zero();
  for (int i : pad_) r += f.segment<3>(3 * i) - g.segment<3>(3 * i);
  return r;
}

Eigen::Matrix<double, 6, 1> RigidGraspModel::reaction_wrench() {
  const Eigen::VectorXd f = fem_->internal_forces(fem_->positions());
  const Eigen::VectorXd& g = fem_->gravity_forces();
  Eigen::Matrix<double, 6, 1> w = Eigen::Matrix<double, 6, 1>::Zero();
  for (int i : pad_) {
    const Eigen::Vector3d fi = f.segment<3>(3 * i) - g.segment<3>(3 * i);
    w.head<3>() += fi;
    w.tail<3>() += fem_->position(i).cross(fi);
  }
  return w;
}

void RigidGraspModel::solve_rest() {
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(fem_->dof_count());
  const auto static_at = [&](const Eigen::Vector3d& u) {
    fem_->reset();
    place_pad(u);
    const StaticStats s = fem_->solve_static(zero, 100, 1e-10);
    if (!s.converged)
      throw std::runtime_error("RigidGraspModel: static solve at pad offset (" + std::to_string(u.x()) + ", " +
                               std::to_string(u.y()) + ", " + std::to_string(u.z()) + ") m did not converge");
    return reaction_wrench();
  };
  const double h = options_.probe;
  for (int a = 0; a < 3; ++a) {
    const Eigen::Vector3d e = Eigen::Vector3d::Unit(a) * h;
    K6_.col(a) = (static_at(e) - static_at(-e)) / (2.0 * h);
  }
  K0_ = 0.5 * (K6_.topRows<3>() + K6_.topRows<3>().transpose()).eval();
  Eigen::LDLT<Eigen::Matrix3d> ldlt(K0_);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive() || !(K0_.determinant() > 0.0))
    throw std::runtime_error("RigidGraspModel: pad stiffness at rest is not positive definite");
  K0_inv_ = K0_.inverse();
  const Eigen::Vector3d c0 = node_centroid(fem_->rest_positions(), pad_);
  span_midpoint_ = 0.5 * (node_centroid(fem_->rest_positions(), object_.fixed_nodes) + c0);
  for (int a = 0; a < 3; ++a) J0_.col(a) = moment_about(c0, K6_.col(a));
  rest_wrench_ = static_at(Eigen::Vector3d::Zero());
  rest_force_ = rest_wrench_.head<3>();
  q_rest_ = fem_->positions();
  reset();
}

void RigidGraspModel::set_material(const Material& material) {
  fem_->set_material(material);
  solve_rest();
}

void RigidGraspModel::reset() {
  fem_->set_state(q_rest_, Eigen::VectorXd::Zero(fem_->dof_count()));
  u_.setZero();
  model_force_.setZero();
  K_ = K0_;
  J_ = J0_;
  torque_residual_.setZero();
  u_tangent_.setZero();
  residual_streak_ = 0;
  q_good_ = q_rest_;
  u_good_.setZero();
}

Eigen::Vector3d RigidGraspModel::pad_centroid() const { return node_centroid(fem_->positions(), pad_); }

Eigen::Matrix3d RigidGraspModel::lm_damping() const {
  return options_.regularisation * K0_.diagonal().cwiseAbs2().asDiagonal().toDenseMatrix();
}

void RigidGraspModel::refresh_tangent() {
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(fem_->dof_count());
  fem_->relax_static(zero, options_.tangent_relax_iterations);
  const Eigen::Matrix<double, 6, 1> r0 = reaction_wrench();
  const Eigen::Vector3d c = pad_centroid();
  const Eigen::VectorXd base = fem_->positions();
  const double h = options_.tangent_probe;
  Eigen::Matrix3d K, J;
  for (int a = 0; a < 3; ++a) {
    fem_->set_state(base, zero);
    place_pad(u_ + h * Eigen::Vector3d::Unit(a));
    fem_->relax_static(zero, options_.tangent_relax_iterations);
    const Eigen::Matrix<double, 6, 1> d = (reaction_wrench() - r0) / h;
    K.col(a) = d.head<3>();
    // The same pad moves give the moment about the (fixed) current pad centroid.
    J.col(a) = moment_about(c, d);
  }
  fem_->set_state(base, zero);
  place_pad(u_);
  if (K.allFinite() && J.allFinite()) {
    K_ = K;
    J_ = J;
  }
  u_tangent_ = u_;
  ++refreshes_;
}

GraspStepHealth RigidGraspModel::check(double residual, double force_norm) {
  GraspStepHealth h;
  h.residual = residual;
  h.displacement = u_.norm();
  residual_streak_ = residual > std::max(options_.max_residual, options_.residual_fraction * force_norm) ? residual_streak_ + 1 : 0;
  if (!fem_->positions().allFinite() || !u_.allFinite()) {
    h.reason = "non-finite mesh";
  } else if ((h.inverted = fem_->inverted_elements(fem_->positions())) > 0) {
    h.reason = std::to_string(h.inverted) + " inverted elements";
  } else if (h.displacement > options_.max_displacement) {
    h.reason = "pad displacement " + std::to_string(1e3 * h.displacement) + " mm above max_displacement";
  } else if (residual_streak_ >= options_.residual_samples) {
    h.reason = "force residual " + std::to_string(residual) + " N for " + std::to_string(residual_streak_) +
               " samples: the model cannot carry the measured force";
  }
  if (h.reason.empty()) {
    q_good_ = fem_->positions();
    u_good_ = u_;
    return h;
  }
  h.physical = false;
  fem_->set_state(q_good_, Eigen::VectorXd::Zero(fem_->dof_count()));
  u_ = u_good_;
  place_pad(u_);
  if ((u_ - u_tangent_).norm() > 0.0 && options_.tangent_refresh > 0.0) refresh_tangent();
  return h;
}

GraspStepHealth RigidGraspModel::advance(Eigen::Vector3d du, double residual, double force_norm) {
  const double n = du.norm();
  if (n > options_.max_step) du *= options_.max_step / n;
  u_ += du;
  place_pad(u_);
  try {
    fem_->relax_static(Eigen::VectorXd::Zero(fem_->dof_count()), options_.relax_iterations);
  } catch (const std::runtime_error& e) {
    GraspStepHealth h;
    h.physical = false;
    h.residual = residual;
    h.displacement = u_.norm();
    h.reason = e.what();
    fem_->set_state(q_good_, Eigen::VectorXd::Zero(fem_->dof_count()));
    u_ = u_good_;
    place_pad(u_);
    return h;
  }
  return check(residual, force_norm);
}

GraspStepHealth RigidGraspModel::step(const Eigen::Vector3d& force_change) {
  if (!force_change.allFinite()) throw std::invalid_argument("RigidGraspModel::step: non-finite force");
  model_force_ = reaction() - rest_force_;
  const Eigen::Vector3d r = force_change - model_force_;
  Eigen::Vector3d du;
  if (options_.tangent_refresh > 0.0) {
    if ((u_ - u_tangent_).norm() >= options_.tangent_refresh) {
      refresh_tangent();
      model_force_ = reaction() - rest_force_;
    }
    const Eigen::Matrix3d H = K_.transpose() * K_ + lm_damping();
    du = options_.gain * H.ldlt().solve(K_.transpose() * (force_change - model_force_));
  } else {
    du = options_.gain * (K0_inv_ * r);
  }
  return advance(du, r.norm(), force_change.norm());
}

GraspStepHealth RigidGraspModel::step(const Eigen::Vector3d& force_change, const Eigen::Vector3d& torque_change,
                                      const Eigen::Vector3d& measured_force_change) {
  if (!force_change.allFinite() || !torque_change.allFinite() || !measured_force_change.allFinite())
    throw std::invalid_argument("RigidGraspModel::step: non-finite force or torque");
  if (options_.torque_weight == 0.0) return step(force_change);
  if (options_.tangent_refresh > 0.0 && (u_ - u_tangent_).norm() >= options_.tangent_refresh) refresh_tangent();
  const Eigen::Matrix<double, 6, 1> w = reaction_wrench() - rest_wrench_;
  model_force_ = w.head<3>();
  const Eigen::Vector3d r = force_change - model_force_;
  // About the current pad centroid: the tare's terms cancel between measurement and model, and
  // a force residual (noise, the correction C) does not reach the moment through the lever.
  Eigen::Matrix<double, 6, 1> residual;
  residual << measured_force_change - model_force_, torque_change - w.tail<3>();
  torque_residual_ = moment_about(pad_centroid(), residual);
  const Eigen::Matrix3d& K = options_.tangent_refresh > 0.0 ? K_ : K0_;
  const Eigen::Matrix3d& J = options_.tangent_refresh > 0.0 ? J_ : J0_;
  const double tw = options_.torque_weight;
  const Eigen::Matrix3d H = K.transpose() * K + tw * J.transpose() * J + lm_damping();
  const Eigen::Vector3d du = options_.gain * H.ldlt().solve(K.transpose() * r + tw * J.transpose() * torque_residual_);
  return advance(du, r.norm(), force_change.norm());
}

GraspStepHealth RigidGraspModel::step(const Eigen::Matrix<double, 6, 1>& wrench_change,
                                      const Eigen::Matrix<double, 6, 6>& weight) {
  if (!wrench_change.allFinite()) throw std::invalid_argument("RigidGraspModel::step: non-finite wrench");
  if (!weight.allFinite()) throw std::invalid_argument("RigidGraspModel::step: non-finite weight");
  const Eigen::Matrix3d H = K6_.transpose() * weight * K6_;
  Eigen::LDLT<Eigen::Matrix3d> ldlt(H);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive() || !(H.determinant() > 1e-12 * std::pow(H.trace(), 3)))
    throw std::invalid_argument("RigidGraspModel::step: the weight leaves the pad translation undetermined");
  const Eigen::Matrix<double, 6, 1> w = reaction_wrench() - rest_wrench_;
  model_force_ = w.head<3>();
  const Eigen::Vector3d du = options_.gain * ldlt.solve(K6_.transpose() * weight * (wrench_change - w));
  return advance(du, (wrench_change - w).head<3>().norm(), wrench_change.head<3>().norm());
}

}  // namespace pliant::fem
