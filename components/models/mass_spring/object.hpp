#pragma once
// A soft object on a table, as the internal-point bench and the planner build it: a ring mesh
// of a circle or ellipse, uniform nodal mass, Voigt elements with optional multiplicative
// log-normal parameter scatter (heterogeneity / parameter uncertainty), and the table's
// visco-elastic support (NetworkOptions::ground_*). Defaults: seed 000 ch. V (m = 0.006 kg,
// k = 10 N/m, c = 5 N*s/m), 8 cm disc (ch. III object size; ch. V does not give one).

#include <cstdint>
#include <string>
#include <vector>

#include "models/mass_spring/network.hpp"

namespace pliant::mass_spring {

struct ObjectOptions {
  std::string shape = "circle";   // circle | ellipse
  double radius = 0.04;           // m (circle)
  double semi_axes[2] = {0.05, 0.032};  // m (ellipse, x and y)
  std::vector<int> rings = {8, 16, 24, 32};
  double node_mass = 0.006;       // kg
  double stiffness = 10.0;        // N/m, element k
  double damping = 5.0;           // N*s/m, element c
  double ground_stiffness = 0.1;  // N/m per node, elastic tie to the table (README.md)
  double ground_damping = 0.4;    // N*s/m per node, table drag (README.md)
  double parameter_scatter = 0.0; // relative SD of the per-element k, c (log-normal), >= 0
  /// Relative SD of each node's table tie and drag (independent log-normal factors, mean 1),
  /// in [0, 1): an uneven table contact. The planner's model leaves it 0 (nominal support).
  double ground_scatter = 0.0;
  /// Relative SD of the specimen's size (one log-normal factor, mean 1, per semi-axis; the
  /// circle's radius uses the first), in [0, 0.2]: the object is not its drawing.
  double size_scatter = 0.0;
  std::uint64_t seed = 1;  // all scatter draws (element draws come first, as before)
  Integrator integrator = Integrator::kBackwardEuler;
  bool IsValid(std::string* why = nullptr) const;
};

/// The specimen's boundary: the nominal shape scaled by the size_scatter draws of `seed`.
Boundary make_boundary(const ObjectOptions& o);
/// Throws std::invalid_argument for invalid options.
Network make_object(const ObjectOptions& o);

}  // namespace pliant::mass_spring
