// fixture_localizer in-process (runtime::testing::ComponentHarness, DDS domain 72): a rendered
// frame of the routing bench and the gripper readback in, a RoutingView out (pins numbered by
// x, the cable from F, one contact per pin); malformed and black frames give REJECTED with a
// reason; configure refuses a bad plate design.
#include "sensing/fixture_localizer/fixture_localizer_component.hpp"

#include <gtest/gtest.h>

#include <cstring>

#include "hwsim/cable_bench/cable_camera.hpp"
#include "pliant/idl/dlo_traits.hpp"
#include "pliant/idl/routing_traits.hpp"
#include "pliant/runtime/testing.hpp"

namespace pliant::sensing {
namespace {

namespace rt = pliant::runtime;
constexpr int kDomain = 72;  // issue 16 (tests/README.md)

Image to_msg(const cv::Mat& m, std::uint64_t stamp_ns, const std::string& encoding = "") {
  Image img;
  img.header().stamp_ns(static_cast<std::int64_t>(stamp_ns));
  img.width(static_cast<std::uint32_t>(m.cols));
  img.height(static_cast<std::uint32_t>(m.rows));
  img.encoding(encoding.empty() ? (m.channels() == 3 ? "bgr8" : "mono8") : encoding.c_str());
  const std::size_t step = m.cols * m.elemSize();
  img.step(static_cast<std::uint32_t>(step));
  img.data().resize(step * m.rows);
  for (int y = 0; y < m.rows; ++y) std::memcpy(img.data().data() + y * step, m.ptr(y), step);
  return img;
}

actuation::DualGripperState grippers(const std::vector<Eigen::Vector2d>& c) {
  actuation::DualGripperState s;
  s.left_pose().x(c.front().x());
  s.left_pose().y(c.front().y());
  s.right_pose().x(c.back().x());
  s.right_pose().y(c.back().y());
  return s;
}

TEST(FixtureLocalizerComponent, PublishesTheViewOfARenderedFrameAndRejectsBadOnes) {
  hwsim::TableFixtures f;
  f.pins = {{0.08, 0.02, 0.012}, {-0.10, 0.06, 0.010}};
  f.markers = hwsim::default_calibration_markers();
  hwsim::RenderOptions ro;
  ro.draw_grippers = true;
  std::vector<Eigen::Vector2d> cable;
  for (int i = 0; i <= 200; ++i) cable.emplace_back(-0.20 + 0.002 * i, -0.15 + 0.02 * std::sin(0.0157 * i));
  const cv::Mat frame = hwsim::render_routing_frame(hwsim::routing_camera_options(), ro, f, cable);

  rt::testing::HarnessOptions o;
  o.name = "localizer";
  o.type = "fixture_localizer";
  o.domain = kDomain;
  o.params = {{"expected_pins", "2"}};
  rt::testing::ComponentHarness h(o, make_fixture_localizer);
  h.activate();
  h.inject("gripper_state", grippers(cable));
  h.inject("image", to_msg(frame, 1000));
  auto views = h.outputs<RoutingView>("view");
  ASSERT_EQ(views.size(), 1u);
  const RoutingView& v = views.back();
  EXPECT_EQ(v.quality(), RoutingViewQuality::ROUTING_VIEW_OK) << v.reason();
  EXPECT_EQ(v.header().frame_id().to_string(), "bench");
  EXPECT_EQ(v.header().stamp_ns(), 1000);
  ASSERT_EQ(v.pins().size(), 2u);
  EXPECT_EQ(v.pins()[0].id(), 0u);
  EXPECT_NEAR(v.pins()[0].center().x(), -0.10, 0.002);  // numbered by x
  EXPECT_NEAR(v.pins()[1].center().y(), 0.02, 0.002);
  EXPECT_NEAR(v.pins()[1].radius(), 0.012, 0.001);
  ASSERT_GT(v.cable().size(), 100u);
  EXPECT_LT(v.cable().front().x(), v.cable().back().x());  // F (left gripper) first
  ASSERT_EQ(v.contacts().size(), 2u);
  EXPECT_FALSE(v.contacts()[0].touching());

  // Malformed: wrong encoding, short data; a black frame.
  h.inject("image", to_msg(frame, 2000, "rgb16"));
  Image short_img = to_msg(frame, 3000);
  short_img.data().resize(100);
  h.inject("image", short_img);
  h.inject("image", to_msg(cv::Mat(1456, 1936, CV_8UC1, cv::Scalar(0)), 4000));
  views = h.outputs<RoutingView>("view");
  ASSERT_EQ(views.size(), 4u);
  EXPECT_EQ(views[1].quality(), RoutingViewQuality::ROUTING_VIEW_REJECTED);
  EXPECT_NE(views[1].reason().find("unsupported encoding 'rgb16'"), std::string::npos) << views[1].reason();
  EXPECT_EQ(views[2].quality(), RoutingViewQuality::ROUTING_VIEW_REJECTED);
  EXPECT_NE(views[2].reason().find("malformed"), std::string::npos) << views[2].reason();
  EXPECT_EQ(views[3].quality(), RoutingViewQuality::ROUTING_VIEW_REJECTED);
  EXPECT_NE(views[3].reason().find("uniform"), std::string::npos) << views[3].reason();
  EXPECT_TRUE(views[3].pins().empty());
}

TEST(FixtureLocalizerComponent, RefusesABadPlateDesign) {
  rt::testing::HarnessOptions o;
  o.name = "localizer";
  o.type = "fixture_localizer";
  o.domain = kDomain;
  o.params = {{"markers", "0 -0.3 -0.21 0.04 0 0.3 -0.21 0.04 2 0.3 0.21 0.04"}};
  rt::testing::ComponentHarness h(o, make_fixture_localizer);
  try {
    h.configure();
    FAIL() << "configure accepted a repeated marker id";
  } catch (const rt::ConfigureError& e) {
    EXPECT_NE(std::string(e.what()).find("id 0 repeated"), std::string::npos) << e.what();
  }
  o.params = {{"markers", "0 -0.3 -0.21 0.04 1 x 0 0.04 2 0.3 0.21 0.04"}};
  rt::testing::ComponentHarness h2(o, make_fixture_localizer);
  try {
    h2.configure();
    FAIL() << "configure accepted a non-number";
  } catch (const rt::ConfigureError& e) {
    EXPECT_NE(std::string(e.what()).find("'x' is not a number"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace pliant::sensing
