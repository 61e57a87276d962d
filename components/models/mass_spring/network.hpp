#pragma once
// Planar mass-spring-damper network (seed 000 ch. II and V) with a stiff-safe implicit
// integrator. Pure Eigen (sparse), no DDS.
//
// State: node positions x_i and velocities v_i (m, m/s), 2 DOF per node, lumped masses m_i.
// Element laws between nodes i and j, with d = x_i - x_j, D = |d|, e = d / D, Ddot = e.(v_i - v_j)
// and the force on i  f_ij = -s e  (on j: +s e), s the element tension (N):
//   Voigt (ch. V, eq. 5.2):             s = k (D - L) + c Ddot               (L: rest length)
//   three-element (ch. II, eqs. 2.1-2.2, after Kimura): a Voigt part (k1 = k, c1 = c, natural
//     length L1) in series with a damper c2. Internal state R1 (length of the Voigt part):
//       dR1/dt = (c2 Ddot - k1 (R1 - L1)) / (c1 + c2),   s = c2 (c1 Ddot + k1 (R1 - L1)) / (c1 + c2)
//     (digest [R] form). R2 = D - R1 drifts: residual (plastic) deformation. At rest
//     R1 = L1 = alpha L, R2 = (1 - alpha) L.
// Optional support by the table (NetworkOptions): every node is tied to its reference
// position by a spring k_g and a damper c_g (a linear visco-elastic foundation; README.md).
// Pinned nodes do not move. External forces act on nodes (or on material points, split by
// their weights).
//
// Integrators (both solve a sparse Newton system (M + h' dF/dv + h'^2 dF/dx) dv = -G with
// Eigen::SimplicialLDLT, the pattern analysed once):
//   kBackwardEuler   L-stable, first order; the default: stable at any step for the dough
//                    parameters (c/m ~ 4e5 1/s), dissipates energy numerically.
//   kImplicitMidpoint  symplectic, second order, A-stable (not L-stable): energy is conserved
//                    to O(h^2) without damping; stiff damped modes ring instead of decaying.
// The geometric damping term c e (P u)^T / D is left out of the Newton matrix (keeps it
// symmetric; it is O(h |u| / D) of the kept terms) and negative tensions are clamped in the
// geometric stiffness (keeps it positive definite): Newton still converges to the exact
// residual, only in one or two more iterations.
//
// Thread-safety: a Network is a plain value; use one per thread. step() does not allocate.

#include <Eigen/Core>
#include <Eigen/LU>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include <string>
#include <vector>

#include "models/mass_spring/mesh.hpp"

namespace pliant::mass_spring {

enum class ElementLaw { kVoigt, kThreeElement };
enum class Integrator { kBackwardEuler, kImplicitMidpoint };

struct ElementParams {
  ElementLaw law = ElementLaw::kVoigt;
  double k = 10.0;    // N/m, spring (three-element: k1), > 0
  double c = 5.0;     // N*s/m, damper in parallel (three-element: c1), >= 0
  double c2 = 0.0;    // N*s/m, three-element: series damper, > 0 (ignored for Voigt)
  double alpha = 0.5; // three-element: Voigt part's share of the rest length, in (0, 1)
  bool IsValid(std::string* why = nullptr) const;
};

struct NetworkOptions {
  double ground_stiffness = 0.0;  // N/m per node, tie to the reference position (0: none)
  double ground_damping = 0.0;    // N*s/m per node, drag against the table (0: none)
  /// Per-node multipliers of ground_stiffness and ground_damping (an uneven table contact);
  /// empty: 1 for every node, else one finite factor >= 0 per node (checked by Network).
  std::vector<double> ground_stiffness_scale, ground_damping_scale;
  Integrator integrator = Integrator::kBackwardEuler;
  double velocity_tolerance = 1e-10;  // m/s, Newton stops when |dv|_inf <= this
  int max_newton_iterations = 30;
  /// Factorize the Newton matrix once per step and reuse it for the later iterations (chord
  /// Newton: cheaper iterations, linear instead of quadratic convergence; the residual is
  /// still solved to velocity_tolerance). The dough bench's speed setting.
  bool chord_newton = false;
  bool IsValid(std::string* why = nullptr) const;
};

struct StepReport {
  int iterations = 0;
  bool converged = false;
  double last_correction = 0.0;  // m/s, |dv|_inf of the last Newton step
};

class Network {
 public:
  /// masses: one per node, or a single value for all (kg, > 0). params: one per element or a
  /// single set for all. Throws std::invalid_argument naming the offending entry.
  Network(Mesh mesh, const std::vector<double>& masses, const std::vector<ElementParams>& params,
          NetworkOptions options = {});

