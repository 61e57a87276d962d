// The shape_servo component in one process (pliant/runtime/testing.hpp): parameters as a
// deployment gives them, samples injected on its ports, the sim clock stepped by the test,
// and the commands and statuses it writes read back. The orchestration's every edge case is in
// servo_orchestrator_test.cpp; this pins the wiring: ports, parameters, the control rate, the
// stop, staleness on the deployment clock and the zero command on deactivation.
#include "actuation/shape_servo/shape_servo_component.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "pliant/idl/dlo_traits.hpp"
#include "pliant/idl/shape_servo_traits.hpp"
#include "pliant/runtime/testing.hpp"

namespace pliant::actuation {
namespace {

namespace rt = pliant::runtime;
using estimation::InteractionMatrix;
using estimation::ShapeFeatures;
using rt::testing::ComponentHarness;
using rt::testing::HarnessOptions;

constexpr int kDomain = 201;  // this test's own (issue 12: 200-209)
constexpr int kDims = 6;      // features = 1000 px/m * pose: an exact, invertible L

HarnessOptions options(std::vector<std::pair<std::string, std::string>> params) {
  HarnessOptions o;
  o.name = "servo";
  o.type = "shape_servo";
  o.domain = kDomain;
  o.start_ns = 1'000'000'000;
  o.params = std::move(params);
  return o;
}

std::vector<std::pair<std::string, std::string>> servo_params() {
  return {{"rate", "100"}, {"init_motions", "0"}, {"settle", "0.05"}, {"max_age", "0.3"},
          {"command_on_features", "false"}};
}

double pose_value(const DualGripperState& s, int k) {
  const Planar& p = k < 3 ? s.left_pose() : s.right_pose();
  return k % 3 == 0 ? p.x() : k % 3 == 1 ? p.y() : p.theta();
}

DualGripperState gripper(double x_left, double t_ns) {
  DualGripperState s;
  s.header().stamp_ns(static_cast<std::int64_t>(t_ns));
  Planar l, r;
  l.x(x_left);
  l.y(0.0);
  l.theta(0.5);
  r.x(0.2);
  r.y(0.0);
  r.theta(-0.5);
  s.left_pose(l);
  s.right_pose(r);
  return s;
}

ShapeFeatures features_of(const DualGripperState& pose, std::int64_t stamp_ns, double ase_px) {
  ShapeFeatures f;
  f.header().stamp_ns(stamp_ns);
  f.kind(estimation::SHAPE_FEATURES_FOURIER);
  f.valid(true);
  f.contour_ok(true);
  std::vector<double> v(kDims);
  for (int k = 0; k < kDims; ++k) v[static_cast<std::size_t>(k)] = 1000.0 * pose_value(pose, k);
  f.values(v);
  f.shape_error_px(ase_px);
  return f;
}

InteractionMatrix matrix(std::int64_t stamp_ns) {
  InteractionMatrix m;
  m.header().stamp_ns(stamp_ns);
  m.valid(true);
  m.rows(kDims);
  m.cols(6);
  std::vector<double> d(kDims * 6, 0.0);
  for (int k = 0; k < kDims; ++k) d[static_cast<std::size_t>(k * 6 + k)] = 1000.0;
  m.data(d);
  return m;
}

double left_vx(const DualGripperCommand& c) { return c.left().x(); }
bool is_zero(const DualGripperCommand& c) {
  return c.left().x() == 0 && c.left().y() == 0 && c.left().theta() == 0 && c.right().x() == 0 &&
         c.right().y() == 0 && c.right().theta() == 0;
}

TEST(ShapeServoComponent, RefusesBadParametersAtConfigureNamingThem) {
  {
    ComponentHarness h(options({{"gain", "3"}}), make_shape_servo);
    try {
      h.configure();
      FAIL();
    } catch (const rt::ConfigureError& e) {
      EXPECT_NE(std::string(e.what()).find("gain"), std::string::npos) << e.what();
    }
  }
  {
    ComponentHarness h(options({{"init_motions", "40"}, {"max_init_motions", "30"}}), make_shape_servo);
    try {
      h.configure();
      FAIL();
    } catch (const rt::ConfigureError& e) {
      EXPECT_EQ(std::string(e.what()),
                "configure failed: servo options: need 0 <= init_motions <= max_init_motions");
    }
  }
}

TEST(ShapeServoComponent, CommandsZeroAndHoldsWhileInputsAreMissing) {
  ComponentHarness h(options(servo_params()), make_shape_servo);
  h.activate();
  h.run_for(0.1, 0.01);
  const auto cmds = h.outputs<DualGripperCommand>("command");
  EXPECT_EQ(cmds.size(), 10u) << "one command per 1/rate";
  for (const auto& c : cmds) EXPECT_TRUE(is_zero(c));
  const auto st = h.outputs<ShapeServoStatus>("status");
  ASSERT_FALSE(st.empty());
  EXPECT_EQ(st.front().phase(), SHAPE_SERVO_HOLDING);
  EXPECT_EQ(st.front().reason(), "gripper state missing or stale (> 0.3 s)");
}

TEST(ShapeServoComponent, ServoesTowardsTheTargetThenHoldsOnStopAndOnStaleInputs) {
  ComponentHarness h(options(servo_params()), make_shape_servo);
  h.configure();
  // The target arrives on its latched port before activation and is delivered on activation.
  const auto goal = gripper(-0.19, 0.0);
  h.inject("target_features", features_of(goal, h.now_ns(), NAN));
  h.activate();
  auto frame = [&](double x_left, double ase) {
    const auto pose = gripper(x_left, static_cast<double>(h.now_ns()));
    h.inject("gripper_state", pose);
    h.inject("features", features_of(pose, h.now_ns(), ase));
    h.inject("matrix", matrix(h.now_ns()));
  };
  frame(-0.2, 20.0);
  h.step(0.01);  // started (SERVOING: no initialisation motions), at rest
  auto st = h.outputs<ShapeServoStatus>("status");
  ASSERT_FALSE(st.empty());
  EXPECT_EQ(st.back().phase(), SHAPE_SERVO_SERVOING);
  EXPECT_EQ(st.back().reason(), "started");
  h.advance(0.05);  // the settle
  frame(-0.2, 20.0);
  h.step(0.01);  // the decision: move the left gripper +x by 1 cm
  h.clear_outputs();
  for (int k = 0; k < 5; ++k) {
    h.inject("gripper_state", gripper(-0.2, static_cast<double>(h.now_ns())));
    h.step(0.01);
  }
  auto cmds = h.outputs<DualGripperCommand>("command");
  ASSERT_EQ(cmds.size(), 5u);
  for (const auto& c : cmds) {
    EXPECT_GT(left_vx(c), 0.0) << "towards the target";
    EXPECT_LE(std::hypot(c.left().x(), c.left().y()), 0.05 + 1e-12) << "max_linear_speed";
    EXPECT_NEAR(c.right().x(), 0.0, 1e-12);
  }
  EXPECT_EQ(h.outputs<ShapeServoStatus>("status").size(), 0u) << "no decision or phase change while moving";

  // pliant/stop: zero at once (the next tick), HOLDING.
  h.set_stop(true, "operator");
  h.inject("gripper_state", gripper(-0.2, static_cast<double>(h.now_ns())));
  h.clear_outputs();
  h.step(0.01);
  cmds = h.outputs<DualGripperCommand>("command");
  ASSERT_EQ(cmds.size(), 1u);
  EXPECT_TRUE(is_zero(cmds[0]));
  st = h.outputs<ShapeServoStatus>("status");
  ASSERT_EQ(st.size(), 1u);
  EXPECT_EQ(st[0].phase(), SHAPE_SERVO_HOLDING);
  EXPECT_EQ(st[0].reason(), "stop engaged");
  h.set_stop(false, "operator");

  // Inputs go stale on the deployment clock (no sample for > max_age): zero, HOLDING.
  h.clear_outputs();
  h.run_for(0.4, 0.01);
  cmds = h.outputs<DualGripperCommand>("command");
  ASSERT_EQ(cmds.size(), 40u);
  EXPECT_TRUE(is_zero(cmds.back()));
  st = h.outputs<ShapeServoStatus>("status");
  ASSERT_FALSE(st.empty());
  EXPECT_EQ(st.back().phase(), SHAPE_SERVO_HOLDING);
  // The last features arrived 0.3 s before the last gripper state: they go stale first.
  EXPECT_EQ(st.back().reason(), "features missing or stale (> 0.3 s)");

  // Deactivation commands one zero (the hold), then nothing goes out.
  h.clear_outputs();
  h.deactivate();
  cmds = h.outputs<DualGripperCommand>("command");
  ASSERT_EQ(cmds.size(), 1u);
  EXPECT_TRUE(is_zero(cmds[0]));
  h.run_for(0.1, 0.01);
  EXPECT_EQ(h.outputs<DualGripperCommand>("command").size(), 1u);
}

TEST(ShapeServoComponent, ConvergedWhenTheShapeErrorIsWithinTermination) {
  ComponentHarness h(options(servo_params()), make_shape_servo);
  h.activate();
  const auto pose = gripper(-0.2, 0.0);
  h.inject("target_features", features_of(pose, h.now_ns(), NAN));
  auto frame = [&](double ase) {
    h.inject("gripper_state", gripper(-0.2, static_cast<double>(h.now_ns())));
    h.inject("features", features_of(pose, h.now_ns(), ase));
    h.inject("matrix", matrix(h.now_ns()));
  };
  frame(0.4);
  h.step(0.01);
  h.advance(0.05);
  frame(0.4);
  h.step(0.01);
  const auto st = h.outputs<ShapeServoStatus>("status");
  ASSERT_FALSE(st.empty());
  EXPECT_EQ(st.back().phase(), SHAPE_SERVO_CONVERGED);
  EXPECT_EQ(st.back().shape_error_px(), 0.4);
  h.clear_outputs();
  frame(20.0);
  h.step(0.01);
  const auto cmds = h.outputs<DualGripperCommand>("command");
  ASSERT_EQ(cmds.size(), 1u);
  EXPECT_TRUE(is_zero(cmds[0])) << "latched";
}

}  // namespace
}  // namespace pliant::actuation
