#pragma once
// Bevel-tip needle kinematics: the unicycle model of Webster et al. in the Euler-angle
// form of Kallem & Cowan (seed 000, eqs. 6.1-6.7). Shared by the needle bench (truth),
// the EKF (process model) and the steering law; pure Eigen, no DDS, no heap allocation
// except in CurvatureProfile construction.
//
// Frames and conventions
//   World frame: fixed, usually the entry frame (entry point at the origin, insertion
//   along +z). Tip frame: origin at the tip, z = needle heading, x/y fixed to the bevel.
//   State q = [x, y, z, alpha, beta, gamma]: tip position (m) in the world frame and
//   Euler angles (rad) with R = Rx(alpha) Ry(beta) Rz(gamma) mapping tip -> world (eq. 6.4).
//   Valid for |beta| < pi/2 (eq. 6.9: the Euler form is singular at beta = +-pi/2).
//
//   Body twist per unit arc length (eq. 6.1-6.2, g_dot = g V^):
//     V1 = [v = (0, 0, 1), omega = (kappa, 0, 0)],   V2 = [v = 0, omega = (0, 0, 1)].
//   Hence the heading t = R e3 turns with dt/dl = -kappa * R e2: the needle bends towards
//   the tip's -y axis ("bend_direction"). This is the convention of g1 in eq. 6.7, which is
//   derived from V1 (it is not an independent choice), and the one propagate() integrates.
//
// Units: positions and arc length in m, angles in rad, curvature in 1/m.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <vector>

namespace pliant::needle {

using State = Eigen::Matrix<double, 6, 1>;
using StateJacobian = Eigen::Matrix<double, 6, 6>;
/// Body twist [v (m per unit parameter); omega (rad per unit parameter)].
using Twist = Eigen::Matrix<double, 6, 1>;

/// R = Rx(alpha) Ry(beta) Rz(gamma) (eq. 6.4).
Eigen::Matrix3d rotation(const State& q);

/// Tip position p = q.head<3>() (m, world frame).
inline Eigen::Vector3d tip_position(const State& q) { return q.head<3>(); }
/// Needle heading t = R e3 (unit vector, world frame): the direction of insertion.
Eigen::Vector3d heading(const State& q);
/// Direction the tip turns towards when inserted without rotation: -R e2 (unit, world).
Eigen::Vector3d bend_direction(const State& q);

/// Drift field g1(q) of eq. 6.7 (dq/dl per unit arc length), curvature kappa in 1/m.
/// Equals d/dl propagate(q, kappa, l, 0) at l = 0.
State g1(const State& q, double kappa);
/// Rotation field g2 = e6 (per unit shaft rotation).
State g2();
/// q_dot = g1(q) u1 + g2 u2 (u1 in m/s, u2 in rad/s). With u1 = 1 this is dq/dl for u = u2/u1.
State state_derivative(const State& q, double kappa, double u1, double u2);
/// d g1 / d q at q (the F of appendix C, eq. C.13, for u1 = 1). Multiply by u1 for time.
StateJacobian g1_jacobian(const State& q, double kappa);

/// Body twist of inserting by arc length dl (m) while rotating by dtheta (rad):
/// V1 dl + V2 dtheta.
Twist insertion_twist(double kappa, double dl, double dtheta);
/// Closed-form SE(3) exponential of a body twist (Rodrigues for R, the "V matrix" for p).
/// Series expansions are used for |omega| < 1e-4 so the result is smooth at omega = 0.
Eigen::Isometry3d se3_exp(const Twist& xi);

/// Exact propagation on SE(3) (no numerical integration): insert by arc length dl (m)
/// while rotating the shaft by dtheta (rad) at a constant ratio u = dtheta/dl, with
/// constant curvature kappa: T' = T(q) * exp(V1 dl + V2 dtheta). dl may be negative
/// (retraction along the same path) or zero (pure rotation).
/// The returned alpha and gamma are unwrapped to the 2*pi branch nearest to q's, so the
/// angles stay continuous across steps (gamma accumulates with spinning).
/// Precondition: |beta| < pi/2 for q and for the result.
State propagate(const State& q, double kappa, double dl, double dtheta);

/// Tip pose as an SE(3) transform (position m, rotation R(q)), tip -> world.
Eigen::Isometry3d pose(const State& q);
/// Euler-angle state of an SE(3) transform; beta in [-pi/2, pi/2], alpha and gamma in
/// (-pi, pi]. At beta = +-pi/2 alpha + gamma (or alpha - gamma) is all that is defined;
/// gamma = 0 is returned there.
State state_from_pose(const Eigen::Isometry3d& T);
/// Same, with alpha and gamma shifted by multiples of 2*pi to be nearest to `reference`.
State state_from_pose(const Eigen::Isometry3d& T, const State& reference);

/// Wrap an angle to (-pi, pi].
double wrap_angle(double a);

/// Piecewise-constant curvature along a scalar coordinate s (e.g. depth of the tip along
/// the entry axis, or inserted arc length), for layered tissue: kappa(s) = kappas[i] for
/// s in [breaks[i-1], breaks[i]), with breaks[-1] = -inf and breaks[n] = +inf.
class CurvatureProfile {
 public:
  /// Constant curvature everywhere.
  explicit CurvatureProfile(double kappa);
  /// breaks strictly increasing, kappas.size() == breaks.size() + 1; throws
  /// std::invalid_argument otherwise (the message names the offending index).
  CurvatureProfile(std::vector<double> breaks, std::vector<double> kappas);

  double kappa_at(double s) const;
  /// Layer index of s (0 .. breaks().size()).
  std::size_t layer_of(double s) const;
  const std::vector<double>& breaks() const { return breaks_; }
  const std::vector<double>& kappas() const { return kappas_; }

 private:
  std::vector<double> breaks_;
  std::vector<double> kappas_;
};

/// Coordinate along which a CurvatureProfile is indexed.
enum class ProfileAxis {
  kArcLength,  ///< s = inserted arc length (m); exact layer boundaries.
  kDepth,      ///< s = tip depth along `depth_axis` through the world origin (m).
};

/// Exact propagation through layered tissue: the step (dl >= 0, dtheta at the constant
/// ratio dtheta/dl) is split where s crosses a layer boundary and each piece is
/// propagated exactly with its layer's curvature.
///   kArcLength: s runs from s0 (arc length inserted before the step) to s0 + dl; the
///   split points are exact.
///   kDepth: s = depth_axis . p; a crossing is detected from the layer at the end of each
///   piece and located by bisection to `tolerance` m of arc length. A piece that leaves and
///   re-enters a layer within one step (grazing a boundary) is not split: keep dl small
///   compared with the layer thickness and 1/kappa. s0 is ignored.
/// depth_axis must be a unit vector (ignored for kArcLength).
State propagate(const State& q, const CurvatureProfile& profile, ProfileAxis axis, double s0,
                double dl, double dtheta,
                const Eigen::Vector3d& depth_axis = Eigen::Vector3d::UnitZ(),
                double tolerance = 1e-9);

}  // namespace pliant::needle
