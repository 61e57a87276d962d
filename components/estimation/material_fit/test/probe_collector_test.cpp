#include "estimation/material_fit/probe_collector.hpp"

#include <gtest/gtest.h>

namespace pliant::material_fit {
namespace {

TEST(ProbeCollector, RestThenProbesFromStillWindows) {
  ProbeCollector c;
  const Eigen::Vector3d rest_f(0.1, 0.0, 0.3);  // tare offset
  const auto hold = [&](double& t, const Eigen::Vector3d& p, const Eigen::Vector3d& f) {
    for (int k = 0; k < 1000; ++k, t += 0.002) c.add(t, p, f + rest_f);  // 2 s at 500 Hz
  };
  double t = 0.0;
  hold(t, {0.4, 0.03, 0.06}, {0, 0, 0});
  EXPECT_TRUE(c.has_rest());
  for (int k = 0; k < 100; ++k, t += 0.002) c.add(t, Eigen::Vector3d(0.4 + k * 4e-5, 0.03, 0.06), {0.2, 0, 0});  // moving
  hold(t, {0.404, 0.03, 0.06}, {0.3, 0.0, -0.01});
  hold(t, {0.4045, 0.03, 0.06}, {0.5, 0.0, 0.0});  // moved < min_move: no probe
  c.add(t, Eigen::Vector3d(std::nan(""), 0, 0), {0, 0, 0});
  ASSERT_EQ(c.probes().size(), 1u);
  EXPECT_LT((c.probes()[0].displacement - Eigen::Vector3d(0.004, 0, 0)).norm(), 1e-12);
  EXPECT_LT((c.probes()[0].force - Eigen::Vector3d(0.3, 0.0, -0.01)).norm(), 1e-12);
  EXPECT_EQ(c.dropped(), 1);
}

}  // namespace
}  // namespace pliant::material_fit
