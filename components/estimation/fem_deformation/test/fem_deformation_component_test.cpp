// fem_deformation in-process (runtime::testing::ComponentHarness, DDS domain 91): wrenches in,
// the pose follows the force; invalid / NaN / implausible wrenches are held and counted; a
// calibrated material sample replaces the parameters.
#include "estimation/fem_deformation/fem_deformation_component.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "models/fem/material_record.hpp"
#include "models/fem/tet_mesh.hpp"

#include "pliant/idl/blind_fem_traits.hpp"
#include "pliant/idl/common_traits.hpp"
#include "pliant/runtime/testing.hpp"

namespace pliant::fem {
namespace {

namespace rt = pliant::runtime;
constexpr int kDomain = 91;  // issue 15: 91-93

rt::testing::HarnessOptions options(std::vector<std::pair<std::string, std::string>> params) {
  rt::testing::HarnessOptions o;
  o.name = "fem";
  o.type = "fem_deformation";
  o.domain = kDomain;
  o.params = std::move(params);
  return o;
}

sensing::ContactWrench wrench(double fx, double fz, bool valid = true) {
  sensing::ContactWrench w;
  w.header().frame_id("object");
  w.wrench().force().x(fx);
  w.wrench().force().z(fz);
  w.valid(valid);
  return w;
}

TEST(FemDeformationComponent, PoseFollowsTheForceAndBadSamplesAreHeld) {
  rt::testing::ComponentHarness h(options({{"object", "bar"}, {"publish_every", "5"}, {"youngs_modulus", "9000"}}),
                                  make_fem_deformation);
  h.activate();
  for (int k = 0; k < 10; ++k) h.inject("contact_wrench", wrench(0.0, 0.0));
  auto poses = h.outputs<common::PoseStamped>("pose");
  ASSERT_EQ(poses.size(), 10u);
  const double z0 = poses.back().pose().position().z(), x0 = poses.back().pose().position().x();
  EXPECT_NEAR(z0, 0.06, 1e-9);  // at rest: the grasp triangle's centroid on the top face
  for (int k = 0; k < 20; ++k) h.inject("contact_wrench", wrench(0.0, 0.01));
  poses = h.outputs<common::PoseStamped>("pose");
  const double z1 = poses.back().pose().position().z();
  EXPECT_GT(z1 - z0, 1e-3);  // 10 mN up on the soft bar lifts the grasp by millimetres
  const auto before = poses.back().pose().position();
  for (auto w : {wrench(std::nan(""), 0.0), wrench(0.0, 1e3), wrench(0.0, 0.01, false)}) h.inject("contact_wrench", w);
  poses = h.outputs<common::PoseStamped>("pose");
  EXPECT_EQ(poses.size(), 30u);  // nothing stepped
  EXPECT_EQ(poses.back().pose().position().z(), before.z());
  for (int k = 0; k < 5; ++k) h.inject("contact_wrench", wrench(0.0, 0.01));  // the mesh goes out every 5th
  const auto meshes = h.outputs<estimation::FemMeshState>("mesh");
  ASSERT_FALSE(meshes.empty());
  EXPECT_EQ(meshes.back().node_count(), 207u);
  EXPECT_EQ(meshes.back().positions().size(), 3u * 207u);
  EXPECT_EQ(meshes.back().held(), 3u);
  EXPECT_EQ(meshes.back().steps(), 35u);
  EXPECT_NEAR(poses.back().pose().position().x(), x0, 0.01);
}

TEST(FemDeformationComponent, NonPhysicalStepIsRefusedFlaggedAndTheLastGoodStateHeld) {
  // max_displacement 3 mm: a force that carries the grasp further is a non-physical estimate
  // here (the check of inverted elements and of a residual the model cannot carry: rigid_grasp_test).
  rt::testing::ComponentHarness h(
      options({{"object", "bar"}, {"publish_every", "1000"}, {"youngs_modulus", "9000"}, {"max_displacement", "0.003"}}),
      make_fem_deformation);
  h.activate();
  int k = 0;
  for (; k < 200 && h.outputs<estimation::FemMeshState>("mesh").empty(); ++k) h.inject("contact_wrench", wrench(0.0, 0.05));
  auto meshes = h.outputs<estimation::FemMeshState>("mesh");
  ASSERT_EQ(meshes.size(), 1u) << "no step refused in 200 samples";  // published at once, not every 1000th
  EXPECT_FALSE(meshes.back().healthy());
  EXPECT_EQ(meshes.back().nonphysical(), 1u);
  const std::size_t poses = h.outputs<common::PoseStamped>("pose").size();
  EXPECT_EQ(poses, static_cast<std::size_t>(k - 1));  // the refused step published no pose
  // The held state is the last good one: within max_displacement of the rest.
  const auto& q = meshes.back().positions();
  const int g = make_bar(1).grasp_nodes[0];
  EXPECT_LT(q[3 * g + 2] - make_bar(1).mesh.nodes[g].z(), 0.0031);
  // The force stays: further steps that leave the band are refused and counted (the held state
  // has zero velocity, so a step may stay inside first); no pose beyond max_displacement is published.
  for (int i = 0; i < 20; ++i) h.inject("contact_wrench", wrench(0.0, 0.05));
  meshes = h.outputs<estimation::FemMeshState>("mesh");
  EXPECT_GE(meshes.back().nonphysical(), 5u);
  for (const auto& p : h.outputs<common::PoseStamped>("pose")) EXPECT_LT(p.pose().position().z() - 0.06, 0.0031);
  const std::uint32_t refused = meshes.back().nonphysical();
  // The force released: the estimate is physical again, poses flow, the flag clears.
  for (int i = 0; i < 1000; ++i) h.inject("contact_wrench", wrench(0.0, 0.0));
  meshes = h.outputs<estimation::FemMeshState>("mesh");
  EXPECT_TRUE(meshes.back().healthy());
  EXPECT_EQ(meshes.back().nonphysical(), refused);
  EXPECT_GT(h.outputs<common::PoseStamped>("pose").size(), poses + 900);
}

TEST(FemDeformationComponent, CalibratedMaterialMakesItStiffer) {
  rt::testing::ComponentHarness soft(options({{"youngs_modulus", "9000"}}), make_fem_deformation);
  rt::testing::ComponentHarness hard(options({{"youngs_modulus", "9000"}}), make_fem_deformation);
  soft.activate();
  hard.activate();
  estimation::FemMaterial m;
  m.youngs_modulus(18000.0);
  m.poisson_ratio(0.15);
  m.density(45.0);
  hard.inject("material", m);
  for (int k = 0; k < 20; ++k) {
    soft.inject("contact_wrench", wrench(0.0, -0.01));
    hard.inject("contact_wrench", wrench(0.0, -0.01));
  }
  const double zs = soft.outputs<common::PoseStamped>("pose").back().pose().position().z();
  const double zh = hard.outputs<common::PoseStamped>("pose").back().pose().position().z();
  EXPECT_LT(zs, zh);
  EXPECT_LT(zh, 0.06);
}

TEST(FemDeformationComponent, MaterialFileReplacesTheParametersAndABadOneFailsConfigure) {
  // The calibration's record (foam_calibration.xml): E 18000 from the file beats the 9000 param.
  const std::string path = std::string(::testing::TempDir()) + "pliant_fem_component_material.txt";
  MaterialRecord r;
  r.youngs_modulus = 18000.0;
  r.poisson_ratio = 0.15;
  r.density = 45.0;
  r.object = "bar";
  write_material_record(path, r);
  rt::testing::ComponentHarness filed(options({{"youngs_modulus", "9000"}, {"material_file", path}}), make_fem_deformation);
  rt::testing::ComponentHarness param(options({{"youngs_modulus", "9000"}}), make_fem_deformation);
  filed.activate();
  param.activate();
  for (int k = 0; k < 20; ++k) {
    filed.inject("contact_wrench", wrench(0.0, -0.01));
    param.inject("contact_wrench", wrench(0.0, -0.01));
  }
  const double zf = filed.outputs<common::PoseStamped>("pose").back().pose().position().z();
  const double zp = param.outputs<common::PoseStamped>("pose").back().pose().position().z();
  EXPECT_LT(zp, zf);  // the stiffer record deflects less
  r.object = "block";
  write_material_record(path, r);
  rt::testing::ComponentHarness wrong(options({{"material_file", path}}), make_fem_deformation);
  EXPECT_THROW(wrong.configure(), rt::ConfigureError);
  rt::testing::ComponentHarness missing(options({{"material_file", path + ".none"}}), make_fem_deformation);
  EXPECT_THROW(missing.configure(), rt::ConfigureError);
  std::remove(path.c_str());
}

TEST(FemDeformationComponent, WrenchLoadCarriesTheTorque) {
  // A pure moment about the object's y axis at the grasp (force 0): the seed's load ignores it,
  // the pad load tilts the grasp triangle.
  rt::testing::ComponentHarness seed(options({{"load", "seed"}}), make_fem_deformation);
  rt::testing::ComponentHarness pad(options({{"load", "wrench"}}), make_fem_deformation);
  seed.activate();
  pad.activate();
  sensing::ContactWrench w = wrench(0.0, 0.0);
  w.wrench().torque().y(0.002);
  for (int k = 0; k < 20; ++k) {
    seed.inject("contact_wrench", w);
    pad.inject("contact_wrench", w);
  }
  const auto qs = seed.outputs<common::PoseStamped>("pose").back().pose().orientation();
  const auto qp = pad.outputs<common::PoseStamped>("pose").back().pose().orientation();
  EXPECT_NEAR(std::abs(qs.w()), 1.0, 1e-9);
  EXPECT_LT(std::abs(qp.w()), 1.0 - 1e-6);
}

TEST(FemDeformationComponent, TorqueWeightNeedsTheRigidTaredForceStepAndRefusesANonFiniteTorque) {
  rt::testing::ComponentHarness seed(options({{"torque_weight", "10"}}), make_fem_deformation);
  EXPECT_THROW(seed.configure(), rt::ConfigureError);  // the seed's free grasp has no pad moment
  rt::testing::ComponentHarness untared(options({{"grasp", "rigid"}, {"torque_weight", "10"}}), make_fem_deformation);
  EXPECT_THROW(untared.configure(), rt::ConfigureError);
  rt::testing::ComponentHarness h(options({{"grasp", "rigid"}, {"tare", "first"}, {"torque_weight", "10"},
                                           {"youngs_modulus", "9000"}, {"publish_every", "1"}}),
                                  make_fem_deformation);
  h.activate();
  h.inject("contact_wrench", wrench(0.0, 0.0));  // the tare
  for (int k = 0; k < 30; ++k) h.inject("contact_wrench", wrench(0.0, 0.01));
  auto poses = h.outputs<common::PoseStamped>("pose");
  ASSERT_EQ(poses.size(), 31u);
  EXPECT_GT(poses.back().pose().position().z() - poses.front().pose().position().z(), 1e-3);
  sensing::ContactWrench bad = wrench(0.0, 0.01);
  bad.wrench().torque().y(std::nan(""));
  h.inject("contact_wrench", bad);
  EXPECT_EQ(h.outputs<common::PoseStamped>("pose").size(), 31u);  // refused, no step
  h.inject("contact_wrench", wrench(0.0, 0.01));
  EXPECT_EQ(h.outputs<estimation::FemMeshState>("mesh").back().held(), 1u);  // counted
}

TEST(FemDeformationComponent, MissingMeshFailsConfigure) {
  rt::testing::ComponentHarness h(options({{"mesh_prefix", "/nonexistent/bar"}}), make_fem_deformation);
  EXPECT_THROW(h.configure(), rt::ConfigureError);
}

}  // namespace
}  // namespace pliant::fem
