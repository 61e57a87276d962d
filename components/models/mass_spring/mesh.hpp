#pragma once
// Ring meshes of star-shaped planar objects for the mass-spring-damper network (seed 000
// ch. II and V). Node 0 is the centre (origin); ring k = 1..R holds ring_nodes[k-1] nodes at
// the fraction k/R of the boundary radius, at polar angles 2 pi j / n_k (j = 0..n_k-1,
// anticlockwise). Neighbouring rings are joined by a "zipper" triangulation (every triangle
// has its vertices on two adjacent rings), the first ring by a fan to the centre. Elements
// are the unique triangle edges, stress-free in the generated configuration. The outer ring
// is the boundary, in anticlockwise order. The text never states its mesh topology
// (digest section 0): this one is documented in README.md.
//
// Thread-safety: a Mesh is a plain value.

#include <Eigen/Core>

#include <array>
#include <vector>

#include "models/mass_spring/boundary.hpp"

namespace pliant::mass_spring {

/// A point attached to the material: sum_k weights[k] * node[nodes[k]] (weights sum to 1,
/// unused slots have weight 0 and node index 0).
struct MaterialPoint {
  std::array<int, 3> nodes{0, 0, 0};
  std::array<double, 3> weights{1.0, 0.0, 0.0};
};

struct Mesh {
  Boundary boundary = Boundary::Circle(1.0);
  std::vector<int> ring_nodes;                   // nodes per ring, inner to outer
  std::vector<Eigen::Vector2d> nodes;            // m, reference (stress-free) positions
  std::vector<std::array<int, 2>> elements;      // node pairs, i < j
  std::vector<std::array<int, 3>> triangles;     // anticlockwise
  std::vector<int> boundary_nodes;               // outer ring, anticlockwise from angle 0

  int node_count() const { return static_cast<int>(nodes.size()); }
  int element_count() const { return static_cast<int>(elements.size()); }
  /// The material point at reference position p (m): barycentric in the containing triangle
  /// (or in the nearest one, clamped, when p lies outside the mesh).
  MaterialPoint locate(const Eigen::Vector2d& p) const;
  /// The material point on the boundary polygon at polar angle theta (rad): linear between
  /// the two outer-ring nodes that bracket theta.
  MaterialPoint boundary_point(double theta) const;
};

/// Ring mesh of `boundary` with ring_nodes[k] nodes on ring k+1. Throws std::invalid_argument
/// when ring_nodes is empty or a ring has fewer than 3 nodes or fewer than the ring inside it.
Mesh make_ring_mesh(const Boundary& boundary, const std::vector<int>& ring_nodes);

/// Ring counts k * sectors for k = 1..rings (rings >= 1, sectors >= 3).
std::vector<int> uniform_rings(int rings, int sectors);

/// Reference position of a material point on a mesh (m).
Eigen::Vector2d reference_position(const Mesh& mesh, const MaterialPoint& p);

}  // namespace pliant::mass_spring
