// Per-frame contour extraction at 1936x1456 (mono8): the whole frame (first frame, fallback)
// and the tracked ROI (steady state), vs a raw threshold + findContours pass (the author's
// dloContour pipeline without ordering/resampling) on the same frame. CPU time is the whole
// process's (OpenCV's worker threads included: on a 2-core machine shared with the camera
// renderer they are not free).
#include <benchmark/benchmark.h>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include <cstring>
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

// The cable deployment's first frames: the bench's start shape, its grippers drawn, its noise
// seed (seed 1 + 1), mono8 (cable_bench's defaults).
static cv::Mat deployment_frame() {
  hwsim::RenderOptions r;
  r.draw_grippers = true;
  r.seed = 2;
  hwsim::CableCamera cam(hwsim::CameraOptions{}, r);
  hwsim::DualGripperBench bench(hwsim::DualGripperOptions{});
  std::vector<Eigen::Vector2d> nodes;
  bench.cable().nodes(&nodes);
  cv::Mat img;
  cam.render(nodes, &img);
  return img;
}

// Per-stage wall time (ms per frame, ContourStageTimes) as counters.
struct StageCounters {
  sensing::ContourStageTimes sum;
  int n = 0;
  void add(const sensing::ContourStageTimes& t) {
    sum.segmentation += t.segmentation;
    sum.morphology += t.morphology;
    sum.labelling += t.labelling;
    sum.thinning += t.thinning;
    sum.path += t.path;
    sum.geometry += t.geometry;
    sum.rest += t.rest;
    ++n;
  }
  void report(benchmark::State& state) const {
    if (n == 0) return;
    state.counters["seg_ms"] = sum.segmentation / n;
    state.counters["morph_ms"] = sum.morphology / n;
    state.counters["label_ms"] = sum.labelling / n;
    state.counters["thin_ms"] = sum.thinning / n;
    state.counters["path_ms"] = sum.path / n;
    state.counters["geom_ms"] = sum.geometry / n;
    state.counters["rest_ms"] = sum.rest / n;
  }
};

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
// Args: subpixel (1/0), OpenCV threads (0 = default, 1 = the component's default), frame
// (0: a drawn target without grippers, 1: the deployment's start frame with grippers).
static void BM_ExtractTrackedRoi(benchmark::State& state) {
  const Threads threads(static_cast<int>(state.range(1)));
  const cv::Mat img = state.range(2) ? deployment_frame() : frame(false);
  sensing::ContourOptions o;
  o.subpixel = state.range(0) != 0;
  sensing::ContourExtractor ex(o);
  if (!ex.extract(img).ok()) state.SkipWithError("first frame not found");
  double area = 0;
  StageCounters stages;
  for (auto _ : state) {
    auto r = ex.extract(img);
    if (!r.ok() || r.search != sensing::ContourSearch::kTrackedRoi) state.SkipWithError("not tracked");
    area = static_cast<double>(r.searched.area()) / img.total();
    stages.add(r.times);
    benchmark::DoNotOptimize(r);
  }
  state.counters["searched_fraction"] = area;
  stages.report(state);
}
BENCHMARK(BM_ExtractTrackedRoi)
    ->Args({1, 0, 0})
    ->Args({1, 1, 0})
    ->Args({0, 0, 0})
    ->Args({1, 1, 1})
    ->MeasureProcessCPUTime()
    ->Unit(benchmark::kMillisecond);

// The same tracked frame with the caches evicted before each one (a 32 MiB write between frames,
// not timed): in the deployment the bench's renderer and the frame's delivery run between two
// extractions, so the stages meet cold caches there (thinning 1.4 ms in the deployment against
// 0.6 ms on the hot benchmark). Args: frame as BM_ExtractTrackedRoi.
static void BM_ExtractTrackedRoiCold(benchmark::State& state) {
  cv::setNumThreads(1);
  const cv::Mat img = state.range(0) ? deployment_frame() : frame(false);
  sensing::ContourOptions o;
  sensing::ContourExtractor ex(o);
  if (!ex.extract(img).ok()) state.SkipWithError("first frame not found");
  std::vector<std::uint8_t> evict(32u << 20);
  StageCounters stages;
  std::uint8_t v = 0;
  for (auto _ : state) {
    state.PauseTiming();
    std::memset(evict.data(), ++v, evict.size());
    benchmark::DoNotOptimize(evict.data());
    state.ResumeTiming();
    auto r = ex.extract(img);
    if (!r.ok() || r.search != sensing::ContourSearch::kTrackedRoi) state.SkipWithError("not tracked");
    stages.add(r.times);
    benchmark::DoNotOptimize(r);
  }
  stages.report(state);
}
BENCHMARK(BM_ExtractTrackedRoiCold)->Arg(1)->MeasureProcessCPUTime()->Unit(benchmark::kMillisecond);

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
