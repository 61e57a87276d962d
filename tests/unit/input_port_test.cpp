// InputPort (components/runtime/include/pliant/runtime/ports.hpp) against a real Fast DDS
// participant: a latched sample that arrives while the component is not active is kept and
// handed to the on-sample callback once, on activation (the runner calls deliver_held()).
// LocalDelivery: ports of one participant hand samples to each other (local_delivery.hpp):
// once, without DDS unless another reader needs it, with the reader's history depth and only
// where DDS itself matches the two.
#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <thread>
#include <vector>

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

// ---- local delivery ----

template <class Pred>
bool wait_until(Pred pred) {
  for (int i = 0; i < 500 && !pred(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  return pred();
}

rt::DdsOptions local_options(const char* local_delivery = "on") {
  rt::DdsOptions o;
  o.domain = kDomain;
  o.local_delivery = local_delivery;
  return o;
}

TEST(LocalDelivery, AnInputOfTheSameParticipantGetsTheWritersBufferAndDdsIsSkipped) {
  rt::DdsContext dds(local_options());
  rt::Clock clock;
  rt::WakeSignal wake;
  rt::OutputPort<Contour2D> out("out", "test/local_move", "reliable", "");
  rt::InputPort<Contour2D> in("in", "test/local_move", "reliable", "");
  const pliant::common::Vector2* seen_points = nullptr;
  std::uint64_t seen_seq = 99;
  in.set_callback([&](const Contour2D& c) {
    seen_points = c.points().data();
    seen_seq = c.header().seq();
  });
  in.set_dispatcher([](rt::PortBase& p) { p.drain(true); });  // on the writing thread, as the runner
  out.open(dds, clock, wake);
  in.open(dds, clock, wake);
  ASSERT_TRUE(wait_until([&] { return in.matched() == 1 && out.matched() == 1; }));

  Contour2D c = contour(7.0);
  const pliant::common::Vector2* buffer = c.points().data();
  ASSERT_TRUE(out.write(std::move(c)));
  // Delivered before write() returned, as the writer's own object, no DDS sample at all.
  EXPECT_EQ(seen_points, buffer);
  EXPECT_EQ(seen_seq, 0u);
  EXPECT_EQ(in.latest().points().at(0).x(), 7.0);
  EXPECT_EQ(out.dds_writes(), 0u);
  EXPECT_EQ(out.dds_skipped(), 1u);
  EXPECT_EQ(out.local_deliveries(), 1u);
  EXPECT_EQ(out.local_copies(), 0u);
  EXPECT_EQ(in.local_taken(), 1u);
  EXPECT_EQ(in.dds_taken(), 0u);

  Contour2D d = contour(8.0);  // write(T&): one copy, the writer keeps its sample
  ASSERT_TRUE(out.write(d));
  EXPECT_EQ(d.points().size(), 3u);
  EXPECT_NE(seen_points, d.points().data());
  EXPECT_EQ(seen_seq, 1u);
  EXPECT_EQ(out.local_copies(), 1u);
  EXPECT_EQ(out.published(), 2u);
  in.close();
  out.close();
}

TEST(LocalDelivery, WithAReaderInAnotherParticipantDdsCarriesEverySampleAndTheLocalInputGetsEachOnce) {
  rt::DdsContext dds(local_options());
  rt::DdsContext other(local_options());  // another participant: another process's view
  auto* remote = other.create_reader(other.topic<Contour2D>("test/local_remote"), "reliable");
  rt::Clock clock;
  rt::WakeSignal wake;
  rt::OutputPort<Contour2D> out("out", "test/local_remote", "reliable", "");
  rt::InputPort<Contour2D> in("in", "test/local_remote", "reliable", "");
  std::vector<double> seen;
  in.set_callback([&](const Contour2D& c) { seen.push_back(c.points().at(0).x()); });
  out.open(dds, clock, wake);
  in.open(dds, clock, wake);
  ASSERT_TRUE(wait_until([&] { return in.matched() == 1 && out.matched() == 2; }));

  for (int i = 0; i < 5; ++i) {
    Contour2D c = contour(i);
    ASSERT_TRUE(out.write(std::move(c)));
  }
  EXPECT_EQ(out.dds_writes(), 5u);
  EXPECT_EQ(out.local_deliveries(), 5u);
  std::vector<double> remote_seen;
  ASSERT_TRUE(wait_until([&] {
    Contour2D r;
    eprosima::fastdds::dds::SampleInfo info;
    while (remote->take_next_sample(&r, &info) == ReturnCode_t::RETCODE_OK)
      if (info.valid_data) remote_seen.push_back(r.points().at(0).x());
    return remote_seen.size() >= 5;
  }));
  EXPECT_EQ(remote_seen, (std::vector<double>{0, 1, 2, 3, 4}));
  // The DDS copies reach the local input too (same participant); it drops them unread.
  ASSERT_TRUE(wait_until([&] {
    in.drain(true);
    return in.dds_dropped() == 5;
  }));
  in.drain(true);
  EXPECT_EQ(seen, (std::vector<double>{0, 1, 2, 3, 4}));
  EXPECT_EQ(in.dds_taken(), 0u);
  EXPECT_EQ(in.received(), 5u);
  EXPECT_EQ(in.faults().samples_lost, 0u);
  other.delete_reader(remote);
  in.close();
  out.close();
}

TEST(LocalDelivery, TheReadersKeepLastDepthBoundsWhatWaitsAsInItsDdsHistory) {
  rt::DdsContext dds(local_options());
  rt::Clock clock;
  rt::WakeSignal wake;
  rt::OutputPort<Contour2D> out("out", "test/local_depth", "sensor", "");
  rt::InputPort<Contour2D> in("in", "test/local_depth", "sensor", "");  // best effort, keep last 5
  std::vector<double> seen;
  in.set_callback([&](const Contour2D& c) { seen.push_back(c.points().at(0).x()); });
  out.open(dds, clock, wake);
  in.open(dds, clock, wake);
  ASSERT_TRUE(wait_until([&] { return in.matched() == 1 && out.matched() == 1; }));
  for (int i = 0; i < 8; ++i) {
    Contour2D c = contour(i);
    ASSERT_TRUE(out.write(c));
  }
  EXPECT_TRUE(in.has_pending());
  EXPECT_EQ(in.drain(true), 5u);
  EXPECT_EQ(seen, (std::vector<double>{3, 4, 5, 6, 7}));
  EXPECT_EQ(in.local_overwritten(), 3u);
  EXPECT_FALSE(in.faults().any());
  in.close();
  out.close();
}

TEST(LocalDelivery, WhatDdsDoesNotMatchIsNotDeliveredLocallyEither) {
  rt::DdsContext dds(local_options());
  rt::Clock clock;
  rt::WakeSignal wake;
  rt::OutputPort<Contour2D> out("out", "test/local_incompatible", "sensor", "");      // best effort
  rt::InputPort<Contour2D> in("in", "test/local_incompatible", "reliable", "");       // requests reliable
  out.open(dds, clock, wake);
  in.open(dds, clock, wake);
  ASSERT_TRUE(wait_until([&] { return in.faults().incompatible_qos > 0; }));
  Contour2D c = contour(1.0);
  ASSERT_TRUE(out.write(c));
  EXPECT_EQ(in.drain(true), 0u);
  EXPECT_EQ(in.received(), 0u);
  EXPECT_EQ(out.local_deliveries(), 0u);
  in.close();
  out.close();
}

TEST(LocalDelivery, ALatchedWritersHistoryReachesALateLocalReaderOverDds) {
  rt::DdsContext dds(local_options());
  rt::Clock clock;
  rt::WakeSignal wake;
  rt::OutputPort<Contour2D> out("out", "test/local_latched", "latched", "");
  out.open(dds, clock, wake);
  Contour2D c = contour(5.0);
  ASSERT_TRUE(out.write(c));
  EXPECT_EQ(out.dds_writes(), 1u);
  rt::InputPort<Contour2D> in("in", "test/local_latched", "latched", "");
  in.open(dds, clock, wake);
  ASSERT_TRUE(wait_pending(in));
  EXPECT_EQ(in.drain(true), 1u);
  EXPECT_EQ(in.latest().points().at(0).x(), 5.0);
  EXPECT_EQ(in.dds_taken(), 1u);
  EXPECT_EQ(in.local_taken(), 0u);
  in.close();
  out.close();
}

TEST(LocalDelivery, OffLeavesItToFastDdsIntraProcessPath) {
  rt::DdsContext dds(local_options("off"));
  rt::Clock clock;
  rt::WakeSignal wake;
  rt::OutputPort<Contour2D> out("out", "test/local_off", "reliable", "");
  rt::InputPort<Contour2D> in("in", "test/local_off", "reliable", "");
  out.open(dds, clock, wake);
  in.open(dds, clock, wake);
  ASSERT_TRUE(wait_until([&] { return in.matched() == 1 && out.matched() == 1; }));
  Contour2D c = contour(2.0);
  ASSERT_TRUE(out.write(std::move(c)));
  ASSERT_TRUE(wait_pending(in));
  EXPECT_EQ(in.drain(true), 1u);
  EXPECT_EQ(out.dds_writes(), 1u);
  EXPECT_EQ(out.local_deliveries(), 0u);
  EXPECT_EQ(in.dds_taken(), 1u);
  EXPECT_EQ(in.local_taken(), 0u);
  in.close();
  out.close();
}

}  // namespace
