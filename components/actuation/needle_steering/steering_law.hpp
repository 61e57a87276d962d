#pragma once
// Input-output linearising steering law for a bevel-tip needle (seed 000, eqs. 6.19-6.30)
// and its robust variant (eqs. 6.33-6.46), in arc-length form: dq/dl = g1(q) + g2 u with
// u = u2/u1 (rad of shaft rotation per m of insertion). Pure Eigen, no DDS.
//
// Output h = 1/2 |e|^2, e = p - p_d (m^2). Along the model of models/needle:
//   h'   = e.R e3                      (m)
//   h''  = 1 - kappa e.R e2            (dimensionless)
//   h''' = rho u + psi,  rho = kappa e.R e1 (dimensionless),  psi = -kappa^2 h' (1/m)
// (derived from V1 = [e3, kappa e1]; checked by finite differences in the tests).
// With xi = (h, h', h'') and v = -k1 xi1 - k2 xi2 - k3 xi3, u = (v - psi)/rho makes
// xi''' = v, an integrator chain with characteristic polynomial s^3 + k3 s^2 + k2 s + k1
// in arc length (s in 1/m). See README.md for signs, gains and the stop rule.
//
// Thread-safety: a SteeringLaw is a plain value; use one per thread.

#include "models/needle/needle_model.hpp"

#include <Eigen/Core>

#include <string>

namespace pliant::needle {

struct SteeringOptions {
  // Gains of v = -k1 h - k2 h' - k3 h'' in arc length (units 1/m^3, 1/m^2, 1/m). IsValid()
  // requires
  //   Hurwitz:      k1, k3 > 0 and k2 k3 > k1 (s^3 + k3 s^2 + k2 s + k1 stable), and
  //   no repulsion: k2^2 < 2 k1 k3, so that v < 0 all along a straight approach
  //                 (h = s^2/2, h' = -s, h'' = 1): otherwise the law turns the bevel away
  //                 from a target it is aimed at (all-real pole sets always violate it).
  // Defaults: set_poles(80, 40, 0.5), i.e. poles -80 and -20 +- 34.6j /m (1.25-5 cm decay
  // lengths against 12-20 cm targets). The paper's k1 = k2 = k3 = 0.1 is in cm units
  // (SI: 1e5, 1e3, 10) and is not Hurwitz; IsValid() rejects it. See README.md.
  double k1 = 1.28e5;
  double k2 = 4.8e3;
  double k3 = 120.0;

  // Commanded insertion speed u1 (m/s) and the actuator limits (m/s, rad/s) every command
  // is saturated to. u2 = u * u1 is clamped to +-max_rotation_speed, so the law's rotation
  // per unit arc |u| is limited to max_rotation_speed / insertion_speed. The loop is sampled:
  // keep max_rotation_speed * control period well below pi rad, or the bevel orientation
  // aliases between steps (README.md, section 6).
  double insertion_speed = 1.0e-3;
  double max_insertion_speed = 5.0e-3;
  double max_rotation_speed = 2.0;

  // Guard for the decoupling term: |rho| is raised to rho_min (keeping its sign, + for 0)
  // before dividing. rho = kappa e.R e1 vanishes whenever the target lies in the bevel's
  // bending plane, including at the target itself.
  double rho_min = 1.0e-4;

  // Robust outer loop (eqs. 6.33-6.46): v = v0 + dv with the continuous saturation
  // dv = -mu^2 B'P e / (mu |B'P e| + lambda). The true curvature is assumed to lie in
  // kappa_hat * [1 - kappa_uncertainty, 1 + kappa_uncertainty]; must be < 1 (delta2 < 1).
  bool robust = false;
  double kappa_uncertainty = 0.15;
  double robust_lambda = 1.0;  // > 0, smoothing width of dv (units of mu |B'P e|)
  // Q of (A-BK)'P + P(A-BK) = -Q. Matched (default): the Q for which B'P = K, so that
  // dv acts along v0 (see README: with Q = I, B'P e has the opposite sign of K e along
  // most of a straight approach and dv steers away from the target). Needs K(sI-A+BK)^-1 B
  // strictly positive real (checked by IsValid when robust). Otherwise
  // Q = diag(lyapunov_q_diag).
  bool lyapunov_q_matched = true;
  Eigen::Vector3d lyapunov_q_diag = Eigen::Vector3d::Ones();

  // Stop rule. Each step evaluates two conditions on the estimated state:
  //   closest approach: the predicted arc to the closest point, -h'/h'' (h'' > 0), is at
  //     most stop_lead, or h' >= 0 (the estimated error is no longer decreasing);
  //   error rising: |e| > (smallest |e| since reset) + stop_hysteresis.
  // Insertion stops when either holds for stop_window consecutive steps (noise rejection:
  // each extra step overshoots by one step of insertion). Both are armed only once the tip
  // is stop_arming_depth deep along the entry heading: the first estimates after the entry
  // are the filter's initial transient (mm-level jumps), and an "error rising" against the
  // smallest of those would stop an insertion at the entry (tools/needle_mc: 2 of 180
  // insertions stopped at 0.1-0.2 mm). The depth limit below is always armed.
  double stop_lead = 0.0;           // m, >= 0
  double stop_hysteresis = 0.5e-3;  // m, >= 0
  int stop_window = 1;              // >= 1
  double stop_arming_depth = 5e-3;  // m, >= 0; 0 = armed from the entry
  // Hard limits: stop when the tip's depth along the heading at the first step after
  // reset() passes the target's depth by depth_margin, or when the inserted length
  // (if supplied to step()) exceeds max_arc_length.
  double depth_margin = 2.0e-3;  // m, >= 0
  double max_arc_length = 0.30;  // m, > 0

