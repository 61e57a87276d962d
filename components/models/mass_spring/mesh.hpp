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

/// How the band between two neighbouring rings is cut into triangles. Both walk the two rings
/// anticlockwise from angle 0 and give each ring edge, in turn, one triangle whose apex is the
/// other ring's current node; they differ in the order of the edges (README.md, "Mesh topology").
enum class RingTriangulation {
  /// Edges taken by their end angle, the outer one first on a tie. Chiral: the diagonals lean
  /// one way (an inner node of a 1:2 band is joined to three outer nodes, all anticlockwise of
  /// it), so no radial line is a mirror axis. The default (the internal-point benches' meshes).
  kZipper,
  /// Edges taken by their mid angle: the angular order of the midpoints reverses under
  /// theta -> -theta, so the mesh is mirror symmetric about theta = 0 (and, by the rings'
  /// rotational symmetry, about every radial line that maps each ring onto itself and carries
  /// no tie). A tie (an inner and an outer edge with the same mid angle: a quad symmetric about
  /// its own mid line, no triangle pair is) is cut alternately, the outer edge first on the
  /// band's even ties: neighbouring tie quads are then mirror images about the radial line
  /// between them (exact for an even number of ties per band).
  kMirror,
};

/// Ring mesh of `boundary` with ring_nodes[k] nodes on ring k+1. Throws std::invalid_argument
/// when ring_nodes is empty or a ring has fewer than 3 nodes or fewer than the ring inside it.
Mesh make_ring_mesh(const Boundary& boundary, const std::vector<int>& ring_nodes,
                    RingTriangulation triangulation = RingTriangulation::kZipper);

/// The mesh's handedness about the radial line at polar angle `axis` (rad): the number of
/// elements whose mirror image in that line is not an element (an end without a node at its
/// mirror position, within `tolerance` m, counts as unmatched). 0: the line is a mirror axis.
int mirror_unmatched_elements(const Mesh& mesh, double axis, double tolerance = 1e-9);

/// Ring counts k * sectors for k = 1..rings (rings >= 1, sectors >= 3).
std::vector<int> uniform_rings(int rings, int sectors);

/// Reference position of a material point on a mesh (m).
Eigen::Vector2d reference_position(const Mesh& mesh, const MaterialPoint& p);

}  // namespace pliant::mass_spring
