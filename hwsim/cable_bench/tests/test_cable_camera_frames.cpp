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
#include <string>
#include <vector>

#include "hwsim/cable_bench/cable_camera.hpp"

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

TEST(CableCameraFrames, IdenticalToTheRendererBeforeTheSpeedUp) {
  const auto seq = bench_sequence(true);
  const auto other = other_frames(true);
  EXPECT_EQ(seq, kBenchSequence) << hex(seq);
  EXPECT_EQ(other, kOtherFrames) << hex(other);
}

TEST(CableCameraFrames, ScalarAndSimdNoisePassesAgree) {
  EXPECT_EQ(bench_sequence(false), bench_sequence(true));
  EXPECT_EQ(other_frames(false), other_frames(true));
}

}  // namespace
}  // namespace pliant::hwsim
