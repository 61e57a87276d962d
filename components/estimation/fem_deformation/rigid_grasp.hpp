#pragma once
// Rigid-grasp estimator (issue 15): the hand of the seed's rig holds its pad rigidly (no slip)
// and the chain commands translations only (pose_servo's orientation gains are 0, foam_motion
// translates), so the pad of the estimator's mesh translates by u without rotating, as the
// bench's hand does, instead of being three free nodes loaded by the force (the seed's
// code). The force then decides u: u is updated once per force sample by the quasi-Newton step
//   u <- u + clamp(gain K0^-1 (dF - (R(q) - R_rest)), max_step)
// where R(q) = sum over the pad nodes of (f_int - f_gravity) is the force the hand applies to
// the model in its current state, R_rest that force at rest, K0 = dR/du at rest (N/m, central
// differences of static solves) and dF the measured force change since the tare. The mesh
// follows the prescribed pad quasi-statically: one modified-Newton iteration of the
// co-rotational model per sample (relax_static, gravity included), so R(q) is the static
// reaction and the update is a Newton step on u with the rest tangent. Not the seed's implicit
// dynamics: with a prescribed pad a dynamic mesh answers a pad move with the stiffness of the
// elements next to the pad (far above K0), and the force-matching update oscillates; the
// seed's dt of 0.02 s per 2 ms sample made its model quasi-static anyway (docs/blind_fem.md).
//
// Gravity (object frame, the catalogue / calibration density, never the bench's): the rest is
// the object settled under its weight with the pad held at its design place, which is what the
// bench's rig hands over at the grasp; the tare (first wrench) is that rest, so dF = 0 <-> u = 0
// and the sag pre-stress shapes the response (a sagged bar pulled along its axis lifts).
//
// Why: a force-loaded free grasp is a cantilever (Z compliance 1 / (3EI/L^3)), four times as
// soft in bending as the held pad (guided end, 12EI/L^3), so it turns force noise and drift
// into four times the bending, tilts where the hand cannot, and buckles under the axial push of
// the sensing poses (the dead-load cantilever's critical force pi^2 EI / (4 L^2) ~ 0.1 N on the
// soft bar). Units m, N, s. Thread-safety: one instance per thread.

#include <Eigen/Core>

#include <memory>
#include <string>
#include <vector>

#include "estimation/fem_deformation/corotational_fem.hpp"
#include "models/fem/tet_mesh.hpp"

