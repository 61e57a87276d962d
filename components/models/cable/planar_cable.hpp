#pragma once
// Planar inextensible elastic cable (elastica) clamped at both ends by two grippers: the
// shape of minimum bending energy under inextensibility and the grippers' end poses
// (seed 001 §3.2.2 / §4.4, after Wakamatsu & Hirai 2004). Pure Eigen, no DDS. Shared by the
// cable bench (truth) and later by the cable-routing task.
//
// Model (continuous)
//   Arc length s in [0, L], tangent angle phi(s), centreline p(s) = p1 + ∫0^s (cos phi, sin phi).
//   U = EI/2 ∫0^L phi'(s)^2 ds        (flexural energy only; no gravity, no friction: a cable
//                                       lying on a frictionless horizontal bench)
//   subject to  p(L) - p1 = p2 - p1   (2 equations: the right gripper's position)
//               phi(0) = theta1, phi(L) = theta2   (clamped ends)
//
// Discretisation (this library): N segments of length h = L/N, each straight with angle
// phi_j (j = 0..N-1) — inextensible by construction. phi_j is the angle at the segment's
// midpoint s_j = (j + 1/2) h; between midpoints phi is linear, and at the ends it runs linearly
// from theta1 (s = 0) to phi_0 and from phi_{N-1} to theta2 (s = L) over h/2. Hence
//   U_h = EI/2 [ (phi_0 - theta1)^2 / (h/2) + sum_j (phi_{j+1} - phi_j)^2 / h + (theta2 - phi_{N-1})^2 / (h/2) ]
//   c(phi) = h sum_j (cos phi_j, sin phi_j) - (p2 - p1) = 0.
// A linear phi (circular arc, zero end force) is an exact stationary point of U_h, as in the
// continuous problem; the discretisation error of the shape is O(h^2).
//
// Solver: SQP (Newton on the KKT system) with a null-space decomposition of the constraint
// Jacobian: the reduced Hessian Z^T W Z is factorised by Cholesky; when it is not positive
// definite the Hessian is shifted (W + mu I) so every step is a descent step towards a local
// *minimum* (not a saddle); an l1 merit line search globalises it. Warm start: each solve
// starts from the previous solution, so a small gripper motion converges in 2-4 iterations.
// The problem can have several local minima (bistable shapes); the cable follows the one it
// is in, as a real cable does (hysteresis), which is why the bench moves by continuation.
//
// Conventions: bench (world) frame, x and y in m in the bench plane, angles in rad about the
// plane normal (counter-clockwise). Gripper theta = the cable's tangent angle at the clamp,
// oriented from the left end (s = 0) to the right end (s = L): a straight cable from a left
// gripper at (-a, 0) to a right gripper at (a, 0) has theta1 = theta2 = 0. Angles are real
// numbers, not wrapped: theta2 - theta1 is the cable's total turning (a loop adds 2 pi).

#include <Eigen/Core>

#include <string>
#include <vector>

