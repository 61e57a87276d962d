#pragma once
// Cuts a probing run into probes for fit_material: the kinematic grasp position (object
// frame) and the contact force stream come in; a probe is taken when the grasp has stood
// still (every sample within `still_radius` of the window's first) for `settle` s and then
// for `window` s more: its displacement is the mean position minus the rest position, its
// force the mean force minus the rest force (the first still window is the rest: tare). The
// grasp must move by at least `min_move` between probes. Non-finite samples are counted and
// skipped. Pure (no DDS); times in s on the deployment clock.
#include <Eigen/Core>

#include <cmath>
#include <optional>
#include <vector>

#include "estimation/material_fit/material_fit.hpp"

namespace pliant::material_fit {

struct CollectorOptions {
  double still_radius = 2e-4;  // m
  double settle = 1.0;         // s, still before averaging (the foam creeps and rings)
  double window = 0.5;         // s, averaging window
  double min_move = 1e-3;      // m, between two probes
};

class ProbeCollector {
 public:
  explicit ProbeCollector(CollectorOptions o = {}) : o_(o) {}

  /// One synchronised sample (the latest grasp position with each force sample). Returns
  /// true when it completed a probe (or the rest).
  bool add(double t, const Eigen::Vector3d& grasp, const Eigen::Vector3d& force) {
    if (!grasp.allFinite() || !force.allFinite() || !std::isfinite(t)) {
      ++dropped_;
      return false;
    }
    if (!anchor_ || (grasp - *anchor_).norm() > o_.still_radius) {
      anchor_ = grasp;
      t_still_ = t;
      reset_sums();
      done_here_ = false;
      return false;
    }
    if (done_here_ || t - t_still_ < o_.settle) return false;
    sum_p_ += grasp;
    sum_f_ += force;
    ++n_;
    if (t - t_still_ < o_.settle + o_.window) return false;
    const Eigen::Vector3d p = sum_p_ / n_, f = sum_f_ / n_;
    done_here_ = true;
    if (!rest_p_) {
      rest_p_ = p;
      rest_f_ = f;
      last_p_ = p;
      return true;
    }
    if ((p - last_p_).norm() < o_.min_move) return false;
    last_p_ = p;
    probes_.push_back({p - *rest_p_, f - rest_f_});
    return true;
  }

  bool has_rest() const { return rest_p_.has_value(); }
  const std::vector<ProbeSample>& probes() const { return probes_; }
  int dropped() const { return dropped_; }

 private:
  void reset_sums() {
    sum_p_.setZero();
    sum_f_.setZero();
    n_ = 0;
  }
  CollectorOptions o_;
  std::optional<Eigen::Vector3d> anchor_, rest_p_;
  Eigen::Vector3d rest_f_ = Eigen::Vector3d::Zero(), last_p_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d sum_p_ = Eigen::Vector3d::Zero(), sum_f_ = Eigen::Vector3d::Zero();
  int n_ = 0, dropped_ = 0;
  double t_still_ = 0.0;
  bool done_here_ = false;
  std::vector<ProbeSample> probes_;
};

}  // namespace pliant::material_fit
