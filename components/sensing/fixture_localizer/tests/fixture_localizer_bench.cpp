// Per-frame cost of the fixture localizer at 1936x1456 mono8 with the plate and 3 pins:
// steady state (markers in their crops, pins refined in place, tracked cable ROI), a searching
// frame (full-frame ArUco + Hough, whole-frame contour), against the camera_contours pipeline
// alone on the same frame (the baseline: what the localizer adds). One OpenCV thread, as the
// component runs.
#include <benchmark/benchmark.h>

#include <opencv2/core/utility.hpp>

#include <cmath>

#include "hwsim/cable_bench/cable_camera.hpp"
#include "sensing/fixture_localizer/fixture_localizer.hpp"

using namespace pliant;

namespace {
struct Scene {
  cv::Mat img;
  sensing::GripperPoses g;
};
Scene scene(bool fixtures = true) {
  hwsim::TableFixtures f;
  if (fixtures) f.pins = {{-0.10, 0.05, 0.010}, {0.0, 0.08, 0.012}, {0.08, -0.04, 0.015}};
  if (fixtures) f.markers = hwsim::default_calibration_markers();
  hwsim::RenderOptions r;
  r.draw_grippers = true;
  std::vector<Eigen::Vector2d> c;
  for (int i = 0; i <= 400; ++i) c.emplace_back(-0.20 + 0.001 * i, -0.17 + 0.04 * std::sin(3.14159 * i / 400.0));
  Scene s;
  s.img = hwsim::render_routing_frame(hwsim::routing_camera_options(), r, f, c);
  s.g = {cv::Point2d(c.front().x(), c.front().y()), cv::Point2d(c.back().x(), c.back().y())};
  return s;
}
sensing::LocalizerOptions options() {
  sensing::LocalizerOptions o;
  o.expected_pins = 3;
  o.contour.K = 200;
  return o;
}
}  // namespace

static void BM_LocalizerTracked(benchmark::State& state) {
  cv::setNumThreads(1);
  const Scene s = scene();
  sensing::FixtureLocalizer loc(options());
  double t = 0;
  if (!loc.process(s.img, t, s.g).ok()) state.SkipWithError("first frame not ok");
  for (auto _ : state) {
    t += 0.03;
    auto v = loc.process(s.img, t, s.g);
    benchmark::DoNotOptimize(v);
  }
}
BENCHMARK(BM_LocalizerTracked)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

static void BM_LocalizerSearching(benchmark::State& state) {
  cv::setNumThreads(1);
  const Scene s = scene();
  for (auto _ : state) {
    sensing::FixtureLocalizer loc(options());
    auto v = loc.process(s.img, 0.0, s.g);
    benchmark::DoNotOptimize(v);
  }
}
BENCHMARK(BM_LocalizerSearching)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

// Baseline: the contour pipeline alone (tracked), on the same cable without pins and plate.
static void BM_ContourPipelineAlone(benchmark::State& state) {
  cv::setNumThreads(1);
  const Scene s = scene(false);
  sensing::ContourOptions o;
  o.K = 200;
  sensing::ContourExtractor ex(o);
  ex.extract(s.img);
  for (auto _ : state) {
    auto r = ex.extract(s.img);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_ContourPipelineAlone)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

BENCHMARK_MAIN();
