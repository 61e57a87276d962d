// The shape_observer component in one process (runtime::testing::ComponentHarness, domain 71,
// tests/README.md): a frame processed on the observer's own thread (threaded = true) gives the
// outputs the inline path gives, bit for bit and with the frame's stamp, written at the first
// publish_rate tick after the frame arrived (not at a tick of the arrival instant itself), or
// when the next frame arrives first.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include <cstring>
#include <vector>

#include "pliant/idl/common_traits.hpp"
#include "pliant/idl/dlo_traits.hpp"
#include "pliant/idl/dough_traits.hpp"
#include "pliant/runtime/testing.hpp"
#include "sensing/shape_observer/shape_observer_component.hpp"

namespace rt = pliant::runtime;
using pliant::common::VectorStamped;
using pliant::sensing::DoughShape;
using pliant::sensing::Image;

namespace {
// A light ellipse (the dough) on a dark table with a little deterministic noise, 1024 x 768
// mono8 as the bench's camera sends it; `shift` moves it (px) so that two frames differ.
Image frame(std::int64_t stamp_ns, int shift) {
  cv::Mat m(768, 1024, CV_8UC1, cv::Scalar(70));
  cv::ellipse(m, cv::Point(512 + shift, 384), cv::Size(140, 90), 10.0, 0.0, 360.0, cv::Scalar(215), cv::FILLED, cv::LINE_AA);
  cv::Mat noise(m.size(), CV_8UC1);
  cv::RNG rng(static_cast<std::uint64_t>(7 + shift));  // the same frame for the same shift
  rng.fill(noise, cv::RNG::UNIFORM, 0, 6);
  m += noise;
  Image img;
  img.header().stamp_ns(stamp_ns);
  img.header().frame_id("camera");
  img.width(1024);
  img.height(768);
  img.step(1024);
  img.encoding("mono8");
  img.data().resize(m.total());
  std::memcpy(img.data().data(), m.data, m.total());
  return img;
}

rt::testing::HarnessOptions options(bool threaded) {
  rt::testing::HarnessOptions o;
  o.domain = 71;
  o.start_ns = 1'000'000'000;  // a frame stamped 0 would be restamped by the output port
  o.params = {{"threaded", threaded ? "true" : "false"}, {"publish_rate", "20"}};
  return o;
}

auto make = [] { return pliant::shape_observer::make_shape_observer(); };

void expect_same(const DoughShape& a, const DoughShape& b) {
  EXPECT_EQ(a.header().stamp_ns(), b.header().stamp_ns());
  EXPECT_EQ(a.area(), b.area());
  ASSERT_EQ(a.boundary().size(), b.boundary().size());
  for (std::size_t k = 0; k < a.boundary().size(); ++k) {
    EXPECT_EQ(a.boundary()[k].x(), b.boundary()[k].x());
    EXPECT_EQ(a.boundary()[k].y(), b.boundary()[k].y());
  }
}
}  // namespace

TEST(ShapeObserverComponent, ThreadedWritesTheInlineOutputsAtTheNextTick) {
  // Inline: both frames' outputs at once.
  rt::testing::ComponentHarness in(options(false), make);
  in.activate();
  in.inject("image", frame(in.now_ns(), 0));
  ASSERT_EQ(in.outputs<VectorStamped>("dissimilarity").size(), 1u);
  in.run_for(0.05, 0.01);
  in.inject("image", frame(in.now_ns(), 7));
  const auto in_d = in.outputs<VectorStamped>("dissimilarity");
  const auto in_s = in.outputs<DoughShape>("shape");
  ASSERT_EQ(in_d.size(), 2u);
  ASSERT_EQ(in_s.size(), 2u);
  ASSERT_EQ(in_d[0].data().size(), 3u);
  EXPECT_EQ(in_d[0].data()[2], 1.0) << "the frame is measured";
  EXPECT_NE(in_d[0].data()[1], in_d[1].data()[1]) << "two different frames";

  rt::testing::ComponentHarness th(options(true), make);
  th.activate();
  th.inject("image", frame(th.now_ns(), 0));  // arrives at 1 s: written at the tick 0.05 s later
  EXPECT_TRUE(th.outputs<VectorStamped>("dissimilarity").empty()) << "not in the delivering round";
  th.run_for(0.04, 0.01);
  EXPECT_TRUE(th.outputs<VectorStamped>("dissimilarity").empty()) << "before the tick";
  th.step(0.01);  // the tick
  ASSERT_EQ(th.outputs<VectorStamped>("dissimilarity").size(), 1u);
  // Arriving at a tick's instant (after its tick ran): written at the next one.
  th.inject("image", frame(th.now_ns(), 7));
  EXPECT_EQ(th.outputs<VectorStamped>("dissimilarity").size(), 1u);
  th.run_for(0.04, 0.01);
  EXPECT_EQ(th.outputs<VectorStamped>("dissimilarity").size(), 1u);
  th.step(0.01);
  const auto th_d = th.outputs<VectorStamped>("dissimilarity");
  const auto th_s = th.outputs<DoughShape>("shape");
  ASSERT_EQ(th_d.size(), 2u);
  ASSERT_EQ(th_s.size(), 2u);
  for (int k = 0; k < 2; ++k) {
    EXPECT_EQ(th_d[k].header().stamp_ns(), in_d[k].header().stamp_ns()) << "the frame's stamp";
    EXPECT_EQ(th_d[k].data(), in_d[k].data()) << "frame " << k;
    expect_same(th_s[k], in_s[k]);
  }

  // A frame that arrives while the previous one is in flight writes the previous one first.
  th.step(0.001);
  th.inject("image", frame(th.now_ns(), 0));
  th.step(0.001);
  th.inject("image", frame(th.now_ns(), 7));
  const auto d = th.outputs<VectorStamped>("dissimilarity");
  ASSERT_EQ(d.size(), 3u);
  EXPECT_EQ(d[2].data(), in_d[0].data());
}

TEST(ShapeObserverComponent, ThreadedRefusesABadFrameAtTheTickToo) {
  rt::testing::ComponentHarness th(options(true), make);
  th.activate();
  Image dark = frame(th.now_ns(), 0);
  std::fill(dark.data().begin(), dark.data().end(), std::uint8_t{70});  // no dough in view
  th.inject("image", dark);
  EXPECT_TRUE(th.outputs<VectorStamped>("dissimilarity").empty());
  th.run_for(0.05, 0.01);
  const auto d = th.outputs<VectorStamped>("dissimilarity");
  ASSERT_EQ(d.size(), 1u);
  ASSERT_EQ(d[0].data().size(), 3u);
  EXPECT_EQ(d[0].data()[2], 0.0);
  EXPECT_TRUE(std::isnan(d[0].data()[0]));
  EXPECT_TRUE(th.outputs<DoughShape>("shape").empty());
}
