// Cable camera: projection geometry, diameter in pixels, rendered intensities, noise level,
// determinism per seed, mono/bgr.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include <cmath>

#include "hwsim/cable_bench/cable_camera.hpp"

namespace pliant::hwsim {
namespace {

std::vector<Eigen::Vector2d> straight_line(double x0, double x1, double y, int n) {
  std::vector<Eigen::Vector2d> c;
  for (int i = 0; i < n; ++i) c.emplace_back(x0 + (x1 - x0) * i / (n - 1), y);
  return c;
}

TEST(CableCamera, NadirProjectionIsScaledMirror) {
  CameraOptions cam;
  cam.rpy_deg = {0, 0, 0};
  cam.position = {0.0, 0.0, 1.0};
  CableCamera c(cam, RenderOptions{});
  Eigen::Vector2d px;
  ASSERT_TRUE(c.project(Eigen::Vector3d(0.1, 0.05, 0.0), &px));
  EXPECT_NEAR(px.x(), 967.5 + 200.0, 1e-9);  // image x = bench x
  EXPECT_NEAR(px.y(), 727.5 - 100.0, 1e-9);  // image y = -bench y
  EXPECT_NEAR(c.diameter_px({0, 0}), 2000.0 * 0.00766 / (1.0 - 0.00383), 1e-9);
  EXPECT_FALSE(c.project(Eigen::Vector3d(0, 0, 2.0), &px));  // behind the camera
}

TEST(CableCamera, OptionsValidation) {
  CameraOptions cam;
  cam.position[2] = -1;
  EXPECT_THROW(CableCamera(cam, RenderOptions{}), std::invalid_argument);
  RenderOptions r;
  r.cable_diameter = 0;
  EXPECT_THROW(CableCamera(CameraOptions{}, r), std::invalid_argument);
}

TEST(CableCamera, RendersDarkCableOnLightTexture) {
  CameraOptions cam;
  cam.width = 640;
  cam.height = 480;
  cam.focal_px = 700;
  RenderOptions r;
  CableCamera c(cam, r);
  const auto line = straight_line(-0.15, 0.15, 0.0, 50);
  cv::Mat img;
  c.render(line, &img);
  ASSERT_EQ(img.type(), CV_8UC1);
  ASSERT_EQ(img.cols, 640);
  std::vector<Eigen::Vector2d> px;
  c.project_centreline(line, &px);
  // On the axis: dark; 3 diameters away: the table.
  const double d = c.diameter_px(line[25]);
  const Eigen::Vector2d mid = px[25];
  EXPECT_LT(img.at<std::uint8_t>(static_cast<int>(std::round(mid.y())), static_cast<int>(std::round(mid.x()))), 70);
  EXPECT_GT(img.at<std::uint8_t>(static_cast<int>(std::round(mid.y() + 3 * d)), static_cast<int>(std::round(mid.x()))),
            130);
  // Beyond the flat cap (1 diameter past the end along the axis): table.
  const Eigen::Vector2d dir = (px[49] - px[48]).normalized();
  const Eigen::Vector2d beyond = px[49] + dir * d;
  EXPECT_GT(img.at<std::uint8_t>(static_cast<int>(std::round(beyond.y())), static_cast<int>(std::round(beyond.x()))),
            130);
  // Dark pixel count ~ length x diameter.
  cv::Mat dark = img < 100;
  const double expected = (px.back() - px.front()).norm() * d;
  EXPECT_NEAR(cv::countNonZero(dark), expected, 0.1 * expected);
}

TEST(CableCamera, NoiseLevelAndFreshness) {
  CameraOptions cam;
  cam.width = 320;
  cam.height = 240;
  RenderOptions r;
  r.background_contrast = 0;  // flat-ish table: only mottling and grain (static)
  CableCamera c(cam, r);
  const auto line = straight_line(-0.01, 0.01, 0.2, 5);  // outside the view
  cv::Mat a, b;
  c.render(line, &a);
  c.render(line, &b);
  cv::Mat diff;
  cv::subtract(a, b, diff, cv::noArray(), CV_32F);
  cv::Scalar mean, sd;
  cv::meanStdDev(diff, mean, sd);
  // Temporal noise SD per frame = sqrt(2^2 + 0.02 * 185 + 1/12) ~ 2.79 DN; difference x sqrt(2).
  EXPECT_NEAR(sd[0] / std::sqrt(2.0), std::sqrt(4.0 + 0.02 * 185 + 1.0 / 12.0), 0.3);
  EXPECT_NEAR(mean[0], 0.0, 0.1);
  // Same seed: same sequence.
  CableCamera c2(cam, r);
  cv::Mat a2;
  c2.render(line, &a2);
  EXPECT_EQ(cv::norm(a, a2, cv::NORM_INF), 0.0);
}

TEST(CableCamera, ColourFrames) {
  CameraOptions cam;
  cam.width = 320;
  cam.height = 240;
  cam.focal_px = 400;
  RenderOptions r;
  r.color = true;
  r.cable_bgr = {40, 40, 170};  // red cable
  CableCamera c(cam, r);
  const auto line = straight_line(-0.15, 0.15, 0.0, 20);
  cv::Mat img;
  c.render(line, &img);
  ASSERT_EQ(img.type(), CV_8UC3);
  std::vector<Eigen::Vector2d> px;
  c.project_centreline(line, &px);
  const cv::Vec3b v = img.at<cv::Vec3b>(static_cast<int>(std::round(px[10].y())), static_cast<int>(std::round(px[10].x())));
  EXPECT_GT(v[2], v[0] + 60);  // red dominates on the cable
}

}  // namespace
}  // namespace pliant::hwsim
