#include "models/fem/material_record.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>

namespace pliant::fem {
namespace {

std::string temp_path(const char* name) { return std::string(::testing::TempDir()) + name; }

TEST(MaterialRecord, RoundTrip) {
  MaterialRecord r;
  r.youngs_modulus = 7012.25;
  r.youngs_modulus_se = 41.5;
  r.poisson_ratio = 0.15;
  r.density = 26;
  r.residual = 0.0123;
  r.probes = 4;
  r.object = "bar";
  r.estimator_gravity = {0.0, 0.0, -9.81};
  const std::string p = temp_path("pliant_material_record_rt.txt");
  write_material_record(p, r);
  const MaterialRecord q = read_material_record(p);
  EXPECT_DOUBLE_EQ(q.youngs_modulus, 7012.25);
  EXPECT_DOUBLE_EQ(q.youngs_modulus_se, 41.5);
  EXPECT_DOUBLE_EQ(q.poisson_ratio, 0.15);
  EXPECT_DOUBLE_EQ(q.density, 26);
  EXPECT_EQ(q.probes, 4);
  EXPECT_EQ(q.object, "bar");
  EXPECT_DOUBLE_EQ(q.estimator_gravity[2], -9.81);
  EXPECT_DOUBLE_EQ(q.estimator_gravity[0], 0.0);
  EXPECT_FALSE(q.has_pad_force_correction);  // absent: none
  r.has_pad_force_correction = true;
  r.pad_force_correction = {1.061, -0.066, -0.2495, -0.0137, 1.326, 0.0887, -0.0199, 0.0833, 1.213};
  write_material_record(p, r);
  const MaterialRecord c = read_material_record(p);
  EXPECT_TRUE(c.has_pad_force_correction);
  for (int i = 0; i < 9; ++i) EXPECT_DOUBLE_EQ(c.pad_force_correction[i], r.pad_force_correction[i]) << i;
  std::remove(p.c_str());
}

TEST(MaterialRecord, BadFilesNameWhatAndWhere) {
  EXPECT_THROW(read_material_record(temp_path("pliant_no_such_record.txt")), std::runtime_error);
  const std::string p = temp_path("pliant_material_record_bad.txt");
  auto expect_error = [&](const std::string& text, const std::string& fragment) {
    std::ofstream(p) << text;
    try {
      read_material_record(p);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  expect_error("youngs_modulus_pa abc\n", ":1: youngs_modulus_pa");
  expect_error("poisson_ratio 0.15\ndensity 26\nyoungs_modulus_pa -3\n", ":3: youngs_modulus_pa must be > 0");
  expect_error("youngs_modulus_pa 9000\npoisson_ratio 0.7\n", ":2: poisson_ratio");
  expect_error("youngs_modulus_pa 9000\npoisson_ratio 0.15\n", "needs youngs_modulus_pa, poisson_ratio and density");
  expect_error("youngs_modulus_pa 9000 12\n", "trailing");
  expect_error("estimator_gravity 0 -9.81\n", ":1: estimator_gravity: needs 3");
  expect_error("density 26\npad_force_correction 1 0 0 0 1 0 0 0\n", ":2: pad_force_correction: needs 9");
  expect_error("pad_force_correction 1 0 0 0 -1 0 0 0 1\n", ":1: pad_force_correction: diagonal");
  std::remove(p.c_str());
}

}  // namespace
}  // namespace pliant::fem
