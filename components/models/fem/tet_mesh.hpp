#pragma once
// Linear tetrahedral meshes for the blind-FEM bundle (seed 002): the mesh type, TetGen
// .node/.ele I/O, a structured box mesher for the seed's bar and block (Table 1), and the
// selections the estimator and the bench share (clamped face, grasp triangle). Geometry only:
// no material, no physics, so the truth bench and the estimator can both use it on meshes of
// different resolution without sharing a model. Pure Eigen + std, no DDS.
//
// Conventions
//   Node indices are 0-based in memory; TetGen files are written 1-based (the seed's meshes
//   are) and read with either base (the first index in each file decides, as TetGen does).
//   Every tetrahedron is positively oriented: det[x1-x0, x2-x0, x3-x0] > 0.
//   Units: m.
//
// Thread-safety: plain values; the free functions are reentrant.

#include <Eigen/Core>

#include <array>
#include <string>
#include <vector>

namespace pliant::fem {

using Tet = std::array<int, 4>;
using Face = std::array<int, 3>;

struct TetMesh {
  std::vector<Eigen::Vector3d> nodes;  // m, rest positions
  std::vector<Tet> tets;               // positively oriented, 0-based node indices

  int node_count() const { return static_cast<int>(nodes.size()); }
  int tet_count() const { return static_cast<int>(tets.size()); }
  /// Signed volume of tet e (m^3), > 0 for a valid mesh.
  double volume(int e) const;
  double total_volume() const;
  /// Throws std::invalid_argument naming the first offending tet: an index out of range, a
  /// repeated node, or a volume <= 1e-12 * (bounding-box volume).
  void validate() const;
  /// The faces that belong to exactly one tet, oriented with outward normals
  /// ((b-a) x (c-a) points out of the body). Sorted for determinism.
  std::vector<Face> boundary_faces() const;
  /// Nodes with |nodes[i](axis) - value| <= tol, ascending.
  std::vector<int> nodes_on_plane(int axis, double value, double tol = 1e-9) const;
  /// Index of the node nearest to p (the lowest index among ties).
  int nearest_node(const Eigen::Vector3d& p) const;
  Eigen::Vector3d min_corner() const;
  Eigen::Vector3d max_corner() const;
};

/// Reads <prefix>.node and <prefix>.ele (TetGen formats: '#' comments, optional attributes
/// and boundary markers, which are ignored; 4-node tets only). Tets with negative volume are
/// reoriented (TetGen's own output is positive; other generators' may not be). Throws
/// std::runtime_error naming file:line on a malformed or truncated file or an index out of
/// range, and validates the result.
TetMesh read_tetgen(const std::string& prefix);
/// Writes <prefix>.node / <prefix>.ele, 1-based, %.9g coordinates, with a comment line naming
/// `comment` (may be empty). Throws std::runtime_error when a file cannot be written.
void write_tetgen(const TetMesh& mesh, const std::string& prefix, const std::string& comment = "");

/// Structured box mesh: nodes on a regular grid with n[a] >= 2 nodes along axis a over
/// [0, size[a]], every grid cell split into 6 tetrahedra around its main diagonal (Kuhn /
/// Freudenthal split; conforming, no orientation alternation needed, no Steiner points).
/// Node index = i + n0 * (j + n1 * k) for grid indices (i, j, k).
/// Nodes: n0 n1 n2. Tets: 6 (n0-1)(n1-1)(n2-1).
TetMesh make_box_mesh(const Eigen::Vector3d& size, const std::array<int, 3>& n);

/// One of the seed's objects on a box mesh: the mesh, the Dirichlet (fixed) nodes and the
/// three grasp nodes (the contact nodes of the hand, also the pose nodes of eqs. 6-9).
struct BoxObject {
  std::string name;                 // "bar" or "block"
  Eigen::Vector3d size;             // m
  std::array<int, 3> grid{};        // nodes per axis
  TetMesh mesh;
  std::vector<int> fixed_nodes;     // ascending
  std::array<int, 3> grasp_nodes{}; // p1, p2, p3: (p2-p1) x (p3-p1) is the outward normal
};

/// Seed Table 1 objects at resolution `refine` >= 1 (grid spacing divided by refine, so the
/// tet count grows by refine^3: refine 2 gives 8x the elements). Every node of refine 1 is
/// also a node of any refine r at the same position, and the grasp nodes are the same
/// material points at every resolution.
///
/// bar  : 0.50 x 0.06 x 0.06 m (long axis x), grid (22r+1) x (2r+1) x (2r+1); refine 1:
///        207 nodes, 528 tets (seed: 207 / 536). Clamped: the x = 0 face. Grasp triangle on
///        the top face z = 0.06 at x = 0.409 m (the grid line nearest the seed's 0.405 m):
///        p1 = (x_g, 0.03, 0.06), p2 = (x_g + dx, 0.03, 0.06), p3 = (x_g, 0.06, 0.06).
/// block: 0.06 x 0.40 x 0.40 m (height z), grid (2r+1) x (11r+1) x (9r+1); refine 1:
///        360 nodes, 1188 tets (seed: 360 / 1079), 36 bottom nodes (seed: 36). Clamped: the
///        bottom face z = 0. Grasp triangle on the top face z = 0.40 near its centre:
///        p1 = (0.03, y_5, 0.40), p2 = (0.06, y_5, 0.40), p3 = (0.03, y_6, 0.40), y_j = j*0.4/11.
/// Throws std::invalid_argument for refine < 1 or an unknown name.
BoxObject make_bar(int refine = 1);
BoxObject make_block(int refine = 1);
BoxObject make_object(const std::string& name, int refine = 1);

/// The hand's pad on `object`: the nodes within 1e-9 m of the grasp triangle's plane and inside
/// the triangle's axis-aligned bounding box (the rectangle the contact triangle spans on its
/// face; a rigid hand holds all of it). Refine 1: 4 nodes; refine 2: 9. Ascending.
std::vector<int> grasp_pad(const BoxObject& object);

/// Reads a shipped or generated object back: <prefix>.node/.ele plus the selections
/// recomputed from geometry (fixed face and grasp points of `name` at the mesh's own nodes;
/// the nodes must lie within 1e-6 m of the selection planes / points). Throws
/// std::runtime_error when the mesh does not contain the grasp points or a clamped node.
BoxObject load_object(const std::string& name, const std::string& prefix);

/// Directory of the shipped meshes (this folder's data/): $PLIANT_FEM_MESH_DIR if set, else
/// the source tree path compiled in.
std::string shipped_mesh_dir();

}  // namespace pliant::fem