namespace pliant::cable {

/// Planar pose of a gripper's clamp point: x, y in m; theta in rad (cable tangent there).
struct GripperPose {
  double x = 0.0;
  double y = 0.0;
  double theta = 0.0;
};

/// A pin (fixture): a vertical cylinder the cable cannot enter (unilateral contact).
struct CablePin {
  double x = 0.0;        ///< m, axis in the bench plane
  double y = 0.0;        ///< m
  double radius = 0.01;  ///< m, > 0
};

struct CableOptions {
  double length = 0.5;               ///< m, L > 0: the active length between the grippers (see set_left_jaw:
                                     ///< it changes while the cable slides through an open left jaw)
  int segments = 100;                ///< N >= 4 (thesis sim: K = 100 points)
  double bending_stiffness = 1e-3;   ///< N m^2, EI > 0 (only scales energy and forces, not the shape)
  int max_iterations = 50;           ///< Newton iterations per solve, >= 1
  double position_tolerance = 1e-10; ///< converged when |c|_inf <= this * L ...
  double step_tolerance = 1e-9;      ///< ... and the last Newton step |dphi|_inf <= this (rad)
  double feasibility_margin = 2e-3;  ///< ends must be closer than (1 - margin) L; in (0, 0.5)
  // Pins (planar_cable_contact.cpp; README "Pins and the sliding jaw"). Empty: the plain elastica,
  // solved exactly as without this feature.
  std::vector<CablePin> pins;        ///< pairwise disjoint (distance of axes > sum of radii + 2 cable_radius)
  double cable_radius = 0.0;         ///< m, >= 0: the centreline keeps pin radius + this from a pin's axis
  double pin_friction = 0.0;         ///< Coulomb coefficient at the pins, >= 0 (0: frictionless)
  double friction_slip = 1e-5;       ///< m, > 0: regularisation of Coulomb's law (slip below this is elastic)
  double max_length = 0.0;           ///< m: longest active length the open jaw can feed in (the cable's total
                                     ///< length); 0: = length (no reserve behind the left gripper)  /// Returns false and sets *why (naming the member and value) if a member is out of range.
  bool IsValid(std::string* why) const;
};

enum class SolveStatus {
  kConverged,     ///< KKT conditions met to tolerance; state updated
  kInfeasible,    ///< the ends are farther apart than (1 - margin) L, or a pose is non-finite
  kNotConverged,  ///< Newton did not converge within max_iterations; state unchanged
};
const char* to_string(SolveStatus status);

struct SolveReport {
  SolveStatus status = SolveStatus::kNotConverged;
  int iterations = 0;               ///< Newton iterations (summed over continuation steps)
  double constraint_residual = 0.0; ///< m, |c|_inf at the returned state
  double energy = 0.0;              ///< J, bending energy U_h
  bool stable = false;              ///< reduced Hessian positive definite without shift (strict local minimum)
  std::string message;              ///< why, when status != kConverged
  bool ok() const { return status == SolveStatus::kConverged; }
};

/// True if the chord |p2 - p1| < (1 - margin) L and every value is finite; else sets *why.
bool ends_feasible(const CableOptions& options, const GripperPose& left, const GripperPose& right, std::string* why);

/// The cable's contact with one pin (PlanarCable::pin_states), from the active constraints.
struct PinState {
  bool touching = false;     ///< at least one node on the pin
  int side = 0;              ///< +1: the cable turns anticlockwise around the pin walking from the left end
                             ///< (pin on its left), -1 clockwise, 0 not touching
  double wrap_angle = 0.0;   ///< rad >= 0: turning of the tangent across the contact (segment entering
                             ///< the first contact node to the one leaving the last); ~0 for a point contact
  double arc_start = 0.0;    ///< m, arc length from the left end of the first contact node
  double arc_end = 0.0;      ///< m, ... of the last contact node
  int nodes = 0;             ///< nodes in contact
  double normal_force = 0.0; ///< N, sum of the pin's normal reactions on the cable
};
class PlanarCable {
 public:
  /// Throws std::invalid_argument (with CableOptions::IsValid's message) on bad options.
  /// The cable has no shape until a solve_from_scratch (or solve) succeeds.
  explicit PlanarCable(const CableOptions& options);

  /// Cold start: solves for ends (left, right) from nothing, by continuation from a circular
  /// arc through the two positions (an exact solution) to the requested end angles, in steps
  /// of at most 10 deg. Among the two arcs (bulging either way) the one needing the smaller
  /// total rotation is used. On failure the state is unchanged.
  SolveReport solve_from_scratch(const GripperPose& left, const GripperPose& right);

  /// Warm start: Newton from the current shape to the ends (left, right). Meant for small
  /// motions (one bench step). Precondition: has_shape(), else returns kNotConverged.
  /// On failure the state (shape and ends) is unchanged.
  SolveReport solve(const GripperPose& left, const GripperPose& right);

  /// Continuation: moves the ends linearly from the current ones to (left, right) in
  /// `substeps` equal steps (each a warm-start solve), bisecting a failed step up to
  /// 6 times. All-or-nothing: on failure the state is unchanged. substeps >= 1.
  SolveReport move_to(const GripperPose& left, const GripperPose& right, int substeps);

  /// The left gripper's jaw (F). Closed (default): the cable is clamped. Open: F keeps its
  /// pose (position and tangent) but the cable slides through it, quasi-statically and rate
  /// independently: after each solve the configurational force at F, T_F = -dU*/dL (N: the
  /// axial tension there plus the bending term EI kappa^2 / 2 of a sliding sleeve), is
  /// compared with the jaw's friction: |T_F| <= jaw_friction: no slip; beyond it the active
  /// length L changes (T_F > 0: cable drawn in, L grows up to max_length; < 0: pushed out)
  /// until |T_F| = jaw_friction. Throws std::invalid_argument if jaw_friction < 0 or not finite.
  void set_left_jaw(bool closed, double jaw_friction = 0.0);
  bool left_jaw_closed() const { return jaw_closed_; }
  double jaw_friction() const { return jaw_friction_; }
  /// Current active length between the grippers (m) = options().length.
  double active_length() const { return options_.length; }

