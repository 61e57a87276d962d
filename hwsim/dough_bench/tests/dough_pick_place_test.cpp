// Simulation set 2 in one process (hwsim::run_pick_place, the model of
// deployments/dough_pick_place.xml): the goal (with shape control the final shape
// error at least 5x lower than without) and the grip it must keep (no finger pulls). Figures
// measured 2026-12-21 (docs/dough.md, "Area against n, task 2, set 2's grip"); ~1 s wall.
#include <gtest/gtest.h>

#include <cstdio>
#include <stdexcept>

#include "hwsim/dough_bench/dough_pick_place.hpp"

namespace pliant::hwsim {
namespace {

PickPlaceRun run(bool shape_control, double g_observer = 0.0) {
  PickPlaceOptions o;
  o.shape_control = shape_control;
  o.g_observer = g_observer;
  const PickPlaceRun r = run_pick_place(o);
  std::printf("[set 2] shape control %s, G^ %.1f 1/s: shape error %.4f mm (max %.4f), grip %.3f N at the end, %.3f N at least\n",
              shape_control ? "on" : "off", g_observer, r.shape_end_mm, r.shape_max_mm, r.grip_end, r.grip_min);
  return r;
}

TEST(DoughPickPlace, ShapeControlKeepsTheShapeAndTheGrip) {
  const PickPlaceRun off = run(false), on = run(true);
  EXPECT_EQ(on.newton_failures, 0u);
  EXPECT_EQ(on.ik_failures + off.ik_failures, 0u);
  // Off: the closing force alone crushes the disc along the rails (measured 14.06 mm).
  EXPECT_GT(off.shape_end_mm, 13.0);
  EXPECT_NEAR(off.grip_end, 1.78, 0.02);
  // On (PD + Delta v, G^ off): 0.803 mm, 17.5x lower (goal >= 5x); every finger keeps
  // pushing (0.263 N at least, at the end: the dough relaxes under the kept shape).
  EXPECT_LT(on.shape_end_mm, 0.9);
  EXPECT_GT(off.shape_end_mm / on.shape_end_mm, 15.0);
  EXPECT_GT(on.grip_min, 0.22);
}

// Why G^ is off here: the momentum observer cancels the closing force it cannot tell from the
// dough's, and a finger pulls (measured: -0.299 N at worst, -0.040 N at the end).
TEST(DoughPickPlace, GObserverCancelsTheClosingForce) {
  const PickPlaceRun r = run(true, 0.5);
  EXPECT_LT(r.shape_end_mm, 0.05);
  EXPECT_LT(r.grip_min, -0.1);
}

TEST(DoughPickPlace, RefusesABadDuration) {
  PickPlaceOptions o;
  o.duration = 0.0;
  EXPECT_THROW(run_pick_place(o), std::invalid_argument);
}

}  // namespace
}  // namespace pliant::hwsim