namespace pliant::fem {

struct RigidGraspOptions {
  FemOptions fem;               // dt, damping, gravity (object frame) of the mesh's dynamics
  double gain = 1.0;            // quasi-Newton step fraction per sample, (0, 1]
  double max_step = 0.002;      // m, largest pad move per sample (a large force jump is spread)
  double probe = 1e-3;          // m, central-difference step of K0
  int relax_iterations = 3;     // modified-Newton iterations of the mesh per sample
  // Tangent of the force step (step(force)). The rest tangent K0 turns the update into a
  // fixed-point iteration that is repelled from any state where the true pad stiffness has
  // lost an eigenvalue K0 keeps (the block pushed down: its pad's sideways stiffness changes
  // sign near -12 mm, and the rest-tangent iteration slid 340 mm sideways). The pad tangent
  // is therefore refreshed at the current state (forward differences of relaxed pad moves)
  // whenever u has moved `tangent_refresh` from where it was last taken (0: K0 always, the
  // earlier behaviour), and the step is the Levenberg-Marquardt step
  //   du = (K^T K + mu D^2)^-1 K^T (dF - (R(q) - R_rest)),  D = diag(K0)
  // so a direction the force no longer determines (det K -> 0 at a bifurcation) keeps its value.
  double tangent_refresh = 1e-3;   // m (0: the rest tangent only)
  double tangent_probe = 5e-4;     // m, forward-difference step of the refreshed tangent
  int tangent_relax_iterations = 4;
  double regularisation = 1e-2;    // mu, relative to diag(K0)^2 (0: Newton)
  // Torque rows of step(force, torque, measured_force) (0: that step is step(force)). Past the
  // held pad's sway point a compressed bar has a straight and a swayed state of nearly the same
  // force; the swayed one carries a pad moment the straight one does not. The measured moment
  // about the model's current pad centroid c (the torque about c, so a force residual does not
  // reach it through the 0.5 m lever to the origin) enters the LM step as rows weighted by
  // torque_weight (N^2 / (N*m)^2 = 1/m^2) with their own tangent J = dM_c/du, taken with K:
  //   du = (K^T K + w J^T J + mu D^2)^-1 (K^T r_F + w J^T r_M).
  // Where K has lost an eigenvalue (the sway) the moment decides; along the bar's axis (44 N/m)
  // it moves nothing; in bending (~0.5 N*m/m of moment against 1.7 N/m of force on the soft
  // bar) w ~ 10 makes it a second measurement of about the force's weight, as the sensor's noise
  // says it is (docs/blind_fem.md "The measured moment tells the straight from the swayed state").
  double torque_weight = 0.0;      // 1/m^2
  // Health of a step (a non-physical result is refused: the last good state is restored and
  // the step reports why): inverted elements (det F <= 0), |u| above max_displacement, a
  // non-finite mesh, or a force residual |dF - model| above max(max_residual, residual_fraction
  // |dF|) for residual_samples consecutive samples (the model cannot carry the measured force).
  double max_displacement = 0.1;  // m, pad translation beyond which the estimate is implausible
  double max_residual = 0.5;      // N
  double residual_fraction = 0.2;
  int residual_samples = 250;     // 0.5 s at 500 Hz
  /// Throws std::invalid_argument naming the bad field.
  void validate() const;
};

/// What a step did. physical = false: the step's state was refused and the last good state
/// restored (counted by the caller; docs/blind_fem.md "Compressive divergence").
struct GraspStepHealth {
  bool physical = true;
  int inverted = 0;         // inverted elements of the refused state
  double residual = 0.0;    // N, |dF - (R(q) - R_rest)| before the step
  double displacement = 0.0;  // m, |u| of the step's result (refused or not)
  std::string reason;       // why refused; empty when physical
};

class RigidGraspModel {
 public:
  /// `object`: the estimator's mesh with its clamped nodes; the pad is grasp_pad(object).
  /// Solves the rest and K0. Throws std::invalid_argument (bad options / material) or
  /// std::runtime_error (a static solve that does not converge, K0 singular).
  RigidGraspModel(const BoxObject& object, const Material& material, const RigidGraspOptions& options);
  ~RigidGraspModel();

  /// New material: rest and K0 recomputed, state back to rest.
  void set_material(const Material& material);
  /// One sample: `force_change` (N, object frame) is the measured force minus the tare.
  /// Throws std::invalid_argument for a non-finite force (state unchanged). A non-physical
  /// result (GraspStepHealth) is refused: the state stays the last good one.
  GraspStepHealth step(const Eigen::Vector3d& force_change);
  /// One sample with the torque as a tie-breaker (options.torque_weight): `force_change` as for
  /// step(force) (the force the model is to carry, e.g. after the pad force correction);
  /// `torque_change` (N*m, object frame) the measured torque about the object frame's origin
  /// minus the tare, and `measured_force_change` (N) the measured force minus the tare that
  /// torque was measured with (before any correction): the moment about the model's pad
  /// centroid c is torque_change - c x measured_force_change (tare terms cancel in the residual).
  /// The step and its health as step(force); torque_weight 0 makes it step(force). Throws
  /// std::invalid_argument for a non-finite input (state unchanged).
  GraspStepHealth step(const Eigen::Vector3d& force_change, const Eigen::Vector3d& torque_change,
                       const Eigen::Vector3d& measured_force_change);
  /// One sample on the whole wrench: `wrench_change` = [force (N); torque about the object
  /// frame's origin (N*m)] minus the tare, object frame; `weight` (6x6, symmetric positive
  /// semi-definite, e.g. the inverse of the wrench's covariance) weighs the residuals: the step
  /// is the weighted Gauss-Newton step du = (K^T W K)^-1 K^T W (dW - (R6(q) - R6_rest)) with
  /// K = dR6/du at rest (6x3). A force-drift model in the covariance makes the combinations the
  /// drift does not reach (the torque about the sensor) decide what the force alone cannot
  /// (docs/blind_fem.md). W = diag(I, 0) is step(force). Throws std::invalid_argument for a
  /// non-finite input or a weight that leaves u undetermined (state unchanged).
  /// The same health check as step(force) (rest tangent K6 throughout).
  GraspStepHealth step(const Eigen::Matrix<double, 6, 1>& wrench_change, const Eigen::Matrix<double, 6, 6>& weight);
  /// Back to the rest state.
  void reset();

