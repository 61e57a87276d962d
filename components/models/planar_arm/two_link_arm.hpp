#pragma once
// Planar two-link revolute arm (seed 000 ch. II, eq. 2.4): kinematics and rigid-body dynamics
// in the horizontal plane (no gravity). Shared by the dough bench (its truth) and the shape
// controller (its model, from the arm's specification). Pure Eigen, no DDS.
//
// Joint angles q = (q1, q2): q1 of link 1 from the base's x axis, q2 of link 2 relative to
// link 1, anticlockwise. Links are uniform rods (mass m_k, length l_k, centre of mass at
// l_k / 2, inertia m_k l_k^2 / 12 about it) plus an optional point mass at the tip (a gripper).
// Dynamics: M(q) q'' + C(q, q') q' = tau - J(q)^T F, F the force the environment takes from
// the tip (so -F acts on the arm).
//
// Thread-safety: plain values and pure functions.

#include <Eigen/Core>
#include <Eigen/LU>

#include <string>

namespace pliant::planar_arm {

struct TwoLinkParams {
  double l1 = 0.1, l2 = 0.1;      // m, link lengths, > 0
  double m1 = 0.5, m2 = 0.5;      // kg, link masses, > 0
  double tip_mass = 0.0;          // kg, point mass at the tip (gripper), >= 0
  Eigen::Vector2d base{0.0, 0.0}; // m, base joint position in the world (object) frame
  double base_angle = 0.0;        // rad, base x axis in the world frame
  bool IsValid(std::string* why = nullptr) const;
};

/// Tip position in the world frame (m).
Eigen::Vector2d forward(const TwoLinkParams& p, const Eigen::Vector2d& q);
/// Tip Jacobian dp/dq (world frame, m/rad).
Eigen::Matrix2d jacobian(const TwoLinkParams& p, const Eigen::Vector2d& q);
/// J'(q, q') q' (m/s^2): the tip acceleration at zero joint acceleration.
Eigen::Vector2d jacobian_dot_qdot(const TwoLinkParams& p, const Eigen::Vector2d& q, const Eigen::Vector2d& qd);
/// Joint-space inertia M(q) (kg m^2), symmetric positive definite.
Eigen::Matrix2d mass_matrix(const TwoLinkParams& p, const Eigen::Vector2d& q);
/// Coriolis / centrifugal torques C(q, q') q' (N m).
Eigen::Vector2d coriolis(const TwoLinkParams& p, const Eigen::Vector2d& q, const Eigen::Vector2d& qd);
/// Kinetic energy 1/2 q'^T M q' (J).
double kinetic_energy(const TwoLinkParams& p, const Eigen::Vector2d& q, const Eigen::Vector2d& qd);
/// Joint accelerations for torques tau and tip force F taken by the environment (rad/s^2).
Eigen::Vector2d forward_dynamics(const TwoLinkParams& p, const Eigen::Vector2d& q, const Eigen::Vector2d& qd,
                                 const Eigen::Vector2d& tau, const Eigen::Vector2d& tip_force = Eigen::Vector2d::Zero());

/// Inverse kinematics on the elbow branch of sign(elbow) (sin q2 > 0 for +1). Returns false
/// (q unchanged) when the point is out of reach (|d| > l1 + l2 or < |l1 - l2|).
bool inverse(const TwoLinkParams& p, const Eigen::Vector2d& tip, int elbow, Eigen::Vector2d* q);

/// A rig of arms mounted around an object (the dough bench's layout, docs/dough.md): arm i's
/// tip holds the object's boundary at polar angle theta = angle, its base sits `reach` further
/// out along the same ray, its x axis pointing back at the object's centre. Returns `link`
/// with base and base_angle set; *q0 (optional): the joint angles on the elbow branch `elbow`
/// that put the tip at radius `radius`. Throws std::invalid_argument when the tip is out of reach.
TwoLinkParams ring_mounted(TwoLinkParams link, double angle, double radius, double reach, int elbow,
                           Eigen::Vector2d* q0 = nullptr);

/// The arm in Cartesian (tip) form: with p'' = J q'' + J' q',
///   M_x p'' = J^-T tau - h_x - F,   M_x = J^-T M J^-1,   h_x = J^-T C q' - M_x J' q'.
struct CartesianDynamics {
  Eigen::Matrix2d mass;   // kg, M_x
  Eigen::Vector2d bias;   // N, h_x
  Eigen::Matrix2d jacobian;
};
/// Throws std::domain_error near a kinematic singularity (|det J| < 1e-9 m^2).
CartesianDynamics cartesian(const TwoLinkParams& p, const Eigen::Vector2d& q, const Eigen::Vector2d& qd);

}  // namespace pliant::planar_arm
