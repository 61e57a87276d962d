#include "models/mass_spring/mesh.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>
#include <string>

namespace pliant::mass_spring {

namespace {
constexpr double kTwoPi = 2.0 * M_PI;
double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

// Barycentric coordinates of p in triangle (a, b, c).
Eigen::Vector3d barycentric(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                            const Eigen::Vector2d& c) {
  const double area = cross(b - a, c - a);
  const double wa = cross(b - p, c - p) / area;
  const double wb = cross(c - p, a - p) / area;
  return Eigen::Vector3d(wa, wb, 1.0 - wa - wb);
}
}  // namespace

std::vector<int> uniform_rings(int rings, int sectors) {
  if (rings < 1 || sectors < 3) throw std::invalid_argument("uniform_rings: needs rings >= 1 and sectors >= 3");
  std::vector<int> r;
  for (int k = 1; k <= rings; ++k) r.push_back(k * sectors);
  return r;
}

Mesh make_ring_mesh(const Boundary& boundary, const std::vector<int>& ring_nodes, RingTriangulation triangulation) {
  if (ring_nodes.empty()) throw std::invalid_argument("make_ring_mesh: ring_nodes is empty");
  for (std::size_t k = 0; k < ring_nodes.size(); ++k) {
    if (ring_nodes[k] < 3)
      throw std::invalid_argument("make_ring_mesh: ring " + std::to_string(k + 1) + " has fewer than 3 nodes");
    if (k > 0 && ring_nodes[k] < ring_nodes[k - 1])
      throw std::invalid_argument("make_ring_mesh: ring " + std::to_string(k + 1) + " has fewer nodes than ring " +
                                  std::to_string(k));
  }
  Mesh m;
  m.boundary = boundary;
  m.ring_nodes = ring_nodes;
  const int R = static_cast<int>(ring_nodes.size());
  m.nodes.emplace_back(0.0, 0.0);
  std::vector<int> first(R);
  for (int k = 0; k < R; ++k) {
    first[k] = static_cast<int>(m.nodes.size());
    const double frac = static_cast<double>(k + 1) / R;
    for (int j = 0; j < ring_nodes[k]; ++j) m.nodes.push_back(frac * boundary.point(kTwoPi * j / ring_nodes[k]));
  }
  // Fan: centre to ring 1.
  for (int j = 0; j < ring_nodes[0]; ++j)
    m.triangles.push_back({0, first[0] + j, first[0] + (j + 1) % ring_nodes[0]});
  // Zipper between ring k (inner, n nodes) and ring k+1 (outer, n' nodes).
  for (int k = 0; k + 1 < R; ++k) {
    const int n = ring_nodes[k], no = ring_nodes[k + 1];
    int i = 0, o = 0;  // advanced counts on the inner / outer ring
    int ties = 0;      // kMirror: equal mid angles met so far in this band
    while (i < n || o < no) {
      const int a = first[k] + i % n, b = first[k + 1] + o % no;
      bool outer_first;
      if (triangulation == RingTriangulation::kZipper) {
        const double ti = static_cast<double>(i + 1) / n, to = static_cast<double>(o + 1) / no;
        outer_first = to <= ti;
      } else {
        // Mid angles (2o + 1) / (2 no) against (2i + 1) / (2 n), compared exactly in integers.
        const long lo = (2L * o + 1) * n, li = (2L * i + 1) * no;
        outer_first = lo < li || (lo == li && ties++ % 2 == 0);
      }
      if (o < no && (i >= n || outer_first)) {
        m.triangles.push_back({a, b, first[k + 1] + (o + 1) % no});
        ++o;
      } else {
        m.triangles.push_back({a, b, first[k] + (i + 1) % n});
        ++i;
      }
    }
  }
  // Orient anticlockwise and collect the unique edges.
  std::set<std::pair<int, int>> edges;
  for (auto& t : m.triangles) {
    if (cross(m.nodes[t[1]] - m.nodes[t[0]], m.nodes[t[2]] - m.nodes[t[0]]) < 0) std::swap(t[1], t[2]);
    for (int e = 0; e < 3; ++e) {
      const int p = t[e], q = t[(e + 1) % 3];
      edges.insert({std::min(p, q), std::max(p, q)});
    }
  }
  for (const auto& [p, q] : edges) m.elements.push_back({p, q});
  for (int j = 0; j < ring_nodes[R - 1]; ++j) m.boundary_nodes.push_back(first[R - 1] + j);
  return m;
}

int mirror_unmatched_elements(const Mesh& mesh, double axis, double tolerance) {
  const Eigen::Vector2d u(std::cos(axis), std::sin(axis));
  // The mirror node of each node (-1: none), by a search over the nodes (meshes of a few
  // hundred nodes; this is a check, not a hot path).
  std::vector<int> image(mesh.nodes.size(), -1);
  for (std::size_t p = 0; p < mesh.nodes.size(); ++p) {
    const Eigen::Vector2d r = 2.0 * mesh.nodes[p].dot(u) * u - mesh.nodes[p];
    for (std::size_t q = 0; q < mesh.nodes.size(); ++q)
      if ((mesh.nodes[q] - r).norm() <= tolerance) {
        image[p] = static_cast<int>(q);
        break;
      }
  }
  std::set<std::pair<int, int>> edges;
  for (const auto& e : mesh.elements) edges.insert({e[0], e[1]});
  int unmatched = 0;
  for (const auto& e : mesh.elements) {
    const int p = image[e[0]], q = image[e[1]];
    if (p < 0 || q < 0 || !edges.count({std::min(p, q), std::max(p, q)})) ++unmatched;
  }
  return unmatched;
}

MaterialPoint Mesh::locate(const Eigen::Vector2d& p) const {
  MaterialPoint best;
  double best_violation = std::numeric_limits<double>::infinity();
  for (const auto& t : triangles) {
    const Eigen::Vector3d w = barycentric(p, nodes[t[0]], nodes[t[1]], nodes[t[2]]);
    const double violation = std::max(0.0, -w.minCoeff());
    if (violation < best_violation) {
      best_violation = violation;
      Eigen::Vector3d c = w.cwiseMax(0.0);
      c /= c.sum();
      best.nodes = {t[0], t[1], t[2]};
      best.weights = {c[0], c[1], c[2]};
      if (violation == 0.0) break;
    }
  }
  return best;
}

MaterialPoint Mesh::boundary_point(double theta) const {
  const int n = static_cast<int>(boundary_nodes.size());
  const double s = wrap_2pi(theta) / kTwoPi * n;
  const int j = std::min(static_cast<int>(std::floor(s)), n - 1);
  const double u = s - j;
  MaterialPoint mp;
  mp.nodes = {boundary_nodes[j], boundary_nodes[(j + 1) % n], 0};
  mp.weights = {1.0 - u, u, 0.0};
  return mp;
}

Eigen::Vector2d reference_position(const Mesh& mesh, const MaterialPoint& p) {
  Eigen::Vector2d r = Eigen::Vector2d::Zero();
  for (int k = 0; k < 3; ++k) r += p.weights[k] * mesh.nodes[p.nodes[k]];
  return r;
}

}  // namespace pliant::mass_spring
