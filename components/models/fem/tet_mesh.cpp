#include "models/fem/tet_mesh.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>

#ifndef PLIANT_FEM_MESH_DIR
#define PLIANT_FEM_MESH_DIR ""
#endif

namespace pliant::fem {

namespace {

double signed_volume(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                     const Eigen::Vector3d& d) {
  return (b - a).dot((c - a).cross(d - a)) / 6.0;
}

// Line reader for TetGen files: skips blank lines and '#' comments, tracks line numbers.
class TokenLines {
 public:
  explicit TokenLines(const std::string& path) : path_(path), in_(path) {
    if (!in_) throw std::runtime_error("cannot open " + path);
  }
  // Next non-empty line's tokens; false at end of file.
  bool next(std::vector<std::string>& tokens) {
    std::string line;
    while (std::getline(in_, line)) {
      ++line_no_;
      const auto hash = line.find('#');
      if (hash != std::string::npos) line.resize(hash);
      std::istringstream ss(line);
      tokens.clear();
      std::string t;
      while (ss >> t) tokens.push_back(t);
      if (!tokens.empty()) return true;
    }
    return false;
  }
  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error(path_ + ":" + std::to_string(line_no_) + ": " + what);
  }
  long integer(const std::string& t) const {
    char* end = nullptr;
    const long v = std::strtol(t.c_str(), &end, 10);
    if (end == t.c_str() || *end != '\0') fail("expected an integer, got '" + t + "'");
    return v;
  }
  double real(const std::string& t) const {
    char* end = nullptr;
    const double v = std::strtod(t.c_str(), &end);
    if (end == t.c_str() || *end != '\0' || !std::isfinite(v)) fail("expected a finite number, got '" + t + "'");
    return v;
  }

 private:
  std::string path_;
  std::ifstream in_;
  int line_no_ = 0;
};

}  // namespace

double TetMesh::volume(int e) const {
  const Tet& t = tets.at(e);
  return signed_volume(nodes[t[0]], nodes[t[1]], nodes[t[2]], nodes[t[3]]);
}

double TetMesh::total_volume() const {
  double v = 0.0;
  for (int e = 0; e < tet_count(); ++e) v += volume(e);
  return v;
}

Eigen::Vector3d TetMesh::min_corner() const {
  Eigen::Vector3d m = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  for (const auto& p : nodes) m = m.cwiseMin(p);
  return m;
}

Eigen::Vector3d TetMesh::max_corner() const {
  Eigen::Vector3d m = Eigen::Vector3d::Constant(-std::numeric_limits<double>::infinity());
  for (const auto& p : nodes) m = m.cwiseMax(p);
  return m;
}

void TetMesh::validate() const {
  if (nodes.empty() || tets.empty()) throw std::invalid_argument("tet mesh: no nodes or no tets");
  for (int i = 0; i < node_count(); ++i)
    if (!nodes[i].allFinite()) throw std::invalid_argument("tet mesh: node " + std::to_string(i) + " is not finite");
  const Eigen::Vector3d ext = max_corner() - min_corner();
  const double tiny = 1e-12 * std::max(ext.prod(), 1e-30);
  for (int e = 0; e < tet_count(); ++e) {
    const Tet& t = tets[e];
    for (int a = 0; a < 4; ++a) {
      if (t[a] < 0 || t[a] >= node_count())
        throw std::invalid_argument("tet mesh: tet " + std::to_string(e) + " has node index " + std::to_string(t[a]) +
                                    " outside [0, " + std::to_string(node_count()) + ")");
      for (int b = 0; b < a; ++b)
        if (t[a] == t[b]) throw std::invalid_argument("tet mesh: tet " + std::to_string(e) + " repeats node " + std::to_string(t[a]));
    }
    if (volume(e) <= tiny)
      throw std::invalid_argument("tet mesh: tet " + std::to_string(e) + " has volume " + std::to_string(volume(e)) +
                                  " m^3 (inverted or degenerate)");
  }
}

