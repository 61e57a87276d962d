#pragma once
// Soft-object bench physics (seed 000 ch. V): a table-supported mass-spring-damper object
// (models/mass_spring), n push-only fingers on its boundary and an internal target point
// seen by a noisy imaging sensor. Pure (no DDS); the bench component binds it to ports.
//
// Fingers: finger i touches the boundary at polar angle theta_i (the material point of the
// boundary polygon there) and pushes along the fixed unit inner normal n_i of the smooth
// boundary at theta_i with f_i in [0, max_force] (no pulling, no shear). A finger that is
// not pushing stays in contact at zero force (an ideal force-controlled finger). Changing a
// finger's angle places it there at once (repositioning is not simulated: contacts are set
// before a task starts). Readback per finger: applied force, contact-point velocity along
// n_i, contact position (exact encoders).
// Target: the material point at the requested reference position; truth exact, observation
// = truth + N(0, noise_sd^2) per coordinate (imaging).
//
// Thread-safety: a plain value; one thread.

#include <Eigen/Core>

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "models/mass_spring/object.hpp"

namespace pliant::hwsim {

struct SoftObjectSimOptions {
  mass_spring::ObjectOptions object;             // bench truth: finer mesh, scattered parameters
  Eigen::Vector2d target = Eigen::Vector2d::Zero();  // m, reference position of the target point
  std::vector<double> finger_angles = {0.0, 2.0943951023931953, 4.1887902047863905};  // rad
  double max_force = 10.0;                       // N per finger
  double noise_sd = 2e-5;                        // m, observation noise per coordinate (imaging)
  std::uint64_t noise_seed = 2;
  bool IsValid(std::string* why = nullptr) const;
};

struct SoftObjectCounters {
  std::uint64_t non_finite_commands = 0;   // forces treated as 0
  std::uint64_t negative_commands = 0;     // pulling requested: clamped to 0
  std::uint64_t saturated_commands = 0;    // above max_force: clamped
  std::uint64_t newton_failures = 0;       // steps whose Newton solve did not converge
  std::uint64_t repositions = 0;           // finger angle changes
};

class SoftObjectSim {
 public:
  /// Throws std::invalid_argument for invalid options.
  explicit SoftObjectSim(const SoftObjectSimOptions& options);

  /// Places the fingers (rad; the count may change). Throws std::invalid_argument for a
  /// non-finite angle or an empty set.
  void set_finger_angles(const std::vector<double>& angles);
  /// Force commands (N), one per finger; clamped to [0, max_force] (counted). Throws
  /// std::invalid_argument on a size mismatch.
  void command(const std::vector<double>& forces);
  /// Advances the physics by h (s).
  void step(double h);

  double time() const { return net_.time(); }
  int fingers() const { return static_cast<int>(angles_.size()); }
  const std::vector<double>& finger_angles() const { return angles_; }
  const std::vector<double>& applied_forces() const { return forces_; }
  const std::vector<Eigen::Vector2d>& finger_normals() const { return normals_; }
  std::vector<double> finger_velocities() const;  // m/s along n_i
  std::vector<Eigen::Vector2d> finger_positions() const;
  bool saturated() const { return saturated_; }

  Eigen::Vector2d target_truth() const { return net_.position(target_); }
  /// Truth + noise (draws from the bench's noise stream).
  Eigen::Vector2d target_observation();

  const mass_spring::Network& network() const { return net_; }
  const SoftObjectCounters& counters() const { return counters_; }

 private:
  SoftObjectSimOptions options_;
  mass_spring::Network net_;
  mass_spring::Boundary boundary_;
  mass_spring::MaterialPoint target_;
  std::vector<double> angles_, forces_;
  std::vector<mass_spring::MaterialPoint> contacts_;
  std::vector<Eigen::Vector2d> normals_;
  bool saturated_ = false;
  SoftObjectCounters counters_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> noise_{0.0, 1.0};
};

/// Cross-track error of the task scoring: the distance (m) from p to the straight line through
/// the path's start a and end b (to a when they coincide). Along-path lag and overshoot do not
/// count; it is the sideways error a path plot shows (soft_object_metrics, internal_point_eval,
/// the closed-loop tests).
double cross_track_distance(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b);

}  // namespace pliant::hwsim