  const Eigen::Vector3d& pad_displacement() const { return u_; }  // m
  const Eigen::Vector3d& rest_force() const { return rest_force_; }  // N, the hand's force at rest
  const Eigen::Matrix3d& pad_stiffness() const { return K0_; }       // N/m, at rest
  /// d[force; torque about the origin]/du at rest (N/m; N*m/m), 6x3.
  const Eigen::Matrix<double, 6, 3>& pad_wrench_stiffness() const { return K6_; }
  /// Force change the model carries now (R(q) - R_rest, N), as of the last step.
  const Eigen::Vector3d& model_force_change() const { return model_force_; }
  const CorotationalFem& fem() const { return *fem_; }
  /// The tangent step(force) currently uses (N/m): K0 until the first refresh.
  const Eigen::Matrix3d& tangent() const { return K_; }
  int tangent_refreshes() const { return refreshes_; }
  /// The torque rows' tangent (N*m/m): d(moment about the pad centroid)/du, taken with tangent().
  const Eigen::Matrix3d& torque_tangent() const { return J_; }
  /// Moment residual of the last torque-aware step (N*m, about the pad centroid).
  const Eigen::Vector3d& torque_residual() const { return torque_residual_; }
  const std::vector<int>& pad() const { return pad_; }
  /// Midpoint between the clamped nodes' centroid and the pad's centroid at rest (m): where a
  /// held span's lateral pad force acts on its pad moment (a guided beam: M_pad = (m - c) x F),
  /// the lever of a force correction's moment (the component's torque with a force correction C).
  const Eigen::Vector3d& span_midpoint() const { return span_midpoint_; }
  /// Centroid of the pad nodes in the current state (m): the point the torque rows' moments
  /// are taken about.
  Eigen::Vector3d pad_centroid() const;

 private:
  void solve_rest();
  Eigen::Vector3d reaction();
  Eigen::Matrix<double, 6, 1> reaction_wrench();  // [force; torque about the origin] on the pad
  void place_pad(const Eigen::Vector3d& u);
  void refresh_tangent();
  GraspStepHealth check(double residual, double force_norm);
  // Clamps du to max_step, moves the pad and relaxes; a failed relaxation restores the last
  // good state, else check() judges the result. Every step() ends here.
  GraspStepHealth advance(Eigen::Vector3d du, double residual, double force_norm);
  // mu diag(K0)^2, the Levenberg-Marquardt damping of the force-row steps.
  Eigen::Matrix3d lm_damping() const;

  BoxObject object_;
  RigidGraspOptions options_;
  std::vector<int> pad_;
  std::unique_ptr<CorotationalFem> fem_;
  Eigen::VectorXd q_rest_;
  Eigen::Vector3d u_ = Eigen::Vector3d::Zero(), rest_force_ = Eigen::Vector3d::Zero(),
                  model_force_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d K0_ = Eigen::Matrix3d::Zero(), K0_inv_ = Eigen::Matrix3d::Zero();
  Eigen::Matrix<double, 6, 3> K6_ = Eigen::Matrix<double, 6, 3>::Zero();
  Eigen::Matrix<double, 6, 1> rest_wrench_ = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix3d K_ = Eigen::Matrix3d::Zero();  // step(force)'s tangent
  Eigen::Matrix3d J0_ = Eigen::Matrix3d::Zero(), J_ = Eigen::Matrix3d::Zero();  // d M_c / du (rest, current)
  Eigen::Vector3d torque_residual_ = Eigen::Vector3d::Zero(), span_midpoint_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d u_tangent_ = Eigen::Vector3d::Zero();  // u where K_ was taken
  int refreshes_ = 0, residual_streak_ = 0;
  Eigen::VectorXd q_good_;
  Eigen::Vector3d u_good_ = Eigen::Vector3d::Zero();
};

}  // namespace pliant::fem
