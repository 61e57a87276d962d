#pragma once
// The foam bench's truth object (seed 002 Table 1 / Table 2): a compressible neo-Hookean solid
// with a viscous (Prony / Maxwell) branch for rate-dependent hysteresis and stress relaxation,
// on a fine linear-tet mesh (pliant::fem::make_object at refine >= 2, so >= 8x the estimator's
// elements), lumped mass, gravity, mass-proportional air damping, integrated by backward Euler
// with Newton iterations on a sparse LDL^T (pattern analysed once). Not the estimator's model:
// nonlinear law, viscous branch, lumped mass, finer mesh (docs/foam_bench.md).
//
// Boundary conditions: the clamped nodes (bar x = 0 face, block bottom face) are fixed; the
// grasp patch (top-face nodes inside the bounding box of the seed's contact triangle) is
// prescribed: held by the rig until the hand closes, then moved rigidly with the hand.
//
// Material law per tet (F deformation gradient, J = det F, mu/lambda from E, nu):
//   P_e = mu (F - F^-T) + lambda ln(J) F^-T                        (neo-Hookean, Bonet-Wood)
//   S_v(n+1) = exp(-dt/tau) S_v(n) + g (1 - exp(-dt/tau)) tau/dt [S_l(E(n+1)) - S_l(E(n))]
//   P = P_e + F S_v                                                (S_l: St Venant-Kirchhoff stress)
// so E (the table's modulus, with scatter) is the long-term small-strain modulus and
// E (1 + g) the instantaneous one.
//
// Units SI; positions in the object frame. Not thread-safe.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/SparseCholesky>

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "models/fem/tet_mesh.hpp"

namespace pliant::hwsim {

using Vector6d = Eigen::Matrix<double, 6, 1>;

struct FoamMaterial {
  double youngs_modulus = 9000.0;  // Pa, long-term small-strain E
  double poisson_ratio = 0.15;
  double density = 26.0;           // kg/m^3
  double prony_g = 0.25;           // viscous branch modulus ratio (instantaneous E = E (1 + g))
  double prony_tau = 0.6;          // s, relaxation time of the viscous branch
  double air_damping = 0.5;        // 1/s, mass-proportional
  bool IsValid(std::string* why = nullptr) const;
};

/// Seed Table 2 foam ("soft" = Bultex 26: E 9000 Pa, 26 kg/m^3; "hard" = HR 45: E 18500 Pa,
/// 45 kg/m^3; nu 0.15) with the run-to-run scatter of E: E = E_table exp(s z - s^2/2), z ~ N(0, 1)
/// from a mt19937_64 seeded with `seed` (mean-preserving lognormal, relative SD ~ s). Throws
/// std::invalid_argument for another name or s outside [0, 0.5].
FoamMaterial table_foam(const std::string& material, std::uint64_t seed, double scatter);

struct FoamTruthOptions {
  std::string object = "bar";      // "bar" | "block" (fem::make_object) | "cube" (the press's
                                   // sample: cube_edge, bottom face clamped, the whole top face
                                   // bonded to the press plate, which is the "patch")
  double cube_edge = 0.1;          // m, object "cube" only; grid (4 refine + 1)^3
  int refine = 2;                  // mesh refinement (elements x refine^3 over the estimator's)
  FoamMaterial material;
  Eigen::Vector3d gravity = Eigen::Vector3d(0, 0, -9.81);  // m/s^2, in the object frame
  // Modified Newton: the tangent is factorised every refactor_interval steps (or when the
  // iterations stall, or dt changes) and reused in between; each iteration evaluates the true
  // residual, so the converged state does not depend on the tangent's age.
  int newton_iterations = 3;       // max per step
  double newton_tolerance = 1e-7;  // N, free-DOF residual norm to stop early
  int refactor_interval = 20;      // steps
  bool IsValid(std::string* why = nullptr) const;
};

struct FoamTruthCounters {
  std::uint64_t steps = 0;
  std::uint64_t factorizations = 0;
  std::uint64_t inverted_elements = 0;  // element evaluations with J <= 0.05 (clamped)
  std::uint64_t solver_failures = 0;
  double last_residual = 0.0;           // N, free-DOF residual after the last step
};

class FoamTruth {
 public:
  /// Builds the mesh and settles it under gravity with the grasp patch held by the rig.
  /// Throws std::invalid_argument for invalid options.
  explicit FoamTruth(const FoamTruthOptions& options);
  ~FoamTruth();

  /// Rigid motion of the grasp patch from where it was when the hand closed (object frame).
  /// Before close_hand() the patch stays where the rig holds it.
  void close_hand();
  void open_hand();
  bool hand_closed() const { return closed_; }
  void set_grasp_motion(const Eigen::Isometry3d& T_motion);

  /// One backward-Euler step of dt seconds.
  void step(double dt);

  /// Wrench the hand applies to the object (N, N*m about the object-frame origin), object
  /// frame; zero while the hand is open (the rig holds the patch).
  Vector6d hand_wrench() const;
  /// Wrench the rig and the hand together apply at the patch (the same as hand_wrench when
  /// closed).
  Vector6d patch_wrench() const { return patch_wrench_; }

  const fem::BoxObject& object() const { return object_; }
  const std::vector<int>& patch_nodes() const { return patch_; }
  /// Current node positions, 3n (m, object frame).
  const Eigen::VectorXd& positions() const { return x_; }
  Eigen::Vector3d node(int i) const { return x_.segment<3>(3 * i); }
  double kinetic_energy() const;
  double total_mass() const { return total_mass_; }
  const FoamTruthCounters& counters() const { return counters_; }
  const FoamTruthOptions& options() const { return o_; }

 private:
  struct Element;
  void assemble(double dt, bool with_tangent);
  void solve_static(int iterations);
  void newton(double dt, int iterations);

  FoamTruthOptions o_;
  fem::BoxObject object_;
  std::vector<int> patch_;
  std::vector<Element> elements_;
  double mu_ = 0, lambda_ = 0, total_mass_ = 0;
  Eigen::VectorXd mass_;            // lumped, per DOF
  Eigen::VectorXd x_, v_, x_prev_;  // 3n
  std::vector<Eigen::Vector3d> patch_at_close_;
  Eigen::Isometry3d motion_ = Eigen::Isometry3d::Identity();
  bool closed_ = false;
  std::vector<int> dof_to_free_;    // -1 for prescribed DOFs
  int n_free_ = 0;
  Eigen::VectorXd residual_;        // full 3n residual of the current iterate
  Eigen::SparseMatrix<double> K_;   // free x free
  std::vector<std::array<int, 144>> slot_;  // per element: value index in K_ (-1: not free)
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt_;
  bool analysed_ = false;
  bool factor_valid_ = false;
  int steps_since_factor_ = 0;
  double factor_dt_ = -1.0;
  Vector6d patch_wrench_ = Vector6d::Zero();
  FoamTruthCounters counters_;
  double step_dt_ = 0.0;            // dt of the current step (viscous update), 0 = static
};

}  // namespace pliant::hwsim
