// fem_mesh_gen: writes the seed's bar or block as TetGen .node/.ele (1-based).
//   fem_mesh_gen <bar|block> <refine >= 1> <output prefix>
// The shipped meshes (data/bar.*, data/block.*) are `fem_mesh_gen bar 1 data/bar` etc.;
// benches make finer truth meshes with refine >= 2 (8x the tets per step of 2).
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "models/fem/tet_mesh.hpp"

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: %s <bar|block> <refine >= 1> <output prefix>\n", argv[0]);
    return 2;
  }
  try {
    const int refine = std::atoi(argv[2]);
    const auto obj = pliant::fem::make_object(argv[1], refine);
    const std::string comment = "pliant fem_mesh_gen " + obj.name + " refine " + std::to_string(refine) +
                                " (structured grid, 6 Kuhn tets per cell, m)";
    pliant::fem::write_tetgen(obj.mesh, argv[3], comment);
    std::printf("%s refine %d: %d nodes, %d tets, %zu fixed, grasp %d %d %d (1-based)\n", obj.name.c_str(), refine,
                obj.mesh.node_count(), obj.mesh.tet_count(), obj.fixed_nodes.size(), obj.grasp_nodes[0] + 1,
                obj.grasp_nodes[1] + 1, obj.grasp_nodes[2] + 1);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fem_mesh_gen: %s\n", e.what());
    return 1;
  }
  return 0;
}
