// Routing-bench camera (issue 16): pins and ArUco calibration markers on the table. Each pin's
// drawn top face is centred on the projection of its true top-face centre (within 0.5 px),
// the markers decode with cv::aruco::detectMarkers at their true corners, the top face
// occludes a cable that passes under it, and the frame is unchanged away from the fixtures.
#include <gtest/gtest.h>

#include <opencv2/aruco.hpp>
#include <opencv2/imgproc.hpp>


#include <algorithm>
#include <cmath>
#include <map>

#include "hwsim/cable_bench/cable_camera.hpp"
#include "hwsim/cable_bench/tests/pin_top_centre.hpp"

namespace pliant::hwsim {
namespace {

TableFixtures routing_table() {
  TableFixtures f;
  f.pins = {{-0.12, 0.05, 0.010}, {0.02, -0.06, 0.012}, {0.21, 0.11, 0.008}};
  f.markers = default_calibration_markers();
  return f;
}


TEST(RoutingCamera, PinsDrawnAtTheirTrueProjection) {
  const TableFixtures f = routing_table();
  CableCamera cam(routing_camera_options(), RenderOptions{}, f);
  const std::vector<Eigen::Vector2d> cable = {{-0.25, -0.15}, {0.0, -0.18}, {0.25, -0.16}};  // away from the pins
  cv::Mat img;
  cam.render(cable, &img);
  for (const Pin& p : f.pins) {
    const Eigen::Vector2d truth = cam.pin_center_px(p);
    const Eigen::Vector2d got = testing::measured_top_centre(img, truth, f.pin_level, f.pin_rim_level);
    EXPECT_LT((got - truth).norm(), 0.5) << "pin at (" << p.x << ", " << p.y << "): " << got.transpose() << " vs "
                                         << truth.transpose();
    // Top face light grey, its rim darker, the table brighter around it.
    auto at = [&](const Eigen::Vector2d& q) {
      return img.at<std::uint8_t>(static_cast<int>(std::lround(q.y())), static_cast<int>(std::lround(q.x())));
    };
    EXPECT_NEAR(at(truth), f.pin_level, 12.0);
    Eigen::Vector2d rim, table;
    ASSERT_TRUE(cam.project({p.x, p.y - p.radius + 0.5 * f.pin_rim_width, f.pin_height}, &rim));
    ASSERT_TRUE(cam.project({p.x, p.y + p.radius + 0.004, f.pin_height}, &table));  // beyond the far edge: table
    EXPECT_NEAR(at(rim), f.pin_rim_level, 25.0);
    EXPECT_GT(at(table), f.pin_rim_level + 30.0);
  }
}

TEST(RoutingCamera, MarkersDecodeAtTheirTrueCorners) {
  const TableFixtures f = routing_table();
  // The shape-servo camera cuts marker 0 off: the routing bench's camera sees the whole plate.
  const auto cut = CableCamera(CameraOptions{}, RenderOptions{}, f).marker_corners_px(f.markers[0]);
  EXPECT_LT(std::min(cut[0].x(), cut[3].x()), 0.0);
  CableCamera cam(routing_camera_options(), RenderOptions{}, f);
  cam.set_lighting({0.92, 0.04});
  cv::Mat img;
  cam.render(std::vector<Eigen::Vector2d>{{-0.2, 0.0}, {0.2, 0.0}}, &img);
  std::vector<int> ids;
  std::vector<std::vector<cv::Point2f>> corners;
  cv::aruco::detectMarkers(img, cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50), corners, ids);
  ASSERT_EQ(ids.size(), 4u);
  std::map<int, std::vector<cv::Point2f>> by_id;
  for (std::size_t i = 0; i < ids.size(); ++i) by_id[ids[i]] = corners[i];
  for (const auto& m : f.markers) {
    ASSERT_EQ(by_id.count(m.id), 1u) << "marker " << m.id;
    const auto truth = cam.marker_corners_px(m);
    for (int k = 0; k < 4; ++k)
      EXPECT_LT(std::hypot(by_id[m.id][k].x - truth[k].x(), by_id[m.id][k].y - truth[k].y()), 1.0)
          << "marker " << m.id << " corner " << k;
  }
}

TEST(RoutingCamera, TopFaceOccludesTheCableAndNothingElseChanges) {
  CameraOptions small;
  small.width = 640;
  small.height = 480;
  small.focal_px = 700;
  TableFixtures f;
  f.pins = {{0.0, 0.0, 0.01}};
  CableCamera with(small, RenderOptions{}, f), without(small, RenderOptions{});
  // A cable whose centreline runs under the pin (the renderer does not care about physics).
  const std::vector<Eigen::Vector2d> cable = {{-0.15, 0.0}, {0.15, 0.0}};
  cv::Mat a, b;
  with.render(cable, &a);
  without.render(cable, &b);
  const Eigen::Vector2d c = with.pin_center_px(f.pins[0]);
  EXPECT_NEAR(a.at<std::uint8_t>(static_cast<int>(std::lround(c.y())), static_cast<int>(std::lround(c.x()))), f.pin_level,
              12.0);  // the top face, not the dark cable
  EXPECT_LT(b.at<std::uint8_t>(static_cast<int>(std::lround(c.y())), static_cast<int>(std::lround(c.x()))), 70);
  // Away from the pin (40 px and more) the frames are identical: same texture, same noise.
  cv::Mat far = cv::Mat::ones(a.size(), CV_8U);
  cv::circle(far, cv::Point(static_cast<int>(c.x()), static_cast<int>(c.y())), 40, 0, -1);
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  EXPECT_EQ(cv::countNonZero(diff & far), 0);
  // Bad fixtures are refused naming the entry.
  TableFixtures bad = f;
  bad.markers = {{60, 0.0, 0.0, 0.04}};
  try {
    CableCamera(small, RenderOptions{}, bad);
    FAIL() << "marker id 60 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("marker 0 (id 60"), std::string::npos) << e.what();
  }
  // The free function renders the same frame as the class.
  const cv::Mat once = render_routing_frame(small, RenderOptions{}, f, cable);
  EXPECT_EQ(cv::norm(once, a, cv::NORM_INF), 0.0);
}

}  // namespace
}  // namespace pliant::hwsim
