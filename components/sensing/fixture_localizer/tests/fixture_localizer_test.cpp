// fixture_localizer on frames rendered by the cable bench's camera with pins and the ArUco plate
// (hwsim::TableFixtures): calibration accuracy (mm on the plane), pin centres within 1 px of the
// true projection of their top faces (issue 16), contact state of a cable wrapped around a pin
// (touching, side, wrap angle), and the bad-input verdicts.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>

#include "hwsim/cable_bench/cable_camera.hpp"
#include "sensing/fixture_localizer/fixture_localizer.hpp"

namespace pliant::sensing {
namespace {

using hwsim::CableCamera;
using hwsim::CameraOptions;
using hwsim::RenderOptions;
using hwsim::TableFixtures;
constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

RenderOptions render_options(std::uint64_t seed = 1) {
  RenderOptions r;
  r.draw_grippers = true;
  r.seed = seed;
  return r;
}

TableFixtures fixtures(const std::vector<hwsim::Pin>& pins, bool markers = true) {
  TableFixtures f;
  f.pins = pins;
  if (markers) f.markers = hwsim::default_calibration_markers();
  return f;
}

LocalizerOptions options(int pins) {
  LocalizerOptions o;
  o.expected_pins = pins;
  o.contour.K = 200;
  return o;
}

// A cable along a gentle arc in the front of the table, clear of the pins of the layouts below.
std::vector<Eigen::Vector2d> free_cable() {
  std::vector<Eigen::Vector2d> c;
  for (int i = 0; i <= 400; ++i) {
    const double s = i / 400.0;
    c.emplace_back(-0.20 + 0.40 * s, -0.17 + 0.04 * std::sin(kPi * s));
  }
  return c;
}

// A cable that arrives straight, wraps `psi` (rad, > 0 anticlockwise, < 0 clockwise) around a
// pin of radius R (the axis at R + D/2 from the centre) starting at polar angle phi0, and leaves
// straight: lead-in L1, lead-out L2 (m); 0.5 mm steps.
struct Wrapped {
  std::vector<Eigen::Vector2d> c;
  double arc_start = 0.0;  // m from the F end
};
Wrapped wrapped(const Eigen::Vector2d& pin, double R, double D, double phi0, double psi, double L1, double L2) {
  const double rho = R + 0.5 * D, sgn = psi >= 0 ? 1.0 : -1.0;
  const Eigen::Vector2d a = pin + rho * Eigen::Vector2d(std::cos(phi0), std::sin(phi0));
  const Eigen::Vector2d t0 = sgn * Eigen::Vector2d(-std::sin(phi0), std::cos(phi0));
  const double phi1 = phi0 + psi;
  const Eigen::Vector2d b = pin + rho * Eigen::Vector2d(std::cos(phi1), std::sin(phi1));
  const Eigen::Vector2d t1 = sgn * Eigen::Vector2d(-std::sin(phi1), std::cos(phi1));
  Wrapped w;
  const double ds = 0.0005;
  for (double s = L1; s > 0; s -= ds) w.c.push_back(a - s * t0);
  const int n = std::max(1, static_cast<int>(std::abs(psi) * rho / ds));
  for (int k = 0; k <= n; ++k) {
    const double ph = phi0 + psi * k / n;
    w.c.push_back(pin + rho * Eigen::Vector2d(std::cos(ph), std::sin(ph)));
  }
  for (double s = ds; s <= L2; s += ds) w.c.push_back(b + s * t1);
  w.arc_start = L1;
  return w;
}

GripperPoses ends(const std::vector<Eigen::Vector2d>& c) {
  return {cv::Point2d(c.front().x(), c.front().y()), cv::Point2d(c.back().x(), c.back().y())};
}

TEST(FixtureLocalizer, MarkerDesignParsesAndRefusesBadEntries) {
  const auto d = parse_marker_design(default_marker_design());
  ASSERT_EQ(d.size(), 4u);
  EXPECT_EQ(d[2].id, 2);
  EXPECT_DOUBLE_EQ(d[2].center.x, 0.30);
  EXPECT_DOUBLE_EQ(d[2].center.y, 0.21);
  // The bench's plate is the same (hwsim::default_calibration_markers).
  const auto bench = hwsim::default_calibration_markers();
  ASSERT_EQ(bench.size(), d.size());
  for (std::size_t i = 0; i < d.size(); ++i) {
    EXPECT_EQ(bench[i].id, d[i].id);
    EXPECT_DOUBLE_EQ(bench[i].x, d[i].center.x);
    EXPECT_DOUBLE_EQ(bench[i].y, d[i].center.y);
    EXPECT_DOUBLE_EQ(bench[i].side, d[i].side);
  }
  // Corner 0 at (-x, +y), clockwise in the bench frame seen from above.
  const cv::Point2d c0 = marker_corner(d[0], 0, 0), c1 = marker_corner(d[0], 1, 0);
  EXPECT_DOUBLE_EQ(c0.x, -0.32);
  EXPECT_DOUBLE_EQ(c0.y, -0.19);
  EXPECT_DOUBLE_EQ(c1.x, -0.28);
  auto msg = [](const std::vector<double>& v) {
    try {
      parse_marker_design(v);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(msg({0, 0, 0, 0.04, 1, 1, 0, 0.04, 2, 0}).find("multiple of 4"), std::string::npos);
  EXPECT_NE(msg({0, 0, 0, 0.04, 0, 1, 0, 0.04, 2, 0, 1, 0.04}).find("repeated"), std::string::npos);
  EXPECT_NE(msg({0, 0, 0, 0.04, 1, 1, 0, -0.04, 2, 0, 1, 0.04}).find("entry 1: side"), std::string::npos);
  EXPECT_NE(msg({0, 0, 0, 0.04, 60, 1, 0, 0.04, 2, 0, 1, 0.04}).find("0..49"), std::string::npos);
  EXPECT_NE(msg({0, 0, 0, 0.04, 1, 1, 0, 0.04}).find("at least 3"), std::string::npos);
}

TEST(FixtureLocalizer, CircleFitRecoversACircleFromNoisyArcs) {
  std::vector<cv::Point2d> pts;
  cv::RNG rng(3);
  for (int k = 0; k < 40; ++k) {
    const double th = 1.5 * kPi * k / 40;  // three quarters of the circle
    pts.emplace_back(100.3 + 25.7 * std::cos(th) + rng.gaussian(0.1), 50.2 + 25.7 * std::sin(th) + rng.gaussian(0.1));
  }
  const CircleFit f = fit_circle(pts);
  ASSERT_TRUE(f.ok);
  EXPECT_NEAR(f.center.x, 100.3, 0.05);
  EXPECT_NEAR(f.center.y, 50.2, 0.05);
  EXPECT_NEAR(f.radius, 25.7, 0.05);
  EXPECT_NEAR(f.rms, 0.1, 0.03);
  EXPECT_FALSE(fit_circle({{0, 0}, {1, 1}}).ok);
}

// contacts_along on exact polylines: the band's lead-in correction makes psi exact for a cable
// that leaves the pin straight; side by the walking direction; a cable 5 mm off: not touching.
TEST(FixtureLocalizer, ContactsAlongExactPolylines) {
  const double R = 0.012, D = 0.008;
  PinEstimate pin;
  pin.id = 0;
  pin.center_m = cv::Point2d(0.05, 0.02);
  pin.radius_m = R;
  struct Case {
    double psi, phi0;
  } cases[] = {{90 * kDeg, -90 * kDeg}, {-180 * kDeg, 0}, {250 * kDeg, 180 * kDeg}, {20 * kDeg, 45 * kDeg}};
  for (const auto& k : cases) {
    const Wrapped w = wrapped(Eigen::Vector2d(0.05, 0.02), R, D, k.phi0, k.psi, 0.12, 0.10);
    std::vector<cv::Point2d> c;
    for (std::size_t i = 0; i < w.c.size(); i += 6) c.emplace_back(w.c[i].x(), w.c[i].y());  // 3 mm steps
    const auto r = contacts_along(c, {pin}, 0.5 * D, 0.002, 0.004, 0.01);
    ASSERT_EQ(r.size(), 1u);
    SCOPED_TRACE(::testing::Message() << "psi " << k.psi / kDeg << " deg: measured " << r[0].wrap_angle / kDeg);
    EXPECT_TRUE(r[0].touching);
    EXPECT_EQ(r[0].side, k.psi > 0 ? 1 : -1);
    EXPECT_NEAR(r[0].wrap_angle, std::abs(k.psi), 2.0 * kDeg);
    EXPECT_NEAR(r[0].arc_start, 0.01 + w.arc_start, 0.003);
    EXPECT_NEAR(r[0].min_gap, 0.0, 0.0005);
  }
  // A straight cable 5 mm clear of the pin.
  std::vector<cv::Point2d> line;
  for (int i = 0; i <= 100; ++i) line.emplace_back(-0.05 + 0.002 * i, 0.02 - (R + 0.5 * D + 0.005));
  const auto r = contacts_along(line, {pin}, 0.5 * D, 0.002, 0.004, 0.0);
  EXPECT_FALSE(r[0].touching);
  EXPECT_EQ(r[0].side, 0);
  EXPECT_NEAR(r[0].min_gap, 0.005, 1e-4);
}

// Calibration from the plate: the homography's error on the table plane, and the heights.
TEST(FixtureLocalizer, CalibratesThePlaneFromTheMarkers) {
  const std::vector<hwsim::Pin> pins{{-0.10, 0.05, 0.010}, {0.08, -0.04, 0.015}};
  CableCamera cam(hwsim::routing_camera_options(), render_options(), fixtures(pins));
  cv::Mat img;
  const auto cable = free_cable();
  cam.render(cable, &img);
  FixtureLocalizer loc(options(2));
  const LocalizerView v = loc.process(img, 0.0, ends(cable));
  ASSERT_TRUE(v.ok()) << v.reason;
  // Every marker of the plate that lies wholly in the frame is found (the routing bench's camera
  // sees all 4; the shape-servo camera pose would cut (-0.30, -0.21) off).
  int inside = 0;
  for (const auto& m : cam.fixtures().markers) {
    bool in = true;
    for (const auto& q : cam.marker_corners_px(m)) in = in && q.x() > 5 && q.y() > 5 && q.x() < 1930 && q.y() < 1450;
    inside += in ? 1 : 0;
  }
  EXPECT_EQ(inside, 4);
  EXPECT_EQ(v.markers_seen, inside);
  EXPECT_LT(v.marker_rms_px, 0.5);
  ASSERT_TRUE(v.height_corrected);
  double worst0 = 0, worst_h = 0, worst_uncorrected = 0;
  for (double h : {0.0, 0.03}) {
    const Eigen::Matrix3d H = cam.plane_homography(h);
    for (double x = -0.28; x <= 0.28; x += 0.04)
      for (double y = -0.20; y <= 0.20; y += 0.04) {
        const Eigen::Vector3d q = H * Eigen::Vector3d(x, y, 1.0);
        const cv::Point2d px(q.x() / q.z(), q.y() / q.z());
        const cv::Point2d m = loc.image_to_bench(px, h);
        const double e = std::hypot(m.x - x, m.y - y);
        (h == 0 ? worst0 : worst_h) = std::max(h == 0 ? worst0 : worst_h, e);
        if (h > 0) {
          const cv::Point2d m0 = loc.image_to_bench(px, 0.0);
          worst_uncorrected = std::max(worst_uncorrected, std::hypot(m0.x - x, m0.y - y));
        }
      }
  }
  std::printf("[ figures ] plane error max %.3f mm (z = 0), %.3f mm at z = 0.03 m (uncorrected %.2f mm); "
              "focal %.1f px (true 2000); markers RMS %.3f px\n",
              1e3 * worst0, 1e3 * worst_h, 1e3 * worst_uncorrected, loc.focal_px(), v.marker_rms_px);
  EXPECT_LT(worst0, 0.0001);   // measured 0.016 mm
  EXPECT_LT(worst_h, 0.0002);  // measured 0.043 mm
  EXPECT_GT(worst_uncorrected, 3 * worst_h);  // the correction is worth having
}

// Pins within 1 px of the true projection of their top faces (issue 16), on several layouts,
// radii and noise seeds; the bench positions within a few mm.
TEST(FixtureLocalizer, PinCentresWithinOnePixelOfTheTrueProjection) {
  const std::vector<std::vector<hwsim::Pin>> layouts{
      {{-0.15, 0.08, 0.010}, {0.0, 0.0, 0.015}, {0.16, 0.10, 0.008}},
      {{-0.22, -0.05, 0.020}, {0.05, 0.12, 0.006}, {0.20, -0.02, 0.012}},
      {{-0.05, 0.05, 0.012}, {0.02, 0.05, 0.010}}};
  const auto cable = free_cable();
  double worst_px = 0, sum_px = 0, worst_m = 0, worst_r = 0;
  int n = 0;
  for (std::size_t l = 0; l < layouts.size(); ++l) {
    CableCamera cam(hwsim::routing_camera_options(), render_options(10 + l), fixtures(layouts[l]));
    FixtureLocalizer loc(options(static_cast<int>(layouts[l].size())));
    cv::Mat img;
    for (int f = 0; f < 2; ++f) {
      cam.render(cable, &img);
      const LocalizerView v = loc.process(img, 0.03 * f, ends(cable));
      ASSERT_TRUE(v.ok()) << "layout " << l << " frame " << f << ": " << v.reason;
      ASSERT_EQ(v.pins.size(), layouts[l].size());
      EXPECT_EQ(v.pins_tracked, f > 0);
      // Numbered by increasing x: the layouts are listed that way.
      for (std::size_t i = 0; i < v.pins.size(); ++i) {
        const auto& truth = layouts[l][i];
        const Eigen::Vector2d t = cam.pin_center_px(truth);
        const double e = std::hypot(v.pins[i].center_px.x - t.x(), v.pins[i].center_px.y - t.y());
        const double em = std::hypot(v.pins[i].center_m.x - truth.x, v.pins[i].center_m.y - truth.y);
        SCOPED_TRACE(::testing::Message() << "layout " << l << " pin " << i << ": " << e << " px, " << em * 1e3
                                          << " mm, radius " << v.pins[i].radius_m * 1e3 << " mm (true "
                                          << truth.radius * 1e3 << ")");
        EXPECT_EQ(v.pins[i].id, static_cast<int>(i));
        EXPECT_LT(e, 1.0);
        EXPECT_LT(em, 0.0005);                                   // measured worst 0.07 mm
        EXPECT_NEAR(v.pins[i].radius_m, truth.radius, 0.0005);  // measured worst 0.18 mm
        worst_px = std::max(worst_px, e);
        worst_m = std::max(worst_m, em);
        worst_r = std::max(worst_r, std::abs(v.pins[i].radius_m - truth.radius));
        sum_px += e;
        ++n;
      }
    }
  }
  std::printf("[ figures ] pin centres: mean %.3f px, worst %.3f px; bench worst %.2f mm; radius worst %.2f mm (%d)\n",
              sum_px / n, worst_px, 1e3 * worst_m, 1e3 * worst_r, n);
  EXPECT_LT(worst_px, 0.5);  // measured worst 0.16 px
}

// Contact state on rendered frames of a cable wrapped around a pin.
TEST(FixtureLocalizer, ContactStateOfAWrappedCable) {
  const double D = RenderOptions{}.cable_diameter;
  struct Case {
    Eigen::Vector2d pin;
    double R, phi0, psi, L2;
  } cases[] = {{{0.02, -0.01}, 0.012, -90 * kDeg, 90 * kDeg, 0.14},
               {{0.02, -0.01}, 0.012, 90 * kDeg, -180 * kDeg, 0.06},
               {{-0.06, 0.04}, 0.015, -120 * kDeg, 150 * kDeg, 0.14},
               {{0.10, 0.02}, 0.010, 200 * kDeg, -60 * kDeg, 0.14}};
  double worst = 0;
  for (const auto& k : cases) {
    const Wrapped w = wrapped(k.pin, k.R, D, k.phi0, k.psi, 0.16, k.L2);
    // A second pin the cable does not touch (pin 1 by x order; the wrapped one is pin 2).
    const std::vector<hwsim::Pin> pins{{k.pin.x() - 0.12, k.pin.y() - 0.10, 0.01}, {k.pin.x(), k.pin.y(), k.R}};
    CableCamera cam(hwsim::routing_camera_options(), render_options(5), fixtures(pins));
    cv::Mat img;
    cam.render(w.c, &img);
    FixtureLocalizer loc(options(2));
    const LocalizerView v = loc.process(img, 0.0, ends(w.c));
    ASSERT_TRUE(v.ok()) << v.reason;
    ASSERT_EQ(v.contacts.size(), 2u);
    const auto& c = v.contacts[1];
    const double err = std::abs(c.wrap_angle - std::abs(k.psi));
    SCOPED_TRACE(::testing::Message() << "psi " << k.psi / kDeg << " deg: measured " << c.wrap_angle / kDeg
                                      << " deg, side " << c.side << ", arc_start " << c.arc_start << " (true "
                                      << w.arc_start << "), gap " << c.min_gap * 1e3 << " mm, D "
                                      << v.cable_diameter_m * 1e3 << " mm");
    EXPECT_TRUE(c.touching);
    EXPECT_EQ(c.side, k.psi > 0 ? 1 : -1);
    EXPECT_LT(err, 10 * kDeg);  // measured worst 6.6 deg (the 180 deg wrap)
    EXPECT_NEAR(c.arc_start, w.arc_start, 0.01);
    EXPECT_FALSE(v.contacts[0].touching);
    EXPECT_EQ(v.contacts[0].side, 0);
    // F first: the view's cable starts at the F gripper's end.
    EXPECT_LT(std::hypot(v.cable_m.front().x - w.c.front().x(), v.cable_m.front().y - w.c.front().y()), 0.05);
    worst = std::max(worst, err);
    std::printf("[ figures ] wrap %.0f deg: measured %.1f deg side %+d, arc_start %.4f m (true %.4f), gap %.2f mm\n",
                k.psi / kDeg, c.wrap_angle / kDeg, c.side, c.arc_start, w.arc_start, c.min_gap * 1e3);
  }
  std::printf("[ figures ] wrap angle worst error %.1f deg\n", worst / kDeg);
}

// The gripper readback decides which end is F.
TEST(FixtureLocalizer, OrdersTheCableFromFToMByTheGrippers) {
  const auto cable = free_cable();
  CableCamera cam(hwsim::routing_camera_options(), render_options(), fixtures({}));
  cv::Mat img;
  cam.render(cable, &img);
  FixtureLocalizer loc(options(0));
  LocalizerView v = loc.process(img, 0.0, ends(cable));
  ASSERT_TRUE(v.ok()) << v.reason;
  EXPECT_LT(v.cable_m.front().x, v.cable_m.back().x);
  const GripperPoses swapped{ends(cable).m, ends(cable).f};
  v = loc.process(img, 0.03, swapped);
  ASSERT_TRUE(v.ok()) << v.reason;
  EXPECT_GT(v.cable_m.front().x, v.cable_m.back().x);
  // No readback: the ends cannot be told apart.
  v = loc.process(img, 0.06, std::nullopt);
  EXPECT_EQ(v.quality, ViewQuality::kCableNotFound);
  EXPECT_NE(v.reason.find("no gripper readback"), std::string::npos) << v.reason;
  // Grippers far from both ends: not the held cable.
  v = loc.process(img, 0.09, GripperPoses{{-0.2, 0.2}, {0.2, 0.2}});
  EXPECT_EQ(v.quality, ViewQuality::kRejected);
  EXPECT_NE(v.reason.find("max_end_distance"), std::string::npos) << v.reason;
}

TEST(FixtureLocalizer, BadFramesGetAQualityAndAReason) {
  const auto cable = free_cable();
  const std::vector<hwsim::Pin> pins{{-0.10, 0.05, 0.010}, {0.0, 0.08, 0.012}, {0.08, -0.04, 0.015}};
  CableCamera cam(hwsim::routing_camera_options(), render_options(), fixtures(pins));
  FixtureLocalizer loc(options(3));
  cv::Mat img;
  // Before any calibration: black, blank, 16-bit, empty.
  cam.render_uniform(0, &img);
  LocalizerView v = loc.process(img, 0.0, ends(cable));
  EXPECT_EQ(v.quality, ViewQuality::kRejected);
  EXPECT_NE(v.reason.find("uniform"), std::string::npos) << v.reason;
  cam.render_uniform(255, &img);
  EXPECT_EQ(loc.process(img, 0.0, ends(cable)).quality, ViewQuality::kRejected);
  v = loc.process(cv::Mat(100, 100, CV_16UC1, cv::Scalar(7)), 0.0, ends(cable));
  EXPECT_EQ(v.quality, ViewQuality::kRejected);
  EXPECT_NE(v.reason.find("pixel type"), std::string::npos) << v.reason;
  EXPECT_EQ(loc.process(cv::Mat(), 0.0, ends(cable)).quality, ViewQuality::kRejected);
  // No plate on the table: no calibration.
  CableCamera bare(hwsim::routing_camera_options(), render_options(), fixtures(pins, false));
  bare.render(cable, &img);
  v = loc.process(img, 0.0, ends(cable));
  EXPECT_EQ(v.quality, ViewQuality::kNoCalibration);
  EXPECT_NE(v.reason.find("none of the 4"), std::string::npos) << v.reason;
  // Calibrated once, the homography is kept without markers for calibration_max_age (5 s).
  cam.render(cable, &img);
  v = loc.process(img, 1.0, ends(cable));
  ASSERT_TRUE(v.ok()) << v.reason;
  bare.render(cable, &img);
  v = loc.process(img, 3.0, ends(cable));
  EXPECT_TRUE(v.ok()) << v.reason;
  EXPECT_NEAR(v.calibration_age_s, 2.0, 1e-9);
  v = loc.process(img, 6.5, ends(cable));
  EXPECT_EQ(v.quality, ViewQuality::kNoCalibration);
  EXPECT_NE(v.reason.find("calibration dropped"), std::string::npos) << v.reason;
  EXPECT_FALSE(loc.calibrated());
  // A pin missing after a good view: PIN_OCCLUDED naming it (pin 2, the middle one in x).
  cam.render(cable, &img);
  ASSERT_TRUE(loc.process(img, 7.0, ends(cable)).ok());
  CableCamera two(hwsim::routing_camera_options(), render_options(), fixtures({pins[0], pins[2]}));
  two.render(cable, &img);
  v = loc.process(img, 7.03, ends(cable));
  EXPECT_EQ(v.quality, ViewQuality::kPinOccluded);
  EXPECT_NE(v.reason.find("2 of 3"), std::string::npos) << v.reason;
  EXPECT_NE(v.reason.find("pin 2 at ("), std::string::npos) << v.reason;
  ASSERT_EQ(v.pins.size(), 2u);
  EXPECT_EQ(v.pins[0].id, 0);
  EXPECT_EQ(v.pins[1].id, 2);
  EXPECT_FALSE(v.cable_m.empty());  // the cable is still reported
  // No cable: CABLE_NOT_FOUND with the pipeline's reason.
  CableCamera table(hwsim::routing_camera_options(), render_options(), fixtures(pins));
  table.render(std::vector<const std::vector<Eigen::Vector2d>*>{}, &img);
  v = loc.process(img, 7.06, ends(cable));
  EXPECT_EQ(v.quality, ViewQuality::kCableNotFound);
  EXPECT_NE(v.reason.find("cable: "), std::string::npos) << v.reason;
  EXPECT_EQ(v.pins.size(), 3u);
  // More pins than expected on a first view: REJECTED listing them.
  FixtureLocalizer two_expected(options(2));
  cam.render(cable, &img);
  v = two_expected.process(img, 0.0, ends(cable));
  EXPECT_EQ(v.quality, ViewQuality::kRejected);
  EXPECT_NE(v.reason.find("3 circles"), std::string::npos) << v.reason;
  // expected_pins -1: any number; the first search's count is then expected (a pin lost later
  // is PIN_OCCLUDED by its number); no pin at all is PIN_OCCLUDED.
  FixtureLocalizer any(options(-1));
  v = any.process(img, 0.0, ends(cable));
  ASSERT_TRUE(v.ok()) << v.reason;
  EXPECT_EQ(v.pins.size(), 3u);
  two.render(cable, &img);
  v = any.process(img, 0.03, ends(cable));
  EXPECT_EQ(v.quality, ViewQuality::kPinOccluded);
  EXPECT_NE(v.reason.find("pin 2 at ("), std::string::npos) << v.reason;
  FixtureLocalizer none(options(-1));
  CableCamera no_pins(hwsim::routing_camera_options(), render_options(), fixtures({}));
  no_pins.render(cable, &img);
  v = none.process(img, 0.0, ends(cable));
  EXPECT_EQ(v.quality, ViewQuality::kPinOccluded);
  EXPECT_NE(v.reason.find("none found"), std::string::npos) << v.reason;
}

// Per-frame cost at 1936 x 1456 mono8 (tracked steady state; the first frame searches).
TEST(FixtureLocalizer, PerFrameCost) {
  const std::vector<hwsim::Pin> pins{{-0.10, 0.05, 0.010}, {0.0, 0.08, 0.012}, {0.08, -0.04, 0.015}};
  CableCamera cam(hwsim::routing_camera_options(), render_options(), fixtures(pins));
  FixtureLocalizer loc(options(3));
  const auto cable = free_cable();
  cv::Mat img;
  cam.render(cable, &img);
  auto t0 = std::chrono::steady_clock::now();
  const LocalizerView v0 = loc.process(img, 0.0, ends(cable));
  ASSERT_TRUE(v0.ok()) << v0.reason;
  std::printf("[ figures ] first frame: calibration %.1f ms, pins %.1f ms, cable %.1f ms\n", v0.ms_calibration,
              v0.ms_pins, v0.ms_cable);
  const double first = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::vector<double> ms;
  for (int i = 1; i <= 5; ++i) {
    t0 = std::chrono::steady_clock::now();
    const LocalizerView v = loc.process(img, 0.03 * i, ends(cable));
    ASSERT_TRUE(v.ok()) << v.reason;
    // Tracked frames stay in the pipeline's tracked ROI (the pins' outlines are masked: before,
    // their dark base edges sent every frame to a whole-frame search, 3x the cost).
    EXPECT_EQ(v.contour.search, ContourSearch::kTrackedRoi) << v.contour.fallback_reason;
    if (i == 5)
      std::printf("[ figures ] tracked frame: calibration %.1f ms, pins %.1f ms, cable %.1f ms (contour search: %s %s)\n",
                  v.ms_calibration, v.ms_pins, v.ms_cable, to_string(v.contour.search), v.contour.fallback_reason.c_str());
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(ms.begin(), ms.end());
  std::printf("[ figures ] per frame: first (searching) %.1f ms, tracked median %.1f ms (wall, this host)\n", first,
              ms[ms.size() / 2]);
}

}  // namespace
}  // namespace pliant::sensing