std::vector<Face> TetMesh::boundary_faces() const {
  // Faces of a positively oriented tet (0,1,2,3) with outward normals.
  static constexpr int kFace[4][3] = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  std::map<std::array<int, 3>, std::pair<Face, int>> count;
  for (const Tet& t : tets) {
    for (const auto& f : kFace) {
      Face face{t[f[0]], t[f[1]], t[f[2]]};
      std::array<int, 3> key = face;
      std::sort(key.begin(), key.end());
      auto [it, inserted] = count.try_emplace(key, face, 0);
      ++it->second.second;
    }
  }
  std::vector<Face> out;
  for (const auto& [key, value] : count)
    if (value.second == 1) out.push_back(value.first);
  return out;
}

std::vector<int> TetMesh::nodes_on_plane(int axis, double value, double tol) const {
  if (axis < 0 || axis > 2) throw std::invalid_argument("nodes_on_plane: axis must be 0, 1 or 2");
  std::vector<int> out;
  for (int i = 0; i < node_count(); ++i)
    if (std::abs(nodes[i](axis) - value) <= tol) out.push_back(i);
  return out;
}

int TetMesh::nearest_node(const Eigen::Vector3d& p) const {
  int best = -1;
  double best_d = std::numeric_limits<double>::infinity();
  for (int i = 0; i < node_count(); ++i) {
    const double d = (nodes[i] - p).squaredNorm();
    if (d < best_d) {
      best_d = d;
      best = i;
    }
  }
  return best;
}

TetMesh read_tetgen(const std::string& prefix) {
  TetMesh mesh;
  std::vector<std::string> tok;
  int base = 0;
  {
    TokenLines in(prefix + ".node");
    if (!in.next(tok)) in.fail("empty file (expected '<points> 3 <attributes> <markers>')");
    const long n = in.integer(tok[0]);
    const long dim = tok.size() > 1 ? in.integer(tok[1]) : 3;
    const long attrs = tok.size() > 2 ? in.integer(tok[2]) : 0;
    const long markers = tok.size() > 3 ? in.integer(tok[3]) : 0;
    if (n <= 0 || dim != 3 || attrs < 0 || markers < 0 || markers > 1)
      in.fail("bad header (expected '<points > 0> 3 <attributes> <0|1>')");
    mesh.nodes.resize(n);
    for (long i = 0; i < n; ++i) {
      if (!in.next(tok)) in.fail("truncated: " + std::to_string(i) + " of " + std::to_string(n) + " points");
      if (static_cast<long>(tok.size()) < 4 + attrs + markers) in.fail("point line needs index x y z");
      const long idx = in.integer(tok[0]);
      if (i == 0) {
        if (idx != 0 && idx != 1) in.fail("first point index must be 0 or 1");
        base = static_cast<int>(idx);
      }
      if (idx != i + base) in.fail("point index " + std::to_string(idx) + " out of sequence");
      mesh.nodes[i] = {in.real(tok[1]), in.real(tok[2]), in.real(tok[3])};
    }
  }
  {
    TokenLines in(prefix + ".ele");
    if (!in.next(tok)) in.fail("empty file (expected '<tets> 4 <attributes>')");
    const long n = in.integer(tok[0]);
    const long per = tok.size() > 1 ? in.integer(tok[1]) : 4;
    if (n <= 0 || per != 4) in.fail("bad header (expected '<tets > 0> 4 <attributes>'; quadratic tets unsupported)");
    mesh.tets.resize(n);
    for (long e = 0; e < n; ++e) {
      if (!in.next(tok)) in.fail("truncated: " + std::to_string(e) + " of " + std::to_string(n) + " tets");
      if (tok.size() < 5) in.fail("tet line needs index n1 n2 n3 n4");
      const long idx = in.integer(tok[0]);
      if (idx != e + base) in.fail("tet index " + std::to_string(idx) + " out of sequence");
      for (int a = 0; a < 4; ++a) {
        const long v = in.integer(tok[1 + a]) - base;
        if (v < 0 || v >= mesh.node_count()) in.fail("node index " + tok[1 + a] + " out of range");
        mesh.tets[e][a] = static_cast<int>(v);
      }
      if (mesh.volume(static_cast<int>(e)) < 0.0) std::swap(mesh.tets[e][2], mesh.tets[e][3]);
    }
  }
  mesh.validate();
  return mesh;
}

