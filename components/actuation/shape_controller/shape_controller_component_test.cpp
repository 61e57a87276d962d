// The shape_controller component in one process (runtime::testing::ComponentHarness): it
// drives its own arm from its own entries of the encoder frame, and holds zero torque (held,
// counted) on a NaN, stale or malformed frame and before the targets arrive.
#include <gtest/gtest.h>

#include <cmath>

#include "actuation/shape_controller/shape_controller_component.hpp"
#include "models/planar_arm/two_link_arm.hpp"
#include "pliant/idl/dough_traits.hpp"
#include "pliant/runtime/testing.hpp"

namespace rt = pliant::runtime;
using pliant::actuation::ArmEncoders;
using pliant::actuation::ArmTorqueCommand;
using pliant::planning::ContactTargets;

namespace {
constexpr int kArms = 12, kIndex = 3;

ArmEncoders frame(std::int64_t stamp_ns, double nan_at = -1) {
  ArmEncoders e;
  e.header().stamp_ns(stamp_ns);
  for (int i = 0; i < kArms; ++i) {
    Eigen::Vector2d q0;
    pliant::planar_arm::ring_mounted(pliant::planar_arm::TwoLinkParams{}, 2 * M_PI * i / kArms, 0.04, 0.14, +1, &q0);
    e.positions().push_back(q0[0]);
    e.positions().push_back(q0[1]);
    e.velocities().push_back(0.0);
    e.velocities().push_back(0.0);
  }
  if (nan_at >= 0) e.positions()[static_cast<std::size_t>(nan_at)] = std::nan("");
  return e;
}

ContactTargets targets() {
  ContactTargets t;
  for (int i = 0; i < kArms; ++i) {
    const double a = 2 * M_PI * i / kArms;
    pliant::common::Vector2 p;
    p.x(0.045 * std::cos(a));  // 5 mm outward of every contact
    p.y(0.045 * std::sin(a));
    t.sigma().push_back(double(i) / kArms);
    t.points().push_back(p);
    t.distances().push_back(0.005);
  }
  t.target_area(0.005);
  return t;
}
}  // namespace

TEST(ShapeControllerComponent, DrivesItsOwnArmAndHoldsOnBadInput) {
  rt::testing::HarnessOptions o;
  o.params = {{"arms", std::to_string(kArms)}, {"index", std::to_string(kIndex)}, {"max_age", "0.05"}};
  rt::testing::ComponentHarness h(o, [] { return pliant::shape_controller::make_shape_controller(); });
  h.activate();
  h.inject("encoders", frame(h.now_ns()));  // no targets yet: held
  h.inject("targets", targets());
  h.inject("encoders", frame(h.now_ns()));  // valid: drives
  // Another arm's joint NaN does not concern this controller; its own does.
  h.inject("encoders", frame(h.now_ns(), 2 * 5));
  h.inject("encoders", frame(h.now_ns(), 2 * kIndex + 1));
  h.step(0.2);
  h.inject("encoders", frame(h.now_ns() - 100'000'000));  // stamped 0.1 s ago: stale
  ArmEncoders short_frame = frame(h.now_ns());
  short_frame.positions().resize(4);
  h.inject("encoders", short_frame);  // malformed
  const auto out = h.outputs<ArmTorqueCommand>("torque");
  // The watchdog also holds once when the frames stop (0.2 s without one).
  ASSERT_GE(out.size(), 6u);
  for (const auto& c : out) EXPECT_EQ(c.arm(), kIndex);
  auto is_zero = [](const ArmTorqueCommand& c) { return c.shoulder() == 0.0 && c.elbow() == 0.0; };
  EXPECT_TRUE(out[0].held() && is_zero(out[0])) << "no targets yet";
  EXPECT_FALSE(out[1].held());
  EXPECT_GT(std::hypot(out[1].shoulder(), out[1].elbow()), 1e-3) << "5 mm error: a real push";
  EXPECT_NEAR(std::hypot(out[1].error_x(), out[1].error_y()), 0.005, 1e-6);
  EXPECT_FALSE(out[2].held()) << "another arm's NaN";
  EXPECT_EQ(out[2].shoulder(), out[1].shoulder());
  EXPECT_TRUE(out[3].held() && is_zero(out[3])) << "own joint NaN";
  EXPECT_TRUE(out[out.size() - 2].held() && is_zero(out[out.size() - 2])) << "stale frame";
  EXPECT_TRUE(out.back().held() && is_zero(out.back())) << "malformed frame";
  int held = 0;
  for (const auto& c : out) held += c.held();
  EXPECT_EQ(held, static_cast<int>(out.size()) - 2);
}

// A controller respawned into a lockstep run holds sim time 0 until its first grant, while the
// bench's frames carry the run's time: such a frame is held, not driven with the wrong dt and a
// command stamped in the past.
TEST(ShapeControllerComponent, HoldsOnAFrameStampedAheadOfItsClock) {
  rt::testing::HarnessOptions o;
  o.params = {{"arms", std::to_string(kArms)}, {"index", std::to_string(kIndex)}, {"max_age", "0.05"}};
  rt::testing::ComponentHarness h(o, [] { return pliant::shape_controller::make_shape_controller(); });
  h.activate();
  h.inject("targets", targets());
  h.inject("encoders", frame(h.now_ns() + 3'000'000'000));  // the run's 3 s against our 0 s
  h.inject("encoders", frame(h.now_ns() + 40'000'000));     // 40 ms ahead: within max_age, driven
  const auto out = h.outputs<ArmTorqueCommand>("torque");
  ASSERT_EQ(out.size(), 2u);
  EXPECT_TRUE(out[0].held());
  EXPECT_EQ(out[0].shoulder(), 0.0);
  EXPECT_EQ(out[0].elbow(), 0.0);
  EXPECT_FALSE(out[1].held());
  EXPECT_GT(std::hypot(out[1].shoulder(), out[1].elbow()), 1e-3);
}

TEST(ShapeControllerComponent, RefusesAnIndexOutsideTheRig) {
  rt::testing::HarnessOptions o;
  o.params = {{"arms", "12"}, {"index", "12"}};
  rt::testing::ComponentHarness h(o, [] { return pliant::shape_controller::make_shape_controller(); });
  EXPECT_THROW(h.configure(), rt::ConfigureError);
}
