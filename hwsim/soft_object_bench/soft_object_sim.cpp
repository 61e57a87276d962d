#include "hwsim/soft_object_bench/soft_object_sim.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace pliant::hwsim {

namespace {
bool fail(std::string* why, const std::string& m) {
  if (why) *why = m;
  return false;
}
}  // namespace

bool SoftObjectSimOptions::IsValid(std::string* why) const {
  std::string w;
  if (!object.IsValid(&w)) return fail(why, "object: " + w);
  if (!target.allFinite()) return fail(why, "target must be finite");
  if (finger_angles.empty()) return fail(why, "finger_angles must not be empty");
  for (double a : finger_angles)
    if (!std::isfinite(a)) return fail(why, "finger_angles must be finite");
  if (!(max_force > 0)) return fail(why, "max_force must be > 0");
  if (!(noise_sd >= 0)) return fail(why, "noise_sd must be >= 0");
  return true;
}

SoftObjectSim::SoftObjectSim(const SoftObjectSimOptions& options)
    : options_(options),
      net_(mass_spring::make_object(options.object)),
      boundary_(mass_spring::make_boundary(options.object)),
      rng_(options.noise_seed) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("SoftObjectSimOptions: " + why);
  target_ = net_.mesh().locate(options_.target);
  set_finger_angles(options_.finger_angles);
  counters_.repositions = 0;
}

void SoftObjectSim::set_finger_angles(const std::vector<double>& angles) {
  if (angles.empty()) throw std::invalid_argument("SoftObjectSim: no finger angles");
  for (double a : angles)
    if (!std::isfinite(a)) throw std::invalid_argument("SoftObjectSim: non-finite finger angle");
  if (angles == angles_) return;
  angles_ = angles;
  contacts_.clear();
  normals_.clear();
  for (double a : angles_) {
    contacts_.push_back(net_.mesh().boundary_point(a));
    normals_.push_back(boundary_.inner_normal(a));
  }
  forces_.assign(angles_.size(), 0.0);
  ++counters_.repositions;
}

void SoftObjectSim::command(const std::vector<double>& forces) {
  if (forces.size() != angles_.size())
    throw std::invalid_argument("SoftObjectSim::command: " + std::to_string(forces.size()) + " forces for " +
                                std::to_string(angles_.size()) + " fingers");
  saturated_ = false;
  for (std::size_t i = 0; i < forces.size(); ++i) {
    double f = forces[i];
    if (!std::isfinite(f)) {
      ++counters_.non_finite_commands;
      f = 0.0;
    } else if (f < 0.0) {
      ++counters_.negative_commands;
      f = 0.0;
    } else if (f > options_.max_force) {
      ++counters_.saturated_commands;
      saturated_ = true;
      f = options_.max_force;
    }
    forces_[i] = f;
  }
}

void SoftObjectSim::step(double h) {
  net_.clear_external_forces();
  for (std::size_t i = 0; i < forces_.size(); ++i) net_.add_force(contacts_[i], forces_[i] * normals_[i]);
  const auto rep = net_.step(h);
  if (!rep.converged) ++counters_.newton_failures;
}

std::vector<double> SoftObjectSim::finger_velocities() const {
  std::vector<double> v(angles_.size());
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = net_.velocity(contacts_[i]).dot(normals_[i]);
  return v;
}

std::vector<Eigen::Vector2d> SoftObjectSim::finger_positions() const {
  std::vector<Eigen::Vector2d> p(angles_.size());
  for (std::size_t i = 0; i < p.size(); ++i) p[i] = net_.position(contacts_[i]);
  return p;
}

Eigen::Vector2d SoftObjectSim::target_observation() {
  return target_truth() + options_.noise_sd * Eigen::Vector2d(noise_(rng_), noise_(rng_));
}

double cross_track_distance(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a, ap = p - a;
  const double len = ab.norm();
  return len > 0.0 ? std::abs(ab.x() * ap.y() - ab.y() * ap.x()) / len : ap.norm();
}

}  // namespace pliant::hwsim
