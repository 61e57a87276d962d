#pragma once
// Per-finger PI control of an internal target point (seed 000 ch. V, eqs. 5.9-5.12) with a
// passivity observer / controller per finger (passivity.hpp), and the smooth straight-line
// reference the chapter's tasks follow. Pure, no DDS.
//
//   e = p_d - p (5.9),  e_i* = e . n_i (5.10),  f_i = K_P e_i* + K_I int e_i* dt (5.12)
//
// n_i is the unit inner normal at finger i: a finger pushes along n_i, so a positive
// projected error asks it to push. The force is clamped to [0, max_force] (push-only); the
// integral is frozen while the clamp holds and the error pushes further into it
// (conditional-integration anti-windup; the chapter gives none, without it a finger that
// is not needed winds down for the whole task).
//
// Thread-safety: plain values.

#include <Eigen/Core>

#include <string>
#include <vector>

#include "actuation/finger_control/passivity.hpp"

namespace pliant::finger_control {

/// Minimum-jerk straight line from `start` to `goal` (m), from t0 over `duration` (s).
struct LineReference {
  Eigen::Vector2d start = Eigen::Vector2d::Zero();
  Eigen::Vector2d goal = Eigen::Vector2d(0.005, 0.005);
  double t0 = 1.0;
  double duration = 8.0;
  /// Position (m) and velocity (m/s) at time t (s); constant outside [t0, t0 + duration].
  void evaluate(double t, Eigen::Vector2d* p, Eigen::Vector2d* v) const;
  bool IsValid(std::string* why = nullptr) const;
};

/// What the integral of a finger does while its push is clamped (at 0: the error asks it to
/// pull; at max_force).
enum class AntiWindup {
  /// No integration into a holding clamp: the finger answers as soon as the error turns.
  kConditional,
  /// The chapter's law (5.12) as written: the integral always integrates (bounded only by
  /// +-max_force / K_I), so a finger the path turns away from winds down and stays off
  /// instead of pushing against the others (README, "Anti-windup").
  kNone,
};

struct FingerPiOptions {
  double kp = 1000.0;        // N/m, K_Pi (chapter default)
  double ki = 1000.0;        // N/(m*s), K_Ii
  double max_force = 10.0;   // N, push limit per finger (> 0)
  AntiWindup anti_windup = AntiWindup::kNone;  // the chapter's law; README "Anti-windup"
  bool passivity_controller = true;
  /// J, the plant-side PC keeps each observer's energy at or above this (passivity.hpp,
  /// set_energy_reserve; README "Energy reserve"); 0 = the chapter's form, which keeps
  /// E >= 0 by itself.
  double energy_reserve = 0.0;
  bool IsValid(std::string* why = nullptr) const;
};

struct FingerPiOutput {
  std::vector<double> forces;          // N, commanded f^P_i in [0, max_force]
  std::vector<double> pi_forces;       // N, f_i before the PC
  std::vector<double> projected_error; // m, e_i*
  std::vector<double> desired_velocity;// m/s, v_di
  std::vector<PassivityStep> passivity;
};

class FingerPiController {
 public:
  /// Throws std::invalid_argument for invalid options or fingers < 1.
  FingerPiController(int fingers, FingerPiOptions options);
  int fingers() const { return static_cast<int>(observers_.size()); }
  const FingerPiOptions& options() const { return options_; }
  void set_passivity_controller(bool on) { options_.passivity_controller = on; }

  /// One control step. p (measured target), p_d, p_d' (m, m/s); normals: unit inner normals
  /// n_i; v: contact velocities along n_i (m/s); dt > 0 (s). Throws std::invalid_argument on
  /// size mismatch or non-finite input.
  const FingerPiOutput& step(const Eigen::Vector2d& p, const Eigen::Vector2d& p_d, const Eigen::Vector2d& p_d_dot,
                             const std::vector<Eigen::Vector2d>& normals, const std::vector<double>& v, double dt);
  /// Zero integrals and observers (e.g. after the fingers moved to new contacts).
  void reset();

  const std::vector<PassivityObserver>& observers() const { return observers_; }
  const std::vector<double>& integrals() const { return integral_; }

 private:
  FingerPiOptions options_;
  std::vector<double> integral_;  // m*s
  std::vector<PassivityObserver> observers_;
  FingerPiOutput out_;
};

}  // namespace pliant::finger_control
