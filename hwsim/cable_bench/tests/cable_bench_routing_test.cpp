// The cable_bench component as the routing bench (issue 16), in one process: pins and the
// calibration plate in the published frames (each pin's top face within 0.5 px of its true
// projection, the four markers decoded by cv::aruco::detectMarkers), truth/routing/state at
// the state rate, F's jaw over the `jaw` input (the active length changes only while it is
// open and pulled), bad `pins` / `markers` refused at configure naming the entry.
#include "hwsim/cable_bench/cable_bench_component.hpp"

#include <gtest/gtest.h>

#include <opencv2/aruco.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <set>
#include <string>
#include <vector>

#include "hwsim/cable_bench/cable_camera.hpp"
#include "hwsim/cable_bench/tests/pin_top_centre.hpp"
#include "pliant/idl/dlo_traits.hpp"
#include "pliant/idl/routing_traits.hpp"
#include "pliant/runtime/testing.hpp"

namespace pliant::hwsim {
namespace {

namespace rt = pliant::runtime;
using rt::testing::ComponentHarness;
using rt::testing::HarnessOptions;

constexpr int kDomain = 70;  // issue 16, bench side: 70-71
const char* kPins = "0.12 -0.12 0.012 -0.1 -0.1 0.01 0.0 -0.16 0.01";  // given out of order
const char* kPlate = "0 -0.30 -0.21 0.04 1 0.30 -0.21 0.04 2 0.30 0.21 0.04 3 -0.30 0.21 0.04";

HarnessOptions options(std::vector<std::pair<std::string, std::string>> extra) {
  HarnessOptions o;
  o.name = "bench";
  o.type = "cable_bench";
  o.domain = kDomain;
  o.params = {{"draw_target", "false"},
              {"pins", kPins},           {"markers", kPlate}, {"lighting_amplitude", "0"},
              {"lighting_gradient", "0"}, {"seed", "4"}};
  o.params.insert(o.params.end(), extra.begin(), extra.end());
  return o;
}

CameraOptions camera_of_options() { return routing_camera_options(); }  // the bench's, full size

cv::Mat view(const sensing::Image& img) {
  return cv::Mat(static_cast<int>(img.height()), static_cast<int>(img.width()), CV_8UC1,
                 const_cast<std::uint8_t*>(img.data().data()), img.step());
}


TEST(CableBenchRouting, PinsAndMarkersInTheFramesAndTheTruth) {
  ComponentHarness h(options({}), make_cable_bench);
  h.activate();
  h.run_for(0.2, 0.005);
  const auto frames = h.outputs<sensing::Image>("image");
  ASSERT_FALSE(frames.empty());
  const cv::Mat img = view(frames.back());
  const auto truth = h.outputs<sensing::RoutingTruth>("truth_routing");
  ASSERT_GE(truth.size(), 19u);  // the state rate (100 Hz)
  const auto& t = truth.back();
  ASSERT_EQ(t.pin_centers().size(), 3u);
  // Renumbered by increasing x.
  EXPECT_DOUBLE_EQ(t.pin_centers()[0].x(), -0.1);
  EXPECT_DOUBLE_EQ(t.pin_centers()[1].x(), 0.0);
  EXPECT_DOUBLE_EQ(t.pin_centers()[2].x(), 0.12);
  EXPECT_DOUBLE_EQ(t.pin_radii()[2], 0.012);
  EXPECT_NEAR(t.active_length(), 0.5, 1e-12);
  ASSERT_EQ(t.contacts().size(), 3u);
  for (const auto& c : t.contacts()) EXPECT_FALSE(c.touching());
  EXPECT_EQ(t.cable().size(), 100u);
  // The pins where their true projection says (the bench's camera, known to the test only).
  TableFixtures fx;
  CableCamera cam(camera_of_options(), RenderOptions{}, fx);
  for (std::size_t k = 0; k < 3; ++k) {
    const Pin p{t.pin_centers()[k].x(), t.pin_centers()[k].y(), t.pin_radii()[k]};
    const Eigen::Vector2d truth_px = cam.pin_center_px(p);
    const Eigen::Vector2d got = testing::measured_top_centre(img, truth_px, 150.0, 0.63 * 150.0);
    EXPECT_LT((got - truth_px).norm(), 0.5) << "pin " << k << ": " << got.transpose() << " vs " << truth_px.transpose();
  }
  // The calibration plate decodes.
  std::vector<int> ids;
  std::vector<std::vector<cv::Point2f>> corners;
  cv::aruco::detectMarkers(img, cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50), corners, ids);
  EXPECT_EQ(std::set<int>(ids.begin(), ids.end()), (std::set<int>{0, 1, 2, 3}));
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const auto c = cam.marker_corners_px(default_calibration_markers()[static_cast<std::size_t>(ids[i])]);
    for (int k = 0; k < 4; ++k)
      EXPECT_LT(std::hypot(corners[i][k].x - c[k].x(), corners[i][k].y - c[k].y()), 1.5) << "marker " << ids[i];
  }
}

