// Per-frame contour extraction at 1936x1456 (mono8) vs a raw threshold + findContours pass
// (the author's dloContour pipeline without ordering/resampling) on the same frame.
#include <benchmark/benchmark.h>

#include <opencv2/imgproc.hpp>

#include <random>

#include "hwsim/cable_bench/cable_camera.hpp"
#include "hwsim/cable_bench/dual_gripper_bench.hpp"
#include "sensing/camera_contours/contour_extractor.hpp"

using namespace pliant;

static cv::Mat frame(bool color) {
  hwsim::RenderOptions r;
  r.color = color;
  hwsim::CableCamera cam(hwsim::CameraOptions{}, r);
  std::mt19937_64 rng(1);
  const auto t = hwsim::DualGripperBench::draw_target(hwsim::DualGripperOptions{}, rng, 0.15, 0.5, 200, nullptr);
  cv::Mat img;
  cam.render(t.centreline, &img);
  return img;
}

static void BM_Extract(benchmark::State& state) {
  const cv::Mat img = frame(false);
  sensing::ContourOptions o;
  o.subpixel = state.range(0) != 0;
  o.max_jump_px = 0;
  sensing::ContourExtractor ex(o);
  for (auto _ : state) {
    auto r = ex.extract(img);
    if (!r.ok()) state.SkipWithError(r.reason.c_str());
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_Extract)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond);

static void BM_BaselineThresholdFindContours(benchmark::State& state) {
  const cv::Mat img = frame(false);
  cv::Mat bin;
  std::vector<std::vector<cv::Point>> contours;
  for (auto _ : state) {
    cv::threshold(img, bin, 99, 255, cv::THRESH_BINARY_INV);
    cv::findContours(bin, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
    benchmark::DoNotOptimize(contours);
  }
}
BENCHMARK(BM_BaselineThresholdFindContours)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