  /// Ceres-style validation; on failure writes a message naming the field to *why.
  bool IsValid(std::string* why) const;

  /// Gains placing the closed-loop arc-length poles at -c and at the roots of
  /// s^2 + 2 zeta omega0 s + omega0^2 (c, omega0 in 1/m, > 0; zeta > 0, >= 1 for real roots).
  /// The defaults are set_poles(80, 40, 0.5).
  void set_poles(double c, double omega0, double zeta);
};

/// The output derivatives along the model at q for target p_d (see the file comment).
struct OutputDerivatives {
  double h = 0.0;    ///< 1/2 |e|^2 (m^2)
  double h1 = 0.0;   ///< h'  (m)
  double h2 = 0.0;   ///< h'' (1)
  double rho = 0.0;  ///< decoupling term (1)
  double psi = 0.0;  ///< drift of h''' (1/m)
};
OutputDerivatives output_derivatives(const State& q, const Eigen::Vector3d& target,
                                     double kappa);

enum class SteeringStatus {
  kIdle,       ///< no target (before reset())
  kInserting,  ///< commanding insertion
  kHolding,    ///< last input rejected: zero command, resumes on the next valid input
  kStopped,    ///< insertion finished; latched until reset()
};

enum class SteeringReason {
  kNone,
  kNoTarget,         ///< step() before reset()
  kInvalidInput,     ///< non-finite state, kappa <= 0 or |beta| too close to pi/2
  kClosestApproach,  ///< stop: predicted closest approach reached
  kErrorRising,      ///< stop: estimated error exceeded its minimum by the hysteresis
  kDepthPassed,      ///< stop: tip deeper than the target by depth_margin
  kArcLengthLimit,   ///< stop: inserted length above max_arc_length
};
constexpr int kNumSteeringReasons = 7;
const char* to_string(SteeringReason r);
const char* to_string(SteeringStatus s);

struct Command {
  double u1 = 0.0;  ///< insertion speed (m/s), in [0, max_insertion_speed]
  double u2 = 0.0;  ///< shaft rotation speed (rad/s), |u2| <= max_rotation_speed
  bool stop = false;
  SteeringReason reason = SteeringReason::kNone;
  // Diagnostics of this step.
  double error = 0.0;     ///< estimated tip error |e| (m)
  double rho = 0.0;       ///< decoupling term before the guard
  double v = 0.0;         ///< outer-loop input v (1/m), including dv when robust
  double dv = 0.0;        ///< robust term (1/m)
  bool saturated = false; ///< u2 was clamped
};

class SteeringLaw {
 public:
  /// Throws std::invalid_argument with IsValid()'s message for invalid options.
  explicit SteeringLaw(const SteeringOptions& options);

  /// Arms the law for a new target (world frame, m) and clears the stop state.
  void reset(const Eigen::Vector3d& target);

  /// One control step from the estimated state q (world frame) with the controller's
  /// curvature kappa (1/m, > 0). inserted_length (m) is the insertion unit's position since
  /// entry, used for the max_arc_length limit; pass NaN if unknown. No heap allocation.
  Command step(const State& q_estimate, double kappa, double inserted_length);
  Command step(const State& q_estimate, double kappa);

  SteeringStatus status() const { return status_; }
  const SteeringOptions& options() const { return options_; }
  const Eigen::Vector3d& target() const { return target_; }
  /// Solution of the Lyapunov equation (A-BK)'P + P(A-BK) = -Q used by the robust term.
  const Eigen::Matrix3d& lyapunov_P() const { return P_; }
  /// Smallest estimated error since reset() (m); +inf before the first valid step.
  double min_error() const { return min_error_; }

 private:
  Command stopped(SteeringReason reason, double error);

  SteeringOptions options_;
  Eigen::Matrix3d P_;
  Eigen::Vector3d target_ = Eigen::Vector3d::Zero();
  SteeringStatus status_ = SteeringStatus::kIdle;
  SteeringReason stop_reason_ = SteeringReason::kNone;
  bool have_entry_ = false;
  Eigen::Vector3d entry_position_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d entry_heading_ = Eigen::Vector3d::UnitZ();
  double target_depth_ = 0.0;
  double min_error_ = 0.0;
  int stop_count_ = 0;
};

/// P solving (A-BK)'P + P(A-BK) = -Q for the integrator chain A (3x3 shift), B = e3,
/// K = [k1 k2 k3]. Precondition: A-BK Hurwitz, Q symmetric positive definite.
Eigen::Matrix3d solve_chain_lyapunov(double k1, double k2, double k3, const Eigen::Matrix3d& Q);

/// A positive definite Q for which the Lyapunov solution satisfies P B = K' (KYP lemma).
/// Returns false (Q untouched) when none of the family exists, i.e. when the loop transfer
/// K (sI - A + BK)^-1 B is not strictly positive real.
bool matched_lyapunov_q(double k1, double k2, double k3, Eigen::Matrix3d* Q);

}  // namespace pliant::needle