void write_tetgen(const TetMesh& mesh, const std::string& prefix, const std::string& comment) {
  mesh.validate();
  {
    std::FILE* f = std::fopen((prefix + ".node").c_str(), "w");
    if (!f) throw std::runtime_error("cannot write " + prefix + ".node");
    if (!comment.empty()) std::fprintf(f, "# %s\n", comment.c_str());
    std::fprintf(f, "%d 3 0 0\n", mesh.node_count());
    for (int i = 0; i < mesh.node_count(); ++i)
      std::fprintf(f, "%d %.9g %.9g %.9g\n", i + 1, mesh.nodes[i].x(), mesh.nodes[i].y(), mesh.nodes[i].z());
    if (std::fclose(f) != 0) throw std::runtime_error("cannot write " + prefix + ".node");
  }
  {
    std::FILE* f = std::fopen((prefix + ".ele").c_str(), "w");
    if (!f) throw std::runtime_error("cannot write " + prefix + ".ele");
    if (!comment.empty()) std::fprintf(f, "# %s\n", comment.c_str());
    std::fprintf(f, "%d 4 0\n", mesh.tet_count());
    for (int e = 0; e < mesh.tet_count(); ++e) {
      const Tet& t = mesh.tets[e];
      std::fprintf(f, "%d %d %d %d %d\n", e + 1, t[0] + 1, t[1] + 1, t[2] + 1, t[3] + 1);
    }
    if (std::fclose(f) != 0) throw std::runtime_error("cannot write " + prefix + ".ele");
  }
}

TetMesh make_box_mesh(const Eigen::Vector3d& size, const std::array<int, 3>& n) {
  for (int a = 0; a < 3; ++a) {
    if (n[a] < 2) throw std::invalid_argument("make_box_mesh: need >= 2 nodes along every axis");
    if (!(size(a) > 0.0) || !std::isfinite(size(a))) throw std::invalid_argument("make_box_mesh: size must be positive");
  }
  TetMesh mesh;
  const auto id = [&](int i, int j, int k) { return i + n[0] * (j + n[1] * k); };
  mesh.nodes.reserve(static_cast<size_t>(n[0]) * n[1] * n[2]);
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i)
        mesh.nodes.emplace_back(size.x() * i / (n[0] - 1), size.y() * j / (n[1] - 1), size.z() * k / (n[2] - 1));
  // Kuhn split: one tet per axis permutation, the path 000 -> +e_p0 -> +e_p1 -> +e_p2 = 111.
  static constexpr int kPerm[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  mesh.tets.reserve(6 * static_cast<size_t>(n[0] - 1) * (n[1] - 1) * (n[2] - 1));
  for (int k = 0; k + 1 < n[2]; ++k)
    for (int j = 0; j + 1 < n[1]; ++j)
      for (int i = 0; i + 1 < n[0]; ++i)
        for (const auto& p : kPerm) {
          std::array<int, 3> g{i, j, k};
          Tet t{};
          t[0] = id(g[0], g[1], g[2]);
          for (int s = 0; s < 3; ++s) {
            ++g[p[s]];
            t[s + 1] = id(g[0], g[1], g[2]);
          }
          if (signed_volume(mesh.nodes[t[0]], mesh.nodes[t[1]], mesh.nodes[t[2]], mesh.nodes[t[3]]) < 0.0)
            std::swap(t[2], t[3]);
          mesh.tets.push_back(t);
        }
  return mesh;
}

