// Rendering cost of one 1936x1456 frame (mono8, bgr8) vs the raw per-pixel noise pass alone.
#include <benchmark/benchmark.h>

#include "hwsim/cable_bench/cable_camera.hpp"
#include "hwsim/cable_bench/dual_gripper_bench.hpp"

using namespace pliant::hwsim;

static void BM_Render(benchmark::State& state) {
  RenderOptions r;
  r.color = state.range(0) != 0;
  CableCamera cam(CameraOptions{}, r);
  DualGripperBench bench{DualGripperOptions{}};
  std::vector<Eigen::Vector2d> c;
  bench.cable().nodes(&c);
  cv::Mat img;
  for (auto _ : state) cam.render(c, &img);
}
BENCHMARK(BM_Render)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// Baseline: copying a frame-sized float buffer to 8 bits (no cable, no noise).
static void BM_BaselineConvert(benchmark::State& state) {
  cv::Mat f(1456, 1936, CV_32F, cv::Scalar(185.0)), o;
  for (auto _ : state) f.convertTo(o, CV_8U);
}
BENCHMARK(BM_BaselineConvert)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
