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

TEST(CableCamera, GrippersOccludeTheCableEnds) {
  CameraOptions cam;
  cam.width = 640;
  cam.height = 480;
  cam.focal_px = 700;
  RenderOptions r;
  r.draw_grippers = true;
  CableCamera c(cam, r);
  const auto line = straight_line(-0.15, 0.15, 0.0, 61);  // 5 mm per point
  cv::Mat img;
  c.render(line, &img);
  std::vector<Eigen::Vector2d> px;
  c.project_centreline(line, &px);
  auto at = [&](const Eigen::Vector2d& p) {
    return img.at<std::uint8_t>(static_cast<int>(std::round(p.y())), static_cast<int>(std::round(p.x())));
  };
  // Under the jaws (clamp point, 1 cm inside the cable): the gripper's grey; 2.5 cm inside
  // (past the 1.5 cm overlap plus the jaw's perspective rim): the cable.
  for (int i : {0, 2, 60, 58}) EXPECT_GT(at(px[i]), 185) << "point " << i;
  for (int i : {5, 55}) EXPECT_LT(at(px[i]), 70) << "point " << i;
  // The silhouette is a convex polygon around the clamp point, mostly gripper-grey inside.
  for (int end : {0, 1}) {
    const auto g = c.gripper_silhouette(line, end);
    ASSERT_GE(g.size(), 4u);
    std::vector<cv::Point> poly;
    for (const auto& p : g) poly.emplace_back(static_cast<int>(std::round(p.x())), static_cast<int>(std::round(p.y())));
    cv::Mat mask = cv::Mat::zeros(img.size(), CV_8U);
    cv::fillConvexPoly(mask, poly, 255);
    cv::erode(mask, mask, cv::Mat(), cv::Point(-1, -1), 2);
    const double inside = cv::countNonZero(mask);
    cv::Mat grey = (img > 190) & mask;
    EXPECT_GT(cv::countNonZero(grey), 0.95 * inside) << "end " << end;
    EXPECT_GT(inside, 0.03 * 0.05 * 700 * 700 / 0.85 / 0.85);  // at least the 3 x 5 cm jaw footprint, roughly
  }
  RenderOptions bad = r;
  bad.gripper_overlap = 0.07;  // longer than the jaw
  EXPECT_THROW(CableCamera(cam, bad), std::invalid_argument);
  RenderOptions off;
  EXPECT_TRUE(CableCamera(cam, off).gripper_silhouette(line, 0).empty());
}

TEST(CableCamera, LightingVariesSlowlyWithinItsAmplitude) {
  double lo = 9, hi = -9, glo = 9, ghi = -9, max_rate = 0;
  Lighting prev = lighting_at(0.0, 0.15, 0.05, 60.0, 7);
  for (double t = 0.1; t <= 180.0; t += 0.1) {
    const Lighting l = lighting_at(t, 0.15, 0.05, 60.0, 7);
    lo = std::min(lo, l.gain);
    hi = std::max(hi, l.gain);
    glo = std::min(glo, l.gradient);
    ghi = std::max(ghi, l.gradient);
    max_rate = std::max(max_rate, std::abs(l.gain - prev.gain) / 0.1);
    prev = l;
  }
  EXPECT_GE(lo, 0.85 - 1e-12);
  EXPECT_LE(hi, 1.15 + 1e-12);
  EXPECT_GT(hi - lo, 0.29);  // it does drift over three periods
  EXPECT_GE(glo, -0.05 - 1e-12);
  EXPECT_LE(ghi, 0.05 + 1e-12);
  EXPECT_LE(max_rate, 2 * M_PI * 0.15 / 60.0 + 1e-6);  // slow: <= 1.6 %/s
  EXPECT_THROW(lighting_at(0.0, 0.1, 0.0, 0.0, 1), std::invalid_argument);

  // Rendered: the table's brightness follows the gain, the gradient tilts it left to right.
  CameraOptions cam;
  cam.width = 320;
  cam.height = 240;
  RenderOptions r;
  r.noise_sd = 0;
  r.shot_noise_gain = 0;
  CableCamera c(cam, r);
  const auto away = straight_line(-0.01, 0.01, 0.3, 5);  // outside the view
  cv::Mat flat, bright, tilted;
  c.render(away, &flat);
  c.set_lighting({1.15, 0.0});
  c.render(away, &bright);
  EXPECT_NEAR(cv::mean(bright)[0] / cv::mean(flat)[0], 1.15, 0.005);
  c.set_lighting({1.0, 0.05});
  c.render(away, &tilted);
  const cv::Rect left(0, 0, 40, 240), right(280, 0, 40, 240);
  EXPECT_NEAR(cv::mean(tilted(left))[0] / cv::mean(flat(left))[0], 1.0 - 0.05 * 140.0 / 160.0, 0.01);
  EXPECT_NEAR(cv::mean(tilted(right))[0] / cv::mean(flat(right))[0], 1.0 + 0.05 * 140.0 / 160.0, 0.01);
  EXPECT_THROW(c.set_lighting({0.0, 0.0}), std::invalid_argument);
}

}  // namespace
}  // namespace pliant::hwsim
