#pragma once
// Dough bench physics (seed 000 ch. II, simulation set 1): a disc of wheat dough (three-element
// rheological network, models/mass_spring) held at n boundary nodes by n planar two-link arms
// (models/planar_arm) under joint-torque commands, rigidly attached (push and pull). Pure
// Eigen, no DDS. Modelling choices (mesh topology, coupling, integrator): docs/dough.md.
//
// Coupling (eqs. 2.4-2.8): arm i's tip is contact node n_i. In tip form the arm adds its
// Cartesian inertia M_x(q) to the node and the force J^-T tau - h_x(q, q') to it, so the dough
// and the arms are integrated together by the network's implicit (backward Euler) Newton step,
// with M_x and h_x frozen over the step. After the step the joints follow the node (inverse
// kinematics on the arm's elbow branch, q' = J^-1 p'), so the attachment is exact.
//
// Thread-safety: a DoughSim is a plain value; one per thread.

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

#include "models/mass_spring/network.hpp"
#include "models/planar_arm/two_link_arm.hpp"

namespace pliant::hwsim {

/// Three-element material (ch. II; set 1 values from the seed's [98]).
struct DoughMaterial {
  double node_mass = 0.006;  // kg per node
  double k1 = 460.0;         // N/m, Voigt spring
  double c1 = 2452.0;        // N*s/m, Voigt damper
  double c2 = 4904.0;        // N*s/m, series (residual) damper
  double alpha = 0.5;        // Voigt part's share of the rest length
  static DoughMaterial Nominal() { return {}; }
  /// Task 2 of ch. III: m, k1, c1 raised by 25 %, c2 = 9000 N*s/m.
  static DoughMaterial Perturbed() { return {0.006 * 1.25, 460.0 * 1.25, 2452.0 * 1.25, 9000.0, 0.5}; }
};

/// Pick-and-place gripper (seed set 2, docs/dough.md): every finger (arm) pushes its contact
/// with `closing_force` towards the contacts' centroid, and runs on the hand's radial rail
/// through its initial contact, which holds it across the rail (rail_stiffness, rail_damping;
/// explicit over a step). closing_force 0: no gripper (set 1).
struct GripperOptions {
  double closing_force = 0.0;     // N per finger (set 2: M g / (3 mu) = 1.78 N)
  double rail_stiffness = 1000.0; // N/m across the rail
  double rail_damping = 20.0;     // N*s/m across the rail
};

struct DoughSimOptions {
  double radius = 0.04;                     // m, disc radius (diameter 0.08 m)
  /// Nodes per ring, 24 / 48 / 72 at 13.3 / 26.7 / 40 mm: the one ring mesh with 145 masses
  /// whose rings are all spaced alike (3.49 mm between neighbours on every ring) and whose 72
  /// boundary nodes carry 12, 18, 24 and 36 equidistant contacts (docs/dough.md, "The mesh").
  std::vector<int> rings = mass_spring::uniform_rings(3, 24);
  /// How the rings are joined (docs/dough.md, "Mesh handedness"): kZipper leans one way,
  /// kMirror is symmetric about every radial line that maps each ring onto itself.
  mass_spring::RingTriangulation triangulation = mass_spring::RingTriangulation::kZipper;
  DoughMaterial material;
  int arms = 12;                            // n, must divide the boundary node count
  planar_arm::TwoLinkParams link;           // arm links (base pose is set per arm)
  double reach = 0.14;                      // m, base to tip at the start, radially outward
  int elbow = +1;                           // elbow branch (sin q2 sign)
  double max_torque = 5.0;                  // N*m per joint, commands are clamped to it
  double velocity_tolerance = 1e-9;         // m/s, Newton tolerance of the implicit step
  int max_newton_iterations = 20;
  bool chord_newton = true;                 // factorize once per step (NetworkOptions::chord_newton)
  GripperOptions gripper;                   // set 2 only
  bool IsValid(std::string* why = nullptr) const;
};

struct DoughCounters {
  std::uint64_t steps = 0;
  std::uint64_t newton_failures = 0;      // steps whose Newton solve did not converge
  std::uint64_t saturated_commands = 0;   // torque commands clamped to max_torque
  std::uint64_t non_finite_commands = 0;  // torque commands with NaN / inf (treated as 0)
  std::uint64_t ik_failures = 0;          // a node left an arm's workspace (joints kept)
};

class DoughSim {
 public:
  /// Throws std::invalid_argument naming the offending option.
  explicit DoughSim(const DoughSimOptions& options);

  int arms() const { return static_cast<int>(arms_.size()); }
  const planar_arm::TwoLinkParams& arm(int i) const { return arms_.at(i).link; }
  int contact_node(int i) const { return arms_.at(i).node; }
  /// Polar angle of arm i's contact at the start (rad): 2 pi i / n.
  double contact_angle(int i) const { return 2.0 * M_PI * i / arms(); }

  /// Joint torques of arm i (N*m), held until changed: clamped to max_torque, non-finite
  /// entries become 0 (both counted).
  void set_torque(int i, const Eigen::Vector2d& tau);
  void zero_torques();
  /// The arms as built: factors on each arm's link masses (m1, m2 of arm i at 2i, 2i + 1),
  /// finite and > 0. Throws std::invalid_argument.
  void scale_link_masses(const std::vector<double>& factors);

  /// Advances by h > 0 s (one implicit step).
  mass_spring::StepReport step(double h);

  double time() const { return net_.time(); }
  Eigen::Vector2d joint_positions(int i) const { return arms_.at(i).q; }
  Eigen::Vector2d joint_velocities(int i) const { return arms_.at(i).qd; }
  Eigen::Vector2d contact_position(int i) const { return net_.node_position(arms_.at(i).node); }
  /// Force arm i applies to the dough over the last step (N).
  Eigen::Vector2d contact_force(int i) const { return arms_.at(i).force; }
  const Eigen::Vector2d& torque(int i) const { return arms_.at(i).tau; }

  /// Boundary polygon (outer ring, anticlockwise), m.
  std::vector<Eigen::Vector2d> boundary() const;
  /// Area of the boundary polygon (m^2).
  double area() const;
  /// Kinetic energy of dough and arms, and the elastic energy stored in the k1 springs (J).
  double kinetic_energy() const;
  double potential_energy() const { return net_.potential_energy(); }

  const mass_spring::Network& network() const { return net_; }
  mass_spring::Network& network() { return net_; }
  const DoughCounters& counters() const { return counters_; }
  const DoughSimOptions& options() const { return options_; }

 private:
  struct Arm {
    planar_arm::TwoLinkParams link;
    int node = 0;
    Eigen::Vector2d rail_origin = Eigen::Vector2d::Zero();  // initial contact (the gripper's rail)
    Eigen::Vector2d q, qd = Eigen::Vector2d::Zero(), tau = Eigen::Vector2d::Zero(), force = Eigen::Vector2d::Zero();
  };
  DoughSimOptions options_;
  mass_spring::Network net_;
  std::vector<Arm> arms_;
  DoughCounters counters_;
};

/// Distortion of `boundary` from `initial` (same node order): RMS over the nodes of their
/// distance to the initial ones after the best rigid alignment (translation and rotation
/// removed; m). NaN for different or zero sizes. Set 2's shape error.
double shape_distortion(const std::vector<Eigen::Vector2d>& initial, const std::vector<Eigen::Vector2d>& boundary);

/// The dough network alone (no arms), as the bench builds it.
mass_spring::Network make_dough_network(const DoughSimOptions& options);

}  // namespace pliant::hwsim
