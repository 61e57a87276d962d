#include "estimation/material_fit/press_fit.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>

namespace pliant::material_fit {
namespace {

// The seed's protocol (0 -> 36 -> 4 -> 44 mm) on a synthetic cube of edge a whose stress is
// E_load eps while compressing and, on release, drops with E_unload from the top (a hysteretic
// Prandtl-like loop); reloading follows E_load from where release stopped.
std::vector<PressPoint> synthetic(double a, double E_load, double E_unload) {
  std::vector<PressPoint> c;
  const double A = a * a;
  double s = 0.0;  // nominal stress
  double d = 0.0;
  const double step = 1e-4;
  auto go = [&](double target, double E) {
    while (std::abs(target - d) > 1e-12) {
      const double move = std::min(step, std::abs(target - d)) * (target > d ? 1 : -1);
      d += move;
      s += E * move / a;
      c.push_back({d, s * A});
    }
  };
  c.push_back({0, 0});
  go(0.036, E_load);
  go(0.004, E_unload);
  go(0.044, E_load);
  return c;
}

TEST(PressFit, ReadsTheModuliOfTheSeedsProtocol) {
  const auto c = synthetic(0.1, 9000.0, 20000.0);
  const PressModuli m = press_moduli(c, 0.1);
  std::printf("%s\n", m.report.c_str());
  EXPECT_EQ(m.branches, 3);
  EXPECT_NEAR(m.load, 9000.0, 1e-6 * 9000.0);
  EXPECT_NEAR(m.unload, 20000.0, 1e-6 * 20000.0);
  EXPECT_NEAR(m.reload, 9000.0, 1e-6 * 9000.0);
  EXPECT_NEAR(m.secant, 9000.0, 1e-6 * 9000.0);
  EXPECT_DOUBLE_EQ(m.min, m.load);
  EXPECT_DOUBLE_EQ(m.max, m.unload);
}

TEST(PressFit, NoiseAndNaNAreToleratedAndBadInputNamed) {
  auto c = synthetic(0.1, 9000.0, 9000.0);
  unsigned x = 7;
  for (auto& p : c) {  // 2 mN load-cell noise (deterministic LCG)
    x = x * 1103515245u + 12345u;
    p.force += 0.002 * ((x >> 8) / double(1u << 24) - 0.5) * 3.46;
  }
  c.insert(c.begin() + 5, PressPoint{std::nan(""), 1.0});
  const PressModuli m = press_moduli(c, 0.1);
  EXPECT_NEAR(m.load / 9000.0, 1.0, 0.03);
  EXPECT_EQ(m.branches, 3);
  EXPECT_THROW(press_moduli(c, 0.0), std::invalid_argument);
  EXPECT_THROW(press_moduli({{0, 0}, {0.001, 0.1}}, 0.1), std::invalid_argument);
  const std::string p = std::string(::testing::TempDir()) + "pliant_press_bad.csv";
  std::ofstream(p) << "t_s,displacement_m,force_n\n0,0,0\n0.1,abc,0.2\n";
  try {
    read_press_csv(p);
    ADD_FAILURE() << "accepted a bad number";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(":3: not a number"), std::string::npos) << e.what();
  }
  std::ofstream(p) << "# comment\nt_s,displacement_m,force_n\n0,0,0\n0.1,0.001,0.2\n";
  EXPECT_EQ(read_press_csv(p).size(), 2u);
  std::remove(p.c_str());
}

}  // namespace
}  // namespace pliant::material_fit
