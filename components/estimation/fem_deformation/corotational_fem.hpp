#pragma once
// Co-rotational linear tetrahedral FEM (seed 002 §2; the model Vega FEM's
// CorotationalLinearFEM implements): per element the polar rotation R of the deformation
// gradient F = R S, elastic force f_e = R K_e (R^T x_e - X_e), tangent R K_e R^T (stiffness
// warping); consistent mass; Rayleigh damping D = alpha M + beta K; implicit backward Euler
// with one Newton iteration per step (Vega's ImplicitBackwardEulerSparse with its default one
// iteration); Dirichlet (constrained) nodes; a quasi-static Newton solve for the material fit.
//
// Linear solves: the system A = (1 + alpha dt) M + (beta dt + dt^2) K(R) is factorised
// (CHOLMOD's simplicial LDL^T where SuiteSparse is found, else Eigen's SimplicialLDLT; pattern
// analysed once, values written in place) and the factorisation
// is reused while every element's rotation stays within `refactor_angle` of the rotation it
// was factorised with. The right-hand side (elastic forces, damping) always uses the current
// rotations, so a reused factorisation changes only the Newton matrix of the step (a
// modified-Newton step: same fixed points, the static equilibrium is exact). With
// `exact_solve` the step instead solves the current A to `pcg_tolerance` by conjugate
// gradients preconditioned with the stale factorisation (matrix-free), refactorising when
// that does not converge in `max_pcg_iterations`: the step Vega would take, ~5x the cost.
//
// Units: m, N, kg, s, Pa. Thread-safety: one instance per thread.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#ifdef PLIANT_FEM_USE_CHOLMOD
#include <Eigen/CholmodSupport>
#endif

#include <array>
#include <memory>
#include <vector>

#include "models/fem/tet_mesh.hpp"

namespace pliant::fem {

struct Material {
  double youngs_modulus = 9000.0;  // Pa (seed Table 2 soft, Bultex 26)
  double poisson_ratio = 0.15;     // 1
  double density = 26.0;           // kg/m^3
  /// Throws std::invalid_argument: E <= 0, nu outside (-1, 0.5), density <= 0, non-finite.
  void validate() const;
};

struct FemOptions {
  double dt = 0.02;                 // s, time step (seed / Vega: 0.02)
  double mass_damping = 1.0;        // 1/s, Rayleigh alpha (seed: 1.0)
  double stiffness_damping = 0.01;  // s, Rayleigh beta (seed: 0.01)
  Eigen::Vector3d gravity = Eigen::Vector3d::Zero();  // m/s^2, body force (seed: optional, off)
  double refactor_angle = 0.05;     // rad, rotation drift that forces a refactorisation
  bool exact_solve = false;         // true: PCG to the current A (see above)
  int max_pcg_iterations = 30;
  double pcg_tolerance = 1e-6;      // relative residual of the step's linear solve
  /// Throws std::invalid_argument naming the bad field.
  void validate() const;
};

/// Linear-elastic stiffness (12x12, N/m) of one tet at rest positions X (columns 0..3),
/// Voigt strain [exx eyy ezz gxy gyz gzx]. Exposed for tests.
Eigen::Matrix<double, 12, 12> linear_tet_stiffness(const Eigen::Matrix<double, 3, 4>& X, const Material& m);
/// Rotation part of F (polar decomposition F = R S for det F > 0), by the iteration of
/// Müller et al. 2016 from the warm start `q` (updated). Robust to degenerate / inverted F
/// (returns the nearest rotation the iteration reaches, det = +1 always).
Eigen::Matrix3d extract_rotation(const Eigen::Matrix3d& F, Eigen::Quaterniond& q, int max_iterations = 20);

struct StepStats {
  bool refactorised = false;
  int pcg_iterations = 0;
  double residual = 0.0;  // relative residual of the linear solve
};

struct StaticStats {
  bool converged = false;
  int iterations = 0;
  double residual_norm = 0.0;  // N, free-DOF force residual at exit
};

class CorotationalFem {
 public:
  /// `constrained`: nodes whose positions are prescribed (clamp, and for the material fit
  /// the grasp nodes); their positions start at rest and are moved only by
  /// set_constrained_position. Throws std::invalid_argument on an invalid mesh, material,
  /// options or a constrained index out of range.
  CorotationalFem(TetMesh mesh, Material material, std::vector<int> constrained, FemOptions options = {});
  ~CorotationalFem();
  CorotationalFem(const CorotationalFem&) = delete;
  CorotationalFem& operator=(const CorotationalFem&) = delete;

