// Rendering cost of one 1936x1456 frame (mono8, bgr8; AVX2 or scalar sensor pass) against a
// baseline: converting a frame-sized float buffer to 8 bits. Arguments: color, simd.
#include <benchmark/benchmark.h>

#include "hwsim/cable_bench/cable_camera.hpp"
#include "hwsim/cable_bench/dual_gripper_bench.hpp"
#include "hwsim/cable_bench/tests/dough_camera_options.hpp"

using namespace pliant::hwsim;

static void BM_Render(benchmark::State& state) {
  RenderOptions r;
  r.color = state.range(0) != 0;
  r.simd = state.range(1) != 0;
  r.draw_grippers = true;  // as the bench draws them
  CableCamera cam(CameraOptions{}, r);
  DualGripperBench bench{DualGripperOptions{}};
  std::vector<Eigen::Vector2d> c;
  bench.cable().nodes(&c);
  cv::Mat img;
  double t = 0.0;
  for (auto _ : state) {
    cam.set_lighting(lighting_at(t += 0.03, 0.10, 0.05, 60.0, 1));  // the bench's drift
    cam.render(c, &img);
  }
}
BENCHMARK(BM_Render)->Args({0, 1})->Args({0, 0})->Args({1, 1})->Args({1, 0})->Unit(benchmark::kMillisecond);

// The dough camera's frame (hwsim/dough_bench): 1024x768 mono8, f = 1400 px, 0.5003 m over the
// table, straight down, one filled 72-node region (the disc, 0.08 m, slightly squeezed) in 215
// DN; arg simd. The disc moves a little between frames, as in the bench.
static void BM_RenderRegions(benchmark::State& state) {
  const CameraOptions c = testing::dough_camera_options();
  RenderOptions r;
  r.simd = state.range(0) != 0;
  r.seed = 7;
  CableCamera cam(c, r);
  cv::Mat img;
  int k = 0;
  for (auto _ : state) {
    std::vector<Eigen::Vector2d> disc;
    const double s = 1.0 + 0.01 * (k++ % 10);
    for (int i = 0; i < 72; ++i) {
      const double a = 2.0 * M_PI * i / 72;
      disc.emplace_back(0.04 * s * std::cos(a), 0.04 / s * std::sin(a));
    }
    cam.render_regions({disc}, 215.0, &img);
  }
}
BENCHMARK(BM_RenderRegions)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond);

// Baseline: copying a frame-sized float buffer to 8 bits (no cable, no noise).
static void BM_BaselineConvert(benchmark::State& state) {
  cv::Mat f(1456, 1936, CV_32F, cv::Scalar(185.0)), o;
  for (auto _ : state) f.convertTo(o, CV_8U);
}
BENCHMARK(BM_BaselineConvert)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
