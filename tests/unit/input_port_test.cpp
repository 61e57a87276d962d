// InputPort (components/runtime/include/pliant/runtime/ports.hpp) against a real Fast DDS
// participant: a latched sample that arrives while the component is not active is kept and
// handed to the on-sample callback once, on activation (the runner calls deliver_held()).
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "pliant/idl/dlo_traits.hpp"
#include "pliant/idl/system_traits.hpp"
#include "pliant/runtime/clock.hpp"
#include "pliant/runtime/dds.hpp"
#include "pliant/runtime/ports.hpp"

namespace {

using pliant::sensing::Contour2D;
namespace rt = pliant::runtime;

constexpr int kDomain = 232;  // unit tests' own; integration tests use 60-231

bool wait_pending(const rt::PortBase& port) {
  for (int i = 0; i < 500 && !port.has_pending(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  return port.has_pending();
}

Contour2D contour(double first_x) {
  Contour2D c;
  c.points().resize(3);
  c.points()[0].x(first_x);
  return c;
}

TEST(InputPort, LatchedSampleTakenWhileInactiveIsDeliveredOnceOnActivation) {
  rt::DdsOptions o;
  o.domain = kDomain;
  rt::DdsContext dds(o);
  auto* topic = dds.topic<Contour2D>("test/held_target");
  auto* writer = dds.create_writer(topic, "latched");
  Contour2D first = contour(252.0);
  ASSERT_TRUE(writer->write(&first));  // published before the reader exists (TRANSIENT_LOCAL)

  rt::Clock clock;
  rt::WakeSignal wake;
  rt::InputPort<Contour2D> port("target", "test/held_target", "latched", "a latched input");
  int calls = 0;
  double seen_x = 0.0;
  port.set_callback([&](const Contour2D& c) {
    ++calls;
    seen_x = c.points().at(0).x();
  });
  port.open(dds, clock, wake);
  ASSERT_TRUE(wait_pending(port)) << "the latched sample never reached the late reader";

  // Inactive: the executor takes the sample without delivery.
  EXPECT_EQ(port.drain(false), 1u);
  EXPECT_EQ(calls, 0);
  EXPECT_EQ(port.received(), 1u);
  // Activation: delivered once, then nothing is held.
  EXPECT_TRUE(port.deliver_held());
  EXPECT_EQ(calls, 1);
  EXPECT_EQ(seen_x, 252.0);
  EXPECT_FALSE(port.deliver_held());
  EXPECT_EQ(calls, 1);

  // Active: delivered as it arrives, nothing held afterwards.
  Contour2D second = contour(300.0);
  ASSERT_TRUE(writer->write(&second));
  ASSERT_TRUE(wait_pending(port));
  EXPECT_EQ(port.drain(true), 1u);
  EXPECT_EQ(calls, 2);
  EXPECT_EQ(seen_x, 300.0);
  EXPECT_FALSE(port.deliver_held());
  EXPECT_EQ(calls, 2);
  port.close();
  dds.delete_writer(writer);
}

}  // namespace