  /// Contact state of every pin (options().pins order); all untouched without pins.
  std::vector<PinState> pin_states() const;
  /// Axial force (N, > 0 in tension) in the cable's first segment (at the left gripper) and
  /// last segment (at the right gripper).
  double tension_left() const;
  double tension_right() const;
  /// Configurational force at the left gripper, -dU*/dL (N; see set_left_jaw).
  double sliding_force_left() const;
  /// Smallest distance (m) from a pin's axis to the cable's polyline minus pin radius +
  /// cable_radius (< 0: penetration), over all pins; +inf without pins.
  double min_clearance() const;

  bool has_shape() const { return has_shape_; }
  /// The options; `length` is the current active length (changes while the left jaw slides).
  const CableOptions& options() const { return options_; }
  const GripperPose& left() const { return left_; }
  const GripperPose& right() const { return right_; }
  /// Segment angles phi_j (rad), j = 0..N-1.
  const Eigen::VectorXd& angles() const { return phi_; }
  /// The force (N) the cable exerts on the right gripper, -EI * (multiplier of the position
  /// constraint) = -dU/dp2 at the solution; the left gripper gets the opposite force.
  Eigen::Vector2d end_force() const { return -options_.bending_stiffness * lambda_; }
  /// Bending energy U_h of the current shape (J).
  double energy() const;

  /// N + 1 segment end points p_0 = left position ... p_N (= right position to tolerance), m.
  void nodes(std::vector<Eigen::Vector2d>* out) const;
  /// K >= 2 points equally spaced in arc length from the left end (s = 0) to the right end
  /// (s = L), m. Throws std::invalid_argument if K < 2.
  void sample(int K, std::vector<Eigen::Vector2d>* out) const;

 private:
  /// A node held off a pin: node index (1..N-1), pin index, multiplier (normal force / EI).
  struct ActiveContact {
    int node = 0;
    int pin = 0;
    double mu = 0.0;
  };
  /// Lagged Coulomb friction at one contact node over one step (planar_cable_contact.cpp).
  struct FrictionItem {
    int node = 0;
    Eigen::Vector2d q0, tau0;  ///< m: where the material point was at the step's start; pin tangent there
    double coef = 0.0;         ///< mu * normal force of the step's start / EI
  };
  /// Everything a solve changes (all-or-nothing updates).
  struct State {
    Eigen::VectorXd phi;
    Eigen::Vector2d lambda = Eigen::Vector2d::Zero();
    std::vector<ActiveContact> active;
    std::vector<FrictionItem> friction;  ///< of the last solve (forces in the report)
    double length = 0.0;
    GripperPose left, right;
  };
  bool plain() const { return options_.pins.empty() && jaw_closed_; }
  State state() const;
  void set_state(const State& s);
  /// One warm-started equilibrium at (left, right): the plain Newton without pins and with F
  /// closed, else the contact Newton and the jaw's slip. *s is updated only on success.
  SolveReport equilibrium(const GripperPose& left, const GripperPose& right, State* s) const;
  SolveReport cold_start(const GripperPose& left, const GripperPose& right);
  SolveReport contact_equilibrium(const GripperPose& left, const GripperPose& right, State* s) const;
  /// The contact Newton at active length `length` (fixed), or with the length free (free_length:
  /// start there, the work term pull * L added to the energy, pull = +-jaw friction, so the
  /// solution has T_F = pull). `from`: the step's start (friction's material points).
  SolveReport contact_newton(const GripperPose& left, const GripperPose& right, double length, bool free_length,
                             double pull, const State& from, State* s) const;
  /// -dU*/dL at a solved state (N).
  double sliding_force(const State& s) const;
  std::vector<FrictionItem> friction_items(const State& from, double new_length) const;
  SolveReport newton(const GripperPose& left, const GripperPose& right, Eigen::VectorXd* phi,
                     Eigen::Vector2d* lambda) const;
  void constraint(const Eigen::VectorXd& phi, double dx, double dy, Eigen::Vector2d* c) const;
  double reduced_energy(const Eigen::VectorXd& phi, double t1, double t2) const;  // U_h / EI

  CableOptions options_;
  double h_ = 0.0;
  bool has_shape_ = false;
  GripperPose left_, right_;
  Eigen::VectorXd phi_;
  Eigen::Vector2d lambda_ = Eigen::Vector2d::Zero();
  std::vector<ActiveContact> active_;
  std::vector<FrictionItem> friction_;
  bool jaw_closed_ = true;
  double jaw_friction_ = 0.0;
  mutable int last_slide_ = 0;  // direction of the open jaw's last slip (+1 drawn in, -1 pushed out, 0 stuck)
};

}  // namespace pliant::cable
