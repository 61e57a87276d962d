#pragma once
// Foam material identification from probing (issue 15; the seed hand-tuned E, §4): the grasp
// is moved by small known displacements d_k (from the arm's kinematics, object frame) and held
// until the object is at rest; the contact force F_k the hand applies to the object is
// observed (force_observer, tared at d = 0). The estimator's own model, the co-rotational FEM
// on the estimator's mesh, predicts F(d; E, nu) quasi-statically with the clamp fixed and the
// hand's pad (the rectangle the grasp triangle spans) moved rigidly by d. Ceres fits E (and optionally nu) to
//   r_k = F(d_k; E, nu) - F_k   (N, 3 components per probe).
//
// Without gravity in the model the prediction is exactly proportional to E for a fixed nu
// (prescribed displacements), so the unit response U(d; nu) = F(d; 1 Pa, nu) is computed once
// per nu (cached) and F = E U. The nu derivative is a central difference of U.
// Standard errors: ceres::Covariance of the unweighted problem, times the residual variance
// s^2 = SSR / (3K - p) (so the SE reflects the observed scatter and model error).
//
// Units: m, N, Pa. Thread-safety: one fit per thread.

#include <Eigen/Core>

#include <string>
#include <vector>

#include "models/fem/tet_mesh.hpp"

namespace pliant::material_fit {

struct ProbeSample {
  Eigen::Vector3d displacement;  // m, grasp translation from rest, object frame
  Eigen::Vector3d force;         // N, contact force applied to the object, object frame (tared)
};

struct FitOptions {
  double youngs_modulus_initial = 10000.0;  // Pa, start of the fit
  double poisson_ratio = 0.15;              // 1, fixed value or start when fit_poisson
  bool fit_poisson = false;
  double poisson_min = 0.0, poisson_max = 0.45;
  double nu_step = 1e-3;                    // central-difference step for dU/dnu
  int max_iterations = 50;
  /// Throws std::invalid_argument naming the bad field.
  void validate() const;
};

struct FitResult {
  bool converged = false;
  double youngs_modulus = 0.0;     // Pa
  double youngs_modulus_se = 0.0;  // Pa (NaN if not identifiable)
  double poisson_ratio = 0.0;      // 1
  double poisson_ratio_se = 0.0;   // 1 (0 when fixed, NaN if not identifiable)
  double residual_rms = 0.0;       // N, RMS over the 3K force components
  int samples = 0;
  int dropped = 0;                 // samples with non-finite values, ignored
  std::string report;              // one line, for logs
};

/// Gravity in the probe model (optional). Without it the response is proportional to E. With
/// it the rest state is the object settled under its weight with the pad held at its design
/// place, and a probe's force is the change from that rest (the observer tares at rest): the
/// sag pre-stresses the object and softens the response (bar, soft: -4 % to -7 % along its
/// axis), which a gravity-free model folds into E.
struct ProbeGravity {
  Eigen::Vector3d gravity = Eigen::Vector3d::Zero();  // m/s^2, object frame
  double density = 0.0;                               // kg/m^3 (catalogue)
  bool enabled() const { return gravity.squaredNorm() > 0.0 && density > 0.0; }
};

/// Quasi-static response of the estimator's model to a rigid grasp displacement.
class ProbeModel {
 public:
  /// `object`: the model's mesh with its clamped and grasp nodes. The grasp is rigid: every
  /// node of the hand's pad (the grasp triangle's bounding rectangle on its face) moves by d,
  /// so meshes of different resolution see the same grasp patch.
  explicit ProbeModel(fem::BoxObject object, ProbeGravity gravity = {});
  bool has_gravity() const { return gravity_.enabled(); }
  /// Stacked force changes F(d_k) - F(0) (3K) at E, nu, with gravity if enabled (one rest
  /// solve, then each probe from it). Throws std::runtime_error if a solve does not converge.
  Eigen::VectorXd response(const std::vector<Eigen::Vector3d>& d, double youngs_modulus, double poisson_ratio);
  /// Nodes of `object` on the hand's pad: within 1e-9 m of the grasp triangle's plane and
  /// inside the triangle's axis-aligned bounding box (the rectangle it spans on the face).
  static std::vector<int> grasp_patch(const fem::BoxObject& object);
  /// Contact force (N) the hand applies for grasp displacement d with modulus E, ratio nu.
  /// Throws std::runtime_error if the static solve does not converge.
  Eigen::Vector3d force(const Eigen::Vector3d& d, double youngs_modulus, double poisson_ratio);
  /// Stacked unit responses U(d_k; nu) (3K) for E = 1 Pa; cached for the last few nu.
  const Eigen::VectorXd& unit_response(const std::vector<Eigen::Vector3d>& d, double poisson_ratio);
  /// Static solves so far, and their Newton iterations (each one factorisation): the work.
  int solves() const { return solves_; }
  int newton_iterations() const { return newton_; }