  int node_count() const { return mesh_.node_count(); }
  int dof_count() const { return 3 * mesh_.node_count(); }
  const TetMesh& mesh() const { return mesh_; }
  const Material& material() const { return material_; }
  const FemOptions& options() const { return options_; }
  /// Changes E / nu / density (recomputes element stiffness and mass, refactorises next).
  void set_material(const Material& m);

  /// Current positions q (3n, m) and velocities (3n, m/s), node-major x y z.
  const Eigen::VectorXd& positions() const { return q_; }
  const Eigen::VectorXd& velocities() const { return v_; }
  Eigen::Vector3d position(int node) const { return q_.segment<3>(3 * node); }
  const Eigen::VectorXd& rest_positions() const { return X_; }
  /// Replaces the state (sizes 3n; constrained entries are taken as given). Throws on size
  /// mismatch or non-finite values.
  void set_state(const Eigen::VectorXd& q, const Eigen::VectorXd& v);
  /// Back to rest, at rest.
  void reset();
  /// Prescribes the position of a constrained node (throws if `node` is not constrained).
  void set_constrained_position(int node, const Eigen::Vector3d& p);
  bool is_constrained(int node) const { return constrained_[node] != 0; }

  /// Elastic forces f_int(q) (3n, N, the force the elements exert ON the nodes is -f_int);
  /// updates the element rotations to q. `positions` must have size 3n.
  Eigen::VectorXd internal_forces(const Eigen::VectorXd& positions);
  /// Gravity body force on the nodes (3n, N; consistent = lumped for a constant field).
  const Eigen::VectorXd& gravity_forces() const { return f_gravity_; }
  double kinetic_energy() const;                 // J
  double elastic_energy(const Eigen::VectorXd& positions);  // J, sum 1/2 u^T K_e u, u = R^T x - X
  /// Consistent mass matrix (3n x 3n, kg).
  const Eigen::SparseMatrix<double>& mass_matrix() const { return M_; }

  /// One implicit backward-Euler step of options().dt under nodal external forces f_ext (3n,
  /// N; gravity is added). Entries of constrained nodes are ignored; they stay put. Throws
  /// std::invalid_argument on a wrong size or non-finite force; the state is then unchanged.
  StepStats step(const Eigen::VectorXd& f_ext);
  /// Quasi-static equilibrium f_int(q) = f_ext + gravity at the current constrained
  /// positions, Newton with the warped tangent from the current state (velocities zeroed).
  StaticStats solve_static(const Eigen::VectorXd& f_ext, int max_iterations = 60, double tolerance = 1e-9);

  /// `iterations` quasi-static Newton iterations from the current state (velocities zeroed),
  /// the factorisation of K(R) reused while every rotation stays within refactor_angle of the
  /// one it was factorised with (modified Newton: the residual is always the current one). For
  /// tracking a slowly moved constraint one iteration per sample. residual_norm: the free-DOF
  /// residual (N) before the last iteration; `converged` is always true (no test).
  StaticStats relax_static(const Eigen::VectorXd& f_ext, int iterations = 1);

  /// Assembled warped stiffness K(R) at the current rotations, full 3n x 3n (for tests and
  /// the dense baseline; no Dirichlet treatment).
  Eigen::SparseMatrix<double> stiffness_matrix() const;
  /// The step's system matrix A with Dirichlet rows/cols replaced by identity (3n x 3n).
  Eigen::SparseMatrix<double> step_matrix() const;

  int factorisations() const { return factorisations_; }
  /// Elements whose deformation gradient at `positions` (3n) has det F <= `min_det` (an
  /// inverted or collapsed tet: a non-physical state of the linear co-rotational model, whose
  /// polar rotation is then a reflection's nearest rotation and whose forces do not resist).
  int inverted_elements(const Eigen::VectorXd& positions, double min_det = 0.0) const;