namespace {

struct ObjectSpec {
  Eigen::Vector3d size;
  std::array<int, 3> coarse;  // nodes per axis at refine 1
  int fixed_axis;             // the clamped face is {x_axis = 0}
  std::array<Eigen::Vector3d, 3> grasp;
};

ObjectSpec spec_of(const std::string& name) {
  ObjectSpec s;
  if (name == "bar") {
    s.size = {0.50, 0.06, 0.06};
    s.coarse = {23, 3, 3};
    s.fixed_axis = 0;
    const double dx = 0.50 / 22.0, xg = 18 * dx;
    s.grasp = {Eigen::Vector3d(xg, 0.03, 0.06), Eigen::Vector3d(xg + dx, 0.03, 0.06), Eigen::Vector3d(xg, 0.06, 0.06)};
  } else if (name == "block") {
    s.size = {0.06, 0.40, 0.40};
    s.coarse = {3, 12, 10};
    s.fixed_axis = 2;
    const double dy = 0.40 / 11.0;
    s.grasp = {Eigen::Vector3d(0.03, 5 * dy, 0.40), Eigen::Vector3d(0.06, 5 * dy, 0.40),
               Eigen::Vector3d(0.03, 6 * dy, 0.40)};
  } else {
    throw std::invalid_argument("unknown FEM object '" + name + "' (expected bar or block)");
  }
  return s;
}

void select(BoxObject& obj, const ObjectSpec& s) {
  constexpr double kTol = 1e-6;
  obj.fixed_nodes = obj.mesh.nodes_on_plane(s.fixed_axis, 0.0, kTol);
  if (obj.fixed_nodes.empty()) throw std::runtime_error(obj.name + " mesh: no node on its clamped face");
  for (int g = 0; g < 3; ++g) {
    const int i = obj.mesh.nearest_node(s.grasp[g]);
    if ((obj.mesh.nodes[i] - s.grasp[g]).norm() > kTol)
      throw std::runtime_error(obj.name + " mesh: no node at grasp point " + std::to_string(g + 1));
    obj.grasp_nodes[g] = i;
  }
}

}  // namespace

BoxObject make_object(const std::string& name, int refine) {
  if (refine < 1) throw std::invalid_argument("make_object: refine must be >= 1");
  const ObjectSpec s = spec_of(name);
  BoxObject obj;
  obj.name = name;
  obj.size = s.size;
  for (int a = 0; a < 3; ++a) obj.grid[a] = (s.coarse[a] - 1) * refine + 1;
  obj.mesh = make_box_mesh(s.size, obj.grid);
  select(obj, s);
  return obj;
}

BoxObject make_bar(int refine) { return make_object("bar", refine); }
BoxObject make_block(int refine) { return make_object("block", refine); }

BoxObject load_object(const std::string& name, const std::string& prefix) {
  const ObjectSpec s = spec_of(name);
  BoxObject obj;
  obj.name = name;
  obj.size = s.size;
  obj.mesh = read_tetgen(prefix);
  select(obj, s);
  return obj;
}

std::string shipped_mesh_dir() {
  if (const char* env = std::getenv("PLIANT_FEM_MESH_DIR"); env && *env) return env;
  return PLIANT_FEM_MESH_DIR;
}

std::vector<int> grasp_pad(const BoxObject& object) {
  const auto& g = object.grasp_nodes;
  const Eigen::Vector3d a = object.mesh.nodes[g[0]], b = object.mesh.nodes[g[1]], c = object.mesh.nodes[g[2]];
  const Eigen::Vector3d n = (b - a).cross(c - a).normalized();
  const Eigen::Vector3d lo = a.cwiseMin(b).cwiseMin(c), hi = a.cwiseMax(b).cwiseMax(c);
  std::vector<int> pad;
  for (int i = 0; i < object.mesh.node_count(); ++i) {
    const Eigen::Vector3d& p = object.mesh.nodes[i];
    if (std::abs(n.dot(p - a)) > 1e-9) continue;
    if ((p.array() >= lo.array() - 1e-9).all() && (p.array() <= hi.array() + 1e-9).all()) pad.push_back(i);
  }
  return pad;
}

}  // namespace pliant::fem