 private:
  fem::BoxObject object_;
  ProbeGravity gravity_;
  std::vector<int> constrained_, patch_;
  std::vector<std::pair<double, Eigen::VectorXd>> cache_;
  std::vector<Eigen::Vector3d> cache_d_;
  // Gravity responses: the last few (E, nu) answered exactly again (Ceres evaluates its final
  // point more than once), and the last solved states, from which a new E starts: the rest's
  // sag scaled by E_last / E (a linear sag scales with 1/E) and each probe's field relative to
  // the rest as it was (at fixed nu it depends on E only through the small sag). The start
  // changes the Newton path, not the converged state (same tolerance).
  struct GravityCacheEntry {
    double E, nu;
    Eigen::VectorXd response;
  };
  std::vector<GravityCacheEntry> gravity_cache_;
  std::vector<Eigen::Vector3d> gravity_cache_d_;
  double warm_E_ = 0.0, warm_nu_ = 0.0;
  Eigen::VectorXd warm_rest_;
  std::vector<Eigen::VectorXd> warm_probe_;
  int solves_ = 0, newton_ = 0;
};

/// Secant stiffness of the held pad (N/m, column j = dF/dd_j): central differences of the pad
/// force over grasp displacements +-step along each object axis, at E, nu (with the model's
/// gravity, from its settled rest). A secant of the servo's range, not the rest tangent: the
/// gravity-loaded bar stiffens along its axis as it is lifted. Throws std::invalid_argument for
/// step <= 0, std::runtime_error if a solve fails.
Eigen::Matrix3d pad_stiffness(ProbeModel& model, double youngs_modulus, double poisson_ratio, double step);

/// The estimator's pad force correction C = K_est K_phys^-1 (row-major use: F_est = C F_meas):
/// a force the physical model answers with displacement d is mapped to the force the
/// estimator's mesh needs for the same d, so the estimator reads the physical model's
/// compliance in every direction instead of its own coarse mesh's (linear tets lock in bending
/// more than in tension: the single effective E matches one direction only). Throws
/// std::runtime_error if K_phys is singular.
Eigen::Matrix3d pad_force_correction(const Eigen::Matrix3d& k_estimator, const Eigen::Matrix3d& k_physical);

/// The finest refinement of the generator's `object` (fem::make_object) up to `refine` whose mesh
/// has at most `max_nodes` nodes (the material model's work cap; 0: no cap, `refine` itself);
/// never below 1. Throws std::invalid_argument for refine < 1 or max_nodes < 0.
int refinement_within(const std::string& object, int refine, long max_nodes);

/// Fits E (and nu) to the probes. Non-finite samples are dropped and counted; fewer than 2
/// finite samples (or all displacements zero) throws std::invalid_argument. With a gravity
/// model the Jacobian is R(E)/E (exact for the elastic part, the sag's own E-dependence left
/// out): Gauss-Newton then iterates E <- E (R.F)/(R.R), whose fixed point is the fit; the
/// standard error uses the same Jacobian. fit_poisson with gravity throws
/// std::invalid_argument (not supported).
FitResult fit_material(ProbeModel& model, const std::vector<ProbeSample>& samples, const FitOptions& options = {});

}  // namespace pliant::material_fit
