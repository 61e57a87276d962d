// Per-frame contour extraction at 1936x1456 (mono8): the whole frame (first frame, fallback)
// and the tracked ROI (steady state), vs a raw threshold + findContours pass (the author's
// dloContour pipeline without ordering/resampling) on the same frame. CPU time is the whole
// process's (OpenCV's worker threads included: on a 2-core machine shared with the camera
// renderer they are not free).
#include <benchmark/benchmark.h>

#include <opencv2/core/utility.hpp>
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

// OpenCV threads for one benchmark: range(1) = 0 keeps OpenCV's default, n > 0 sets n.
struct Threads {
  explicit Threads(int n) : saved(cv::getNumThreads()) {
    if (n > 0) cv::setNumThreads(n);
  }
  ~Threads() { cv::setNumThreads(saved); }
  int saved;
};

// Whole frame every time (track_roi off): what a first frame or a fallback costs.
// Args: subpixel (1/0), OpenCV threads (0 = default, 1 = the component's default).
static void BM_ExtractFullFrame(benchmark::State& state) {
  const Threads threads(static_cast<int>(state.range(1)));
  const cv::Mat img = frame(false);
  sensing::ContourOptions o;
  o.subpixel = state.range(0) != 0;
  o.max_jump_px = 0;
  o.track_roi = false;
  sensing::ContourExtractor ex(o);
  for (auto _ : state) {
    auto r = ex.extract(img);
    if (!r.ok()) state.SkipWithError(r.reason.c_str());
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_ExtractFullFrame)->Args({1, 0})->Args({1, 1})->Args({0, 0})->MeasureProcessCPUTime()->Unit(benchmark::kMillisecond);

// While tracking (the deployment's steady state): steps 2-5 in the tracked rectangle only.
static void BM_ExtractTrackedRoi(benchmark::State& state) {
  const Threads threads(static_cast<int>(state.range(1)));
  const cv::Mat img = frame(false);
  sensing::ContourOptions o;
  o.subpixel = state.range(0) != 0;
  sensing::ContourExtractor ex(o);
  if (!ex.extract(img).ok()) state.SkipWithError("first frame not found");
  double area = 0;
  for (auto _ : state) {
    auto r = ex.extract(img);
    if (!r.ok() || r.search != sensing::ContourSearch::kTrackedRoi) state.SkipWithError("not tracked");
    area = static_cast<double>(r.searched.area()) / img.total();
    benchmark::DoNotOptimize(r);
  }
  state.counters["searched_fraction"] = area;
}
BENCHMARK(BM_ExtractTrackedRoi)->Args({1, 0})->Args({1, 1})->Args({0, 0})->MeasureProcessCPUTime()->Unit(benchmark::kMillisecond);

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
BENCHMARK(BM_BaselineThresholdFindContours)->MeasureProcessCPUTime()->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
