// shape_observer: contour, area and dissimilarity from frames of the project's camera renderer
// (hwsim/cable_bench CableCamera::render_regions, the dough bench's camera) against the analytic
// shapes; eq. 4.41 on a hand case; bad frames.
#include <gtest/gtest.h>

#include <cmath>

#include <opencv2/imgproc.hpp>

#include "hwsim/cable_bench/cable_camera.hpp"
#include "sensing/shape_observer/shape_observer.hpp"

namespace pliant::shape_observer {
namespace {

using contact_planner::TargetCurve;

// The dough bench's camera (its defaults): 1024 x 768, f 1400 px, 0.5 m over the table,
// straight down: 0.357 mm per pixel.
hwsim::CameraOptions bench_camera(double height = 0.5) {
  hwsim::CameraOptions c;
  c.width = 1024;
  c.height = 768;
  c.focal_px = 1400.0;
  c.position = {0.0, 0.0, height};
  c.rpy_deg = {0.0, 0.0, 0.0};
  return c;
}
hwsim::RenderOptions bench_render(std::uint64_t seed) {
  hwsim::RenderOptions r;
  r.background_level = 70.0;  // dark table
  r.background_contrast = 10.0;
  r.blur_sigma_px = 1.0;
  r.noise_sd = 2.0;
  r.seed = seed;
  return r;
}
constexpr double kDoughLevel = 215.0;

std::vector<Eigen::Vector2d> ellipse(double a, double b, double cx, double cy, double rot, int n = 720) {
  std::vector<Eigen::Vector2d> p;
  for (int k = 0; k < n; ++k) {
    const double t = 2 * M_PI * k / n;
    const double x = a * std::cos(t), y = b * std::sin(t);
    p.emplace_back(cx + std::cos(rot) * x - std::sin(rot) * y, cy + std::sin(rot) * x + std::cos(rot) * y);
  }
  return p;
}

Observation observe(hwsim::CableCamera& cam, const std::vector<Eigen::Vector2d>& shape, const TargetCurve* target) {
  cv::Mat frame;
  cam.render_regions({shape}, kDoughLevel, &frame);
  const ShapeObserver obs(CameraSpec{}, ObserverOptions{});
  return obs.observe(frame, target);
}

Observation render_and_observe(const std::vector<Eigen::Vector2d>& shape, std::uint64_t seed, const TargetCurve* target,
                               double true_height = 0.5) {
  hwsim::CableCamera cam(bench_camera(true_height), bench_render(seed));
  return observe(cam, shape, target);
}

TEST(ShapeObserver, DiscAndEllipseAreasAgainstTheAnalyticAreas) {
  struct Case {
    double a, b, cx, cy, rot;
  };
  // The undeformed disc, the ellipse target, a deformed off-centre tilted ellipse.
  const Case cases[] = {{0.04, 0.04, 0.0, 0.0, 0.0}, {0.05, 0.032, 0.0, 0.0, 0.0}, {0.046, 0.035, 0.004, -0.003, 0.5}};
  double worst_rel = 0.0;
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    hwsim::CableCamera cam(bench_camera(), bench_render(seed));
    for (const auto& k : cases) {
      const auto o = observe(cam, ellipse(k.a, k.b, k.cx, k.cy, k.rot), nullptr);
      ASSERT_TRUE(o.ok) << o.reason;
      const double analytic = M_PI * k.a * k.b;
      const double rel = std::abs(o.area - analytic) / analytic;
      worst_rel = std::max(worst_rel, rel);
      EXPECT_EQ(o.contour.size(), 360u);
      EXPECT_LE(o.unrefined, o.edge_points / 100) << "sub-pixel edge missing on many contour pixels";
      // Every contour sample lies on the ellipse within a third of a pixel (0.12 mm; measured
      // worst 0.099 mm over these 9 frames, typically 0.06-0.08 mm: single noisy pixels)...
      double worst_r = 0.0;
      for (const auto& p : o.contour) {
        const Eigen::Vector2d q = p - Eigen::Vector2d(k.cx, k.cy);
        const double x = std::cos(k.rot) * q.x() + std::sin(k.rot) * q.y(), y = -std::sin(k.rot) * q.x() + std::cos(k.rot) * q.y();
        worst_r = std::max(worst_r, std::abs(std::hypot(x / k.a, y / k.b) - 1.0) * std::min(k.a, k.b));
      }
      EXPECT_LT(worst_r, 0.12e-3) << "a " << k.a << " b " << k.b << " seed " << seed;
      // ...and anticlockwise.
      EXPECT_GT(polygon_area(o.contour), 0.0);
    }
  }
  std::printf("[shape_observer] worst relative area error %.2e\n", worst_rel);
  // Measured: -5.2e-4 .. -7.1e-4 (a consistent 0.03 px inward edge bias), 3e-6 m^2 of 0.005.
  EXPECT_LT(worst_rel, 1.0e-3);
}

TEST(ShapeObserver, CameraHigherThanItsSpecificationScalesTheArea) {
  // The bench's rig has the camera 0.3 mm higher than its drawing: areas read (0.5/0.5003)^2
  // of the truth, 0.12 % too small. The observer has no way to know: it is the calibration's error budget.
  const auto o = render_and_observe(ellipse(0.04, 0.04, 0, 0, 0), 4, nullptr, 0.5003);
  ASSERT_TRUE(o.ok) << o.reason;
  const double analytic = M_PI * 0.04 * 0.04;
  EXPECT_NEAR(o.area / analytic, std::pow(0.5 / 0.5003, 2), 1.0e-3);
}

TEST(ShapeObserver, DissimilarityOfAHandCase) {
  // Eq. 4.41 by hand: (a + 1 mm, 0) and (0, b + 2 mm) off the ellipse a 0.05, b 0.032: their
  // foot points are the vertices, distances 1 and 2 mm, RMS sqrt(5/2) mm.
  const auto e = TargetCurve::Ellipse(0.05, 0.032);
  EXPECT_NEAR(dissimilarity(e, {{0.051, 0.0}, {0.0, 0.034}}), std::sqrt(2.5) * 1e-3, 1e-9);
  // A circle of radius 0.041 against the circle 0.04: 1 mm everywhere.
  const auto c = TargetCurve::Ellipse(0.04, 0.04);
  EXPECT_NEAR(dissimilarity(c, ellipse(0.041, 0.041, 0, 0, 0, 100)), 1e-3, 1e-9);
  EXPECT_TRUE(std::isnan(dissimilarity(c, {})));
}

TEST(ShapeObserver, MeasuredDissimilarityAgreesWithTheShapes) {
  // The undeformed disc against the ellipse target (the start of every run): the image's
  // figure against eq. 4.41 on the disc itself.
  const auto target = TargetCurve::Ellipse(0.05, 0.032);
  hwsim::CableCamera cam(bench_camera(), bench_render(5));
  for (const auto& shape : {ellipse(0.04, 0.04, 0, 0, 0), ellipse(0.049, 0.0325, 0.0005, 0.0, 0.02)}) {
    const auto o = observe(cam, shape, &target);
    ASSERT_TRUE(o.ok) << o.reason;
    const double truth = dissimilarity(target, resample_closed(shape, 360));
    std::printf("[shape_observer] dissimilarity measured %.4f mm, of the shape %.4f mm\n", o.dissimilarity * 1e3, truth * 1e3);
    // Measured: 6.0909 / 6.0937 mm and 0.6424 / 0.6389 mm (0.003 mm, a hundredth of a pixel).
    EXPECT_NEAR(o.dissimilarity, truth, 0.006e-3);
  }
}

TEST(ShapeObserver, OtsuClassesAreOpenCVsOtsuWithTheClassMeans) {
  // otsu_classes (one histogram pass) against cv::threshold's THRESH_OTSU and masked cv::mean:
  // the disc and a tilted ellipse (two seeds), the table alone, and a uniform-noise image.
  std::vector<cv::Mat> frames;
  hwsim::CableCamera cam(bench_camera(), bench_render(1));
  for (const auto& shape : {ellipse(0.04, 0.04, 0, 0, 0), ellipse(0.05, 0.032, 0.002, -0.001, 0.3)}) {
    cv::Mat f;
    cam.render_regions({shape}, kDoughLevel, &f);
    frames.push_back(f);
  }
  cv::Mat table;
  cam.render_regions({}, kDoughLevel, &table);
  frames.push_back(table);
  cv::Mat noise(97, 131, CV_8UC1);  // odd width: the histogram's tail loop
  cv::randu(noise, 0, 256);
  frames.push_back(noise);
  for (const auto& f : frames) {
    cv::Mat mask;
    const double t = cv::threshold(f, mask, 0, 255, cv::THRESH_BINARY | cv::THRESH_OTSU);
    const GreyClasses c = otsu_classes(f);
    EXPECT_EQ(c.threshold, static_cast<int>(t));
    EXPECT_NEAR(c.bright_mean, cv::mean(f, mask)[0], 1e-9);
    EXPECT_NEAR(c.dark_mean, cv::mean(f, 255 - mask)[0], 1e-9);
  }
  EXPECT_THROW(otsu_classes(cv::Mat(4, 4, CV_8UC3)), std::invalid_argument);
}

TEST(ShapeObserver, FewGlobalFootPointSamplesFindTheSameFootPoints) {
  // The observer's 32 global samples per foot point (ObserverOptions) against 512, for the
  // shapes a run passes through (the disc, half way, near the target, off-centre and tilted)
  // against both targets, 90 contour points each (a point every 4 degrees).
  const auto ell = TargetCurve::Ellipse(0.05, 0.032);
  const auto dia = TargetCurve::Diamond(0.05);
  const int n = ObserverOptions{}.foot_point_samples;
  for (const TargetCurve* target : {&ell, &dia}) {
    for (const auto& shape : {ellipse(0.04, 0.04, 0, 0, 0, 90), ellipse(0.045, 0.036, 0, 0, 0, 90),
                              ellipse(0.0495, 0.0322, 0.0005, -0.0004, 0.02, 90), ellipse(0.046, 0.035, 0.004, -0.003, 0.5, 90)}) {
      EXPECT_NEAR(dissimilarity(*target, shape, n), dissimilarity(*target, shape, 512), 1e-12) << target->description();
    }
  }
}

TEST(ShapeObserver, BadFramesAreRefusedWithAReason) {
  const ShapeObserver obs(CameraSpec{}, ObserverOptions{});
  const auto target = TargetCurve::Ellipse(0.05, 0.032);
  auto o = obs.observe(cv::Mat(480, 640, CV_8UC1, cv::Scalar(70)), &target);
  EXPECT_FALSE(o.ok);
  EXPECT_NE(o.reason.find("specification"), std::string::npos) << o.reason;
  o = obs.observe(cv::Mat(), &target);
  EXPECT_FALSE(o.ok);
  hwsim::CableCamera cam(bench_camera(), bench_render(6));
  cv::Mat frame;
  cam.render_regions({}, kDoughLevel, &frame);  // the table alone
  o = obs.observe(frame, &target);
  EXPECT_FALSE(o.ok);
  EXPECT_NE(o.reason.find("no dough"), std::string::npos) << o.reason;
  cam.render_regions({ellipse(0.2, 0.04, 0.0, 0.0, 0.0)}, kDoughLevel, &frame);  // wider than the view
  o = obs.observe(frame, &target);
  EXPECT_FALSE(o.ok);
  EXPECT_NE(o.reason.find("border"), std::string::npos) << o.reason;
  EXPECT_THROW(ShapeObserver(CameraSpec{}, ObserverOptions{.samples = 2}), std::invalid_argument);
}

}  // namespace
}  // namespace pliant::shape_observer