TEST(CableBenchRouting, NoPinsNoRoutingTruth) {
  ComponentHarness h(options({{"pins", ""}, {"markers", ""}, {"frame_rate", "2"}}), make_cable_bench);
  h.activate();
  h.run_for(0.1, 0.01);
  EXPECT_FALSE(h.outputs<actuation::DualGripperState>("state").empty());
  EXPECT_TRUE(h.outputs<sensing::RoutingTruth>("truth_routing").empty());  // the shape-servo bench, unchanged
}

TEST(CableBenchRouting, JawOpensAndClosesOverItsInput) {
  // Pins out of the way (below the cable); M pulls to the right: closed, the cable stops it;
  // open, the cable slides through F (truth: the active length grows); closed again, the
  // length stays whatever M does.
  ComponentHarness h(options({{"max_linear_speed", "0.2"}, {"frame_rate", "2"}, {"cable_total_length", "0.8"},
                              {"jaw_friction", "0.2"}}),
                     make_cable_bench);
  h.activate();
  actuation::DualGripperCommand cmd;
  cmd.right().x(0.2);
  auto run = [&](double seconds) {
    for (double t = 0; t < seconds - 1e-9; t += 0.05) {
      h.inject("command", cmd);
      h.run_for(0.05, 0.01);
    }
  };
  auto active = [&] { return h.outputs<sensing::RoutingTruth>("truth_routing").back().active_length(); };
  run(1.5);
  EXPECT_NEAR(active(), 0.5, 1e-12);  // closed: the taut cable stops M before 0.499 m from F
  const double blocked = h.outputs<actuation::DualGripperState>("state").back().right_pose().x();
  EXPECT_LT(blocked, -0.17 + 0.499);
  EXPECT_GT(blocked, -0.17 + 0.47);
  actuation::JawCommand j;
  j.f_closed(false);
  h.inject("jaw", j);
  run(0.5);
  const double opened = active();
  EXPECT_GT(opened, 0.505);  // pulled through the open jaw
  j.f_closed(true);
  h.inject("jaw", j);
  cmd.right().x(-0.2);
  run(0.3);  // pushed back with the jaw closed: the length stays
  EXPECT_NEAR(active(), opened, 1e-12);
}

TEST(CableBenchRouting, BadPinsAndMarkersFailConfigureNamingTheEntry) {
  auto fails_with = [](std::vector<std::pair<std::string, std::string>> extra, const std::string& needle) {
    ComponentHarness h(options(std::move(extra)), make_cable_bench);
    try {
      h.configure();
      ADD_FAILURE() << "configured; expected an error with '" << needle << "'";
    } catch (const rt::ConfigureError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  fails_with({{"pins", "0.1 0.1 0.01 0.2"}}, "pin 1 is incomplete");
  fails_with({{"pins", "0.1 -0.1 0.01 0.1 -0.1 -0.01"}}, "pins: entry 1");
  fails_with({{"pins", "0.1 -0.1 0.01 0.115 -0.1 0.01"}}, "overlap");
  // A pin around the left clamp point: the start shape runs inside it.
  fails_with({{"pins", "-0.17 0.0 0.01"}}, "inside pin 0 at (-0.1700");
  fails_with({{"markers", "0 -0.3 -0.21 0.04 7 0.3"}}, "marker 1 is incomplete");
  fails_with({{"markers", "0 -0.3 -0.21 0.04 0 0.3 -0.21 0.04"}}, "id 0 twice");
  fails_with({{"markers", "5 0.9 0.0 0.04"}}, "not entirely inside the image");
}

}  // namespace
}  // namespace pliant::hwsim