  const Mesh& mesh() const { return mesh_; }
  /// Per node: the table tie (N/m) and drag (N*s/m), options' values times their scales.
  const std::vector<double>& ground_stiffnesses() const { return ground_k_; }
  const std::vector<double>& ground_dampings() const { return ground_c_; }
  const NetworkOptions& options() const { return options_; }
  const std::vector<ElementParams>& element_params() const { return params_; }
  int dof() const { return 2 * mesh_.node_count(); }

  /// Pins a node at its current position (velocity 0 from now on). Throws std::out_of_range.
  void pin(int node);
  bool pinned(int node) const { return pinned_[node] != 0; }

  /// External forces (N), 2N entries (x0, y0, x1, ...), held until changed.
  Eigen::VectorXd& external_forces() { return f_ext_; }
  void clear_external_forces() { f_ext_.setZero(); }
  /// Adds force f (N) at a material point, split over its nodes by the weights.
  void add_force(const MaterialPoint& p, const Eigen::Vector2d& f);
  /// Extra 2x2 inertia (kg) moving with a node: a rigidly attached body's Cartesian mass
  /// (a manipulator's J^-T M(q) J^-1, hwsim/dough_bench). Symmetric positive semi-definite;
  /// it enters the Newton residual and matrix beside the node's own mass, held until changed
  /// (the caller refreshes it per step). Not part of kinetic_energy() or momentum(). Throws
  /// std::out_of_range / std::invalid_argument (non-finite or not symmetric).
  void set_added_mass(int node, const Eigen::Matrix2d& m);

  /// Advances by h > 0 s. Throws std::invalid_argument for a bad h. A non-converged Newton
  /// solve keeps the last iterate and reports converged = false (the caller counts it).
  StepReport step(double h);

  double time() const { return time_; }
  const Eigen::VectorXd& positions() const { return x_; }
  const Eigen::VectorXd& velocities() const { return v_; }
  void set_state(const Eigen::VectorXd& x, const Eigen::VectorXd& v);
  Eigen::Vector2d node_position(int i) const { return x_.segment<2>(2 * i); }
  Eigen::Vector2d position(const MaterialPoint& p) const;
  Eigen::Vector2d velocity(const MaterialPoint& p) const;

  double kinetic_energy() const;
  /// Elastic energy stored in springs (Voigt springs, three-element k1 parts) and in the
  /// ground springs (J).
  double potential_energy() const;
  /// Total linear momentum (N*s).
  Eigen::Vector2d momentum() const;

  /// Linearised static stiffness K = -dF/dx at the current configuration (N/m), 2N x 2N:
  /// Voigt springs (with geometric term) and ground springs; three-element elements carry no
  /// static load (their series damper creeps) and contribute nothing.
  Eigen::SparseMatrix<double> static_stiffness() const;
  /// 2x2 stiffness of the network at a material point under a force applied there, the rest
  /// in static equilibrium (static condensation, K_p = (W K^-1 W^T)^-1; N/m). Throws
  /// std::runtime_error when the network is not supported (K singular: no ground springs and
  /// fewer than 2 pinned nodes).
  Eigen::Matrix2d point_stiffness(const MaterialPoint& p) const;

  /// Element e's tension s (N, > 0 pulls its nodes together) at the current state, and its
  /// three-element internal state R1 (m, the Voigt part's length; Voigt elements: the length).
  /// The residual (plastic) part of a three-element element is length - R1 - (1 - alpha) L.
  double element_tension(int e) const;
  double element_r1(int e) const;
  double element_rest_length(int e) const { return rest_.at(e); }

  /// Number of interior element-length collapses (D < 1e-12 m) met so far (direction frozen).
  std::uint64_t degenerate_elements() const { return degenerate_; }

 private:
  void element_terms(int e, const Eigen::VectorXd& x, const Eigen::VectorXd& v, double h, double* s,
                     double* eta, Eigen::Vector2d* dir, double* length) const;
  void assemble(const Eigen::VectorXd& x, const Eigen::VectorXd& v, double h);

  Mesh mesh_;
  std::vector<double> masses_;
  std::vector<double> ground_k_, ground_c_;  // per node: table tie (N/m) and drag (N*s/m)
  std::vector<ElementParams> params_;
  NetworkOptions options_;
  std::vector<double> rest_;      // element rest lengths L
  std::vector<double> r1_;        // three-element internal state R1
  std::vector<char> pinned_;
  std::vector<Eigen::Matrix2d> added_mass_;  // per node (empty: none set)
  Eigen::VectorXd x0_, x_, v_, f_ext_;
  double time_ = 0.0;

  // Newton workspace.
  Eigen::SparseMatrix<double> jac_;
  std::vector<std::array<int, 16>> elem_slots_;  // value indices of the (ii, ij, ji, jj) 2x2 blocks
  std::vector<std::array<int, 4>> node_slots_;   // value indices of the node's diagonal block
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt_;
  Eigen::VectorXd vn_, xn_, res_, dv_;
  mutable std::uint64_t degenerate_ = 0;
};

}  // namespace pliant::mass_spring