 private:
  void precompute();
  void update_rotations(const Eigen::VectorXd& positions);
  // update_rotations(x) and accumulate_internal(x, f, v, c) in one element pass (the step's).
  void rotate_and_accumulate(const Eigen::VectorXd& x, Eigen::VectorXd& f, const Eigen::VectorXd& v, double c);
  // f += sum_e R K_e (R^T (x + c v) - X): elastic forces plus c K(R) v in one pass.
  void accumulate_internal(const Eigen::VectorXd& positions, Eigen::VectorXd& f, const Eigen::VectorXd* v = nullptr,
                           double c = 0.0) const;
  void apply_stiffness(const Eigen::VectorXd& x, Eigen::VectorXd& y) const;  // y = K(R) x
  void apply_step_matrix(const Eigen::VectorXd& x, Eigen::VectorXd& y) const;
  void factorise(double mass_coeff, double stiffness_coeff);
  bool rotations_drifted() const;
  void mask(Eigen::VectorXd& x) const;
  int pcg(double mass_coeff, double stiffness_coeff, const Eigen::VectorXd& b, Eigen::VectorXd& x, double& rel) const;

  TetMesh mesh_;
  Material material_;
  FemOptions options_;
  std::vector<char> constrained_;
  std::vector<int> constrained_list_;
  Eigen::VectorXd X_, q_, v_, f_gravity_;
  std::vector<Eigen::Matrix<double, 12, 12>> Ke_;
  std::vector<Eigen::Matrix3d> Bm_;  // Dm^-1
  std::vector<Eigen::Matrix3d> R_, R_factor_;
  std::vector<Eigen::Quaterniond> q_rot_;
  Eigen::SparseMatrix<double> M_;
  // Factorisation pattern: A's sparsity (3n x 3n, lower + upper), and for every element
  // entry the index into A's value array (-1: a Dirichlet coupling, dropped).
  Eigen::SparseMatrix<double> A_;
  std::vector<std::array<int, 144>> slot_;
  std::vector<int> mass_slot_;  // for each nonzero of M_, the index in A_ (or -1)
  std::vector<int> diag_slot_constrained_;
#ifdef PLIANT_FEM_USE_CHOLMOD
  using Solver = Eigen::CholmodSimplicialLDLT<Eigen::SparseMatrix<double>>;  // its ordering: ~2x faster solves
#else
  using Solver = Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>>;
#endif
  std::unique_ptr<Solver> solver_;
  bool factor_valid_ = false;
  double factor_mass_coeff_ = 0.0, factor_stiffness_coeff_ = 0.0;
  int factorisations_ = 0;
};

/// Barycentric coordinates of `point` projected onto the plane of triangle (a, b, c).
Eigen::Vector3d barycentric_weights(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                                    const Eigen::Vector3d& point);
/// Nodal force vector (3n) with `force` (N) spread over `nodes` with `weights` (summing to 1;
/// seed: the three grasp nodes, triangle-area weights; the centroid gives 1/3 each). The
/// torque part of a wrench is not applied (seed repo behaviour; documented).
Eigen::VectorXd spread_force(int node_count, const std::array<int, 3>& nodes, const Eigen::Vector3d& weights,
                             const Eigen::Vector3d& force);
/// Nodal force vector (3n) carrying the whole wrench (force N, torque N*m about the frame's
/// origin) on `nodes` at their current `positions` (3n): the least-norm nodal forces with
/// sum f_i = force and sum p_i x f_i = torque, in closed form f_i = force / m + w x r_i with
/// r_i = p_i - c (c the nodes' centroid), J = sum (|r_i|^2 I - r_i r_i^T), w = J^-1 (torque -
/// c x force). A rigid hand's pad carries a moment as well as a force (the seed drops it).
/// Throws std::invalid_argument for fewer than 3 nodes, an index out of range or collinear
/// nodes (J singular).
Eigen::VectorXd spread_wrench(int node_count, const std::vector<int>& nodes, const Eigen::VectorXd& positions,
                              const Eigen::Vector3d& force, const Eigen::Vector3d& torque);

}  // namespace pliant::fem
