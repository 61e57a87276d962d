// The renderer's frames are pinned byte for byte: a sequence of full-size bench frames (the
// cable moving between frames, grippers drawn, lighting drifting, a garbage frame and a frame
// with two cables in between), a bgr8 frame, a routing frame (pins and markers) and a region
// frame (the dough camera), each by its FNV-1a hash. The hashes were taken with the renderer
// before its speed-up of 2026-12-21 (full-frame copy per frame, scalar noise pass): the faster
// one (only the changed region redrawn, AVX2 noise pass) must give the same frames. The
// scalar and the AVX2 noise passes are compared with each other on the same frames.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "hwsim/cable_bench/cable_camera.hpp"
#include "hwsim/cable_bench/edge_band_distance.hpp"
#include "hwsim/cable_bench/tests/dough_camera_options.hpp"

#include <opencv2/imgproc.hpp>
#include <random>

namespace pliant::hwsim {
namespace {

std::uint64_t fnv1a(const cv::Mat& m) {
  std::uint64_t h = 1469598103934665603ull;
  for (int y = 0; y < m.rows; ++y) {
    const std::uint8_t* p = m.ptr<std::uint8_t>(y);
    for (std::size_t i = 0; i < m.cols * m.elemSize(); ++i) {
      h ^= p[i];
      h *= 1099511628211ull;
    }
  }
  return h;
}

// A bowed cable between two gripper positions, shifted by `t` (s of motion at ~1 cm/s).
std::vector<Eigen::Vector2d> cable_at(double t) {
  std::vector<Eigen::Vector2d> c;
  const int n = 101;
  for (int i = 0; i < n; ++i) {
    const double u = static_cast<double>(i) / (n - 1);
    c.emplace_back(-0.17 + 0.34 * u + 0.01 * t, 0.06 * std::sin(M_PI * u) * (1.0 + 0.2 * t) - 0.005 * t);
  }
  return c;
}

// Renders the sequence; returns the hash of each frame.
std::vector<std::uint64_t> bench_sequence(bool simd) {
  RenderOptions r;
  r.draw_grippers = true;
  r.seed = 3;
  r.simd = simd;
  CableCamera cam(CameraOptions{}, r);
  std::vector<std::uint64_t> h;
  cv::Mat img;
  for (int k = 0; k < 5; ++k) {
    cam.set_lighting(lighting_at(0.03 * k, 0.10, 0.05, 60.0, 3));
    if (k == 2) {
      cam.render(std::vector<const std::vector<Eigen::Vector2d>*>{}, &img);  // no cable
    } else if (k == 3) {
      const auto a = cable_at(k), b = cable_at(-k);
      cam.render(std::vector<const std::vector<Eigen::Vector2d>*>{&a, &b}, &img);
    } else {
      cam.render(cable_at(k), &img);
    }
    h.push_back(fnv1a(img));
  }
  return h;
}

std::vector<std::uint64_t> other_frames(bool simd) {
  std::vector<std::uint64_t> h;
  cv::Mat img;
  CameraOptions small;  // a quarter of the pixels: the same code, a cheaper test
  small.width = 968;
  small.height = 728;
  small.focal_px = 1000.0;
  {
    RenderOptions r;
    r.color = true;
    r.draw_grippers = true;
    r.simd = simd;
    CableCamera cam(small, r);
    cam.set_lighting({1.07, -0.03});
    cam.render(cable_at(1), &img);
    h.push_back(fnv1a(img));
  }
  {
    TableFixtures f;
    f.pins = {{-0.12, 0.05, 0.010}, {0.02, -0.06, 0.012}};
    f.markers = default_calibration_markers();
    RenderOptions r;
    r.simd = simd;
    h.push_back(fnv1a(render_routing_frame(routing_camera_options(), r, f, cable_at(0), {0.95, 0.02})));
  }
  {
    RenderOptions r;
    r.simd = simd;
    CableCamera cam(small, r);
    cam.render(cable_at(0), &img);  // a cable first: the region frame must not keep it
    cam.render_regions({{{-0.05, -0.04}, {0.06, -0.05}, {0.04, 0.05}, {-0.06, 0.03}}}, 120.0, &img);
    h.push_back(fnv1a(img));
  }
  return h;
}

// The dough camera's frames (hwsim/dough_bench: 1024 x 768, f 1400 px, 0.5003 m over the table,
// straight down, 215 DN): a squeezed 72-node disc moving between frames, then a concave star
// beside a triangle (rows that cross four edges, two regions overlapping in one patch), then a
// region with a vertex on a pixel centre and an edge along a pixel row (the exact-distance
// band's degenerate cases).
std::vector<std::uint64_t> region_frames(bool simd) {
  const CameraOptions c = testing::dough_camera_options();
  RenderOptions r;
  r.seed = 7;
  r.simd = simd;
  CableCamera cam(c, r);
  std::vector<std::uint64_t> h;
  cv::Mat img;
  for (int k = 0; k < 3; ++k) {
    std::vector<Eigen::Vector2d> disc;
    const double s = 1.0 + 0.02 * k;
    for (int i = 0; i < 72; ++i) {
      const double a = 2.0 * M_PI * i / 72;
      disc.emplace_back(0.001 * k + 0.04 * s * std::cos(a), 0.04 / s * std::sin(a) - 0.0005 * k);
    }
    cam.render_regions({disc}, 215.0, &img);
    h.push_back(fnv1a(img));
  }
  std::vector<Eigen::Vector2d> star, tri{{0.03, 0.02}, {0.07, 0.025}, {0.05, 0.06}};
  for (int i = 0; i < 10; ++i) {
    const double a = 2.0 * M_PI * i / 10, rad = i % 2 ? 0.015 : 0.045;
    star.emplace_back(rad * std::cos(a), rad * std::sin(a));
  }
  cam.render_regions({star, tri}, 180.0, &img);
  h.push_back(fnv1a(img));
  // Pixel centre (512, 384) is the principal point; at 0.5003 m one pixel is 0.5003/1400 m.
  const double px = 0.5003 / 1400.0;
  cam.render_regions({{{0.0, 0.0}, {40 * px, 0.0}, {40 * px, 30 * px}, {10.5 * px, 20.25 * px}}}, 215.0, &img);
  h.push_back(fnv1a(img));
  return h;
}

std::string hex(const std::vector<std::uint64_t>& v) {
  std::string s;
  for (auto x : v) {
    char b[24];
    std::snprintf(b, sizeof b, "0x%016llxull, ", static_cast<unsigned long long>(x));
    s += b;
  }
  return s;
}

// Frames of the renderer before the speed-up (same seeds, same calls).
const std::vector<std::uint64_t> kBenchSequence = {0xfda62d5c48bd4f60ull, 0xa6242916aec35fabull, 0x04a0b22ec7022814ull,
                                                  0xfb7f1074d44064b6ull, 0x45763103f25eea26ull};
const std::vector<std::uint64_t> kOtherFrames = {0xdb2d4534f63fc840ull, 0x517b9c6ba2fac0d5ull, 0xd123ccca67825551ull};
// Taken with render_regions' per-pixel cv::pointPolygonTest in the edge band (before 2026-12-21 18:30).
const std::vector<std::uint64_t> kRegionFrames = {0x60bef91b1d054764ull, 0x2496bf482022744dull, 0x6127b2f689a96aeeull,
                                                  0x51c6f718217c2247ull, 0x6edfda2351a8950eull};

TEST(CableCameraFrames, IdenticalToTheRendererBeforeTheSpeedUp) {
  const auto seq = bench_sequence(true);
  const auto other = other_frames(true);
  EXPECT_EQ(seq, kBenchSequence) << hex(seq);
  EXPECT_EQ(other, kOtherFrames) << hex(other);
}

TEST(CableCameraFrames, RegionFramesIdenticalToThePerPixelPolygonTest) {
  const auto f = region_frames(true);
  EXPECT_EQ(f, kRegionFrames) << hex(f);
  EXPECT_EQ(region_frames(false), f);
}

TEST(CableCameraFrames, ScalarAndSimdNoisePassesAgree) {
  EXPECT_EQ(bench_sequence(false), bench_sequence(true));
  EXPECT_EQ(other_frames(false), other_frames(true));
}

// The region renderer's edge-band distance against OpenCV's, at every pixel centre within 12 px
// of a polygon's bounding box (the band is within ~6 px of an edge; beyond 7 px the fallback to
// OpenCV answers): the same double, bit for bit (a zero may differ in sign only: OpenCV stops
// counting crossings there). Polygons: discs of 72 nodes like the dough's, jittered stars with
// reflex vertices, and polygons on the pixel grid (vertices on pixel centres, edges along rows
// and columns: the degenerate ties).
TEST(EdgeBandDistance, EqualsPointPolygonTestBitForBit) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> jitter(-0.5f, 0.5f);
  std::vector<std::vector<cv::Point2f>> polys;
  for (int k = 0; k < 4; ++k) {
    std::vector<cv::Point2f> p;
    for (int i = 0; i < 72; ++i) {
      const double a = 2.0 * M_PI * i / 72;
      p.emplace_back(static_cast<float>(60 + 40 * (1 + 0.1 * k) * std::cos(a)) + 0.1f * jitter(rng),
                     static_cast<float>(60 + 40 / (1 + 0.1 * k) * std::sin(a)) + 0.1f * jitter(rng));
    }
    polys.push_back(p);
  }
  for (int k = 0; k < 4; ++k) {
    std::vector<cv::Point2f> p;
    for (int i = 0; i < 14; ++i) {
      const double a = 2.0 * M_PI * i / 14, r = i % 2 ? 12 + 2 * k : 40;
      p.emplace_back(static_cast<float>(60 + r * std::cos(a)) + jitter(rng), static_cast<float>(60 + r * std::sin(a)) + jitter(rng));
    }
    polys.push_back(p);
  }
  polys.push_back({{20, 20}, {80, 20}, {80, 70}, {50, 40}, {20, 70}});
  polys.push_back({{30.5f, 20}, {90, 20.5f}, {60, 20.5f}, {60, 80}});
  long compared = 0;
  for (const auto& p : polys) {
    const int rows = 130;
    const detail::EdgeBandDistance d(p, rows);
    const cv::Rect box = cv::boundingRect(p);
    for (int y = std::max(0, box.y - 12); y < std::min(rows, box.y + box.height + 12); ++y)
      for (int x = box.x - 12; x < box.x + box.width + 12; ++x) {
        const double ours = d(x, y), cv_ = cv::pointPolygonTest(p, cv::Point2f(float(x), float(y)), true);
        if (cv_ == 0.0) {
          ASSERT_EQ(ours, 0.0) << x << " " << y;
        } else {
          ASSERT_EQ(std::memcmp(&ours, &cv_, sizeof ours), 0) << x << " " << y << ": " << ours << " against " << cv_;
        }
        ++compared;
      }
  }
  EXPECT_GT(compared, 90000);
}

}  // namespace
}  // namespace pliant::hwsim
