#include "models/fem/tet_mesh.hpp"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <algorithm>

#include <cstdio>
#include <fstream>
#include <set>
#include <string>
#include <unistd.h>

namespace pliant::fem {
namespace {

std::string temp_prefix(const std::string& tag) {
  return "/tmp/pliant_fem_mesh_test_" + std::to_string(::getpid()) + "_" + tag;
}

TEST(BoxMesh, CountsVolumeAndOrientation) {
  const TetMesh m = make_box_mesh({1.0, 2.0, 3.0}, {3, 4, 5});
  EXPECT_EQ(m.node_count(), 60);
  EXPECT_EQ(m.tet_count(), 6 * 2 * 3 * 4);
  EXPECT_NO_THROW(m.validate());
  EXPECT_NEAR(m.total_volume(), 6.0, 1e-12);
  for (int e = 0; e < m.tet_count(); ++e) EXPECT_GT(m.volume(e), 0.0);
  // Conforming: the boundary is exactly the box surface, 2 triangles per surface cell.
  const auto faces = m.boundary_faces();
  EXPECT_EQ(faces.size(), 2u * (2 * (2 * 3 + 2 * 4 + 3 * 4)));
  // Outward normals: the divergence theorem gives the volume back.
  double v = 0.0;
  for (const auto& f : faces) {
    const Eigen::Vector3d a = m.nodes[f[0]], b = m.nodes[f[1]], c = m.nodes[f[2]];
    v += a.dot((b - a).cross(c - a)) / 6.0;
  }
  EXPECT_NEAR(v, 6.0, 1e-12);
}

TEST(BoxMesh, SeedObjects) {
  const BoxObject bar = make_bar();
  EXPECT_EQ(bar.mesh.node_count(), 207);
  EXPECT_EQ(bar.mesh.tet_count(), 528);
  EXPECT_EQ(bar.fixed_nodes.size(), 9u);
  EXPECT_NEAR(bar.mesh.total_volume(), 0.5 * 0.06 * 0.06, 1e-12);
  const BoxObject block = make_block();
  EXPECT_EQ(block.mesh.node_count(), 360);
  EXPECT_EQ(block.mesh.tet_count(), 1188);
  EXPECT_EQ(block.fixed_nodes.size(), 36u);
  for (const BoxObject* o : {&bar, &block}) {
    const auto& g = o->grasp_nodes;
    const Eigen::Vector3d n =
        (o->mesh.nodes[g[1]] - o->mesh.nodes[g[0]]).cross(o->mesh.nodes[g[2]] - o->mesh.nodes[g[0]]);
    EXPECT_GT(n.normalized().z(), 0.999) << o->name;  // grasp triangle on the top face, outward
    EXPECT_NEAR(o->mesh.nodes[g[0]].z(), o->size.z(), 1e-12);
  }
}

TEST(BoxMesh, RefinementKeepsSelections) {
  const BoxObject coarse = make_bar(1), fine = make_bar(2);
  EXPECT_EQ(fine.mesh.tet_count(), 8 * coarse.mesh.tet_count());
  for (int g = 0; g < 3; ++g)
    EXPECT_LT((fine.mesh.nodes[fine.grasp_nodes[g]] - coarse.mesh.nodes[coarse.grasp_nodes[g]]).norm(), 1e-12);
  EXPECT_EQ(fine.fixed_nodes.size(), 25u);
  EXPECT_THROW(make_bar(0), std::invalid_argument);
  EXPECT_THROW(make_object("sphere"), std::invalid_argument);
}

TEST(TetGen, RoundTripOneBased) {
  const BoxObject bar = make_bar();
  const std::string p = temp_prefix("rt");
  write_tetgen(bar.mesh, p, "test");
  {
    std::ifstream ele(p + ".ele");
    std::string comment, header, first;
    std::getline(ele, comment);
    std::getline(ele, header);
    ele >> first;
    EXPECT_EQ(first, "1");  // 1-based like the seed's meshes
  }
  const BoxObject back = load_object("bar", p);
  ASSERT_EQ(back.mesh.node_count(), bar.mesh.node_count());
  ASSERT_EQ(back.mesh.tets, bar.mesh.tets);
  for (int i = 0; i < bar.mesh.node_count(); ++i) EXPECT_LT((back.mesh.nodes[i] - bar.mesh.nodes[i]).norm(), 1e-9);
  EXPECT_EQ(back.grasp_nodes, bar.grasp_nodes);
  EXPECT_EQ(back.fixed_nodes, bar.fixed_nodes);
  std::remove((p + ".node").c_str());
  std::remove((p + ".ele").c_str());
}

TEST(TetGen, ZeroBasedAttributesAndReorientation) {
  const std::string p = temp_prefix("zb");
  {
    std::ofstream n(p + ".node");
    n << "# comment\n4 3 1 1\n0 0 0 0 7 1\n1 1 0 0 7 1\n2 0 1 0 7 1\n3 0 0 1 7 0  # trailing\n";
    std::ofstream e(p + ".ele");
    e << "1 4 0\n\n0 0 2 1 3\n";  // negatively oriented on purpose
  }
  const TetMesh m = read_tetgen(p);
  ASSERT_EQ(m.tet_count(), 1);
  EXPECT_NEAR(m.volume(0), 1.0 / 6.0, 1e-15);
  EXPECT_EQ(std::set<int>(m.tets[0].begin(), m.tets[0].end()), (std::set<int>{0, 1, 2, 3}));
  std::remove((p + ".node").c_str());
  std::remove((p + ".ele").c_str());
}

TEST(TetGen, MalformedFilesNameFileAndLine) {
  const std::string p = temp_prefix("bad");
  const auto expect_error = [&](const std::string& node, const std::string& ele, const std::string& needle) {
    std::ofstream(p + ".node") << node;
    std::ofstream(p + ".ele") << ele;
    try {
      read_tetgen(p);
      ADD_FAILURE() << "no error for " << needle;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  const std::string good_node = "4 3 0 0\n1 0 0 0\n2 1 0 0\n3 0 1 0\n4 0 0 1\n";
  expect_error("4 3 0 0\n1 0 0 0\n2 1 0 0\n", "1 4 0\n1 1 2 3 4\n", ".node:3: truncated");
  expect_error("4 3 0 0\n1 0 0 0\n2 1 x 0\n3 0 1 0\n4 0 0 1\n", "1 4 0\n1 1 2 3 4\n", ".node:3: expected a finite");
  expect_error(good_node, "1 4 0\n1 1 2 3 5\n", ".ele:2: node index 5 out of range");
  expect_error(good_node, "1 10 0\n1 1 2 3 4\n", ".ele:1: bad header");
  expect_error(good_node, "2 4 0\n1 1 2 3 4\n", ".ele:2: truncated");
  std::ofstream(p + ".node") << good_node;
  std::ofstream(p + ".ele") << "1 4 0\n1 1 2 3 3\n";
  EXPECT_THROW(read_tetgen(p), std::invalid_argument);  // repeated node
  std::remove((p + ".node").c_str());
  std::remove((p + ".ele").c_str());
  EXPECT_THROW(read_tetgen("/nonexistent/pliant"), std::runtime_error);
}

TEST(TetGen, ShippedMeshesAreTheGeneratorsOutput) {
  for (const std::string name : {"bar", "block"}) {
    const BoxObject shipped = load_object(name, shipped_mesh_dir() + "/" + name);
    const BoxObject made = make_object(name, 1);
    ASSERT_EQ(shipped.mesh.tets, made.mesh.tets) << name;
    for (int i = 0; i < made.mesh.node_count(); ++i)
      ASSERT_LT((shipped.mesh.nodes[i] - made.mesh.nodes[i]).norm(), 1e-8) << name;
  }
}

TEST(GraspPad, TheRectangleTheContactTriangleSpans) {
  for (int r : {1, 2}) {
    const BoxObject bar = make_bar(r);
    const std::vector<int> pad = grasp_pad(bar);
    EXPECT_EQ(pad.size(), static_cast<size_t>((r + 1) * (r + 1))) << "refine " << r;
    for (int g : bar.grasp_nodes) EXPECT_NE(std::find(pad.begin(), pad.end(), g), pad.end());
    for (int i : pad) EXPECT_NEAR(bar.mesh.nodes[i].z(), 0.06, 1e-12);
  }
  EXPECT_EQ(grasp_pad(make_block(1)).size(), 4u);
}

}  // namespace
}  // namespace pliant::fem
