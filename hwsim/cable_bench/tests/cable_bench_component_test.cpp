// The cable_bench component in one process (pliant/runtime/testing.hpp), on a small camera:
// the frame period (thesis: 33.3 Hz), the target photograph published once at activation with
// the grippers drawn (and its truth projection on the truth topic only), and the slow lighting
// drift within its documented amplitude, measured on the rendered frames.
#include "hwsim/cable_bench/cable_bench_component.hpp"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include <cmath>
#include <string>
#include <vector>

#include "hwsim/cable_bench/cable_camera.hpp"
#include "pliant/idl/dlo_traits.hpp"
#include "pliant/runtime/testing.hpp"

namespace pliant::hwsim {
namespace {

namespace rt = pliant::runtime;
using rt::testing::ComponentHarness;
using rt::testing::HarnessOptions;

constexpr int kDomain = 217;  // this test's own (issue 14, cable: 216-222)

HarnessOptions options(std::vector<std::pair<std::string, std::string>> extra) {
  HarnessOptions o;
  o.name = "bench";
  o.type = "cable_bench";
  o.domain = kDomain;
  // A small camera (the bench's cable at ~590 px/m) keeps the test fast.
  o.params = {{"width", "480"}, {"height", "360"}, {"focal_px", "500"}, {"target_margin_px", "10"}, {"seed", "3"}};
  o.params.insert(o.params.end(), extra.begin(), extra.end());
  return o;
}

cv::Mat view(const sensing::Image& img) {
  return cv::Mat(static_cast<int>(img.height()), static_cast<int>(img.width()), CV_8UC1,
                 const_cast<std::uint8_t*>(img.data().data()), img.step());
}

double patch_mean(const cv::Mat& m, double x, double y, int r) {
  const cv::Rect box(static_cast<int>(std::lround(x)) - r, static_cast<int>(std::lround(y)) - r, 2 * r + 1, 2 * r + 1);
  return cv::mean(m(box & cv::Rect(0, 0, m.cols, m.rows)))[0];
}

TEST(CableBenchComponent, FramesEvery30msAndTheTargetIsAPhotographWithGrippers) {
  ComponentHarness h(options({{"lighting_amplitude", "0"}, {"lighting_gradient", "0"}}), make_cable_bench);
  h.activate();
  h.run_for(1.0, 0.005);
  const auto frames = h.outputs<sensing::Image>("image");
  ASSERT_GE(frames.size(), 33u);
  ASSERT_LE(frames.size(), 34u);
  for (std::size_t i = 1; i < frames.size(); ++i)
    EXPECT_NEAR(static_cast<double>(frames[i].header().stamp_ns() - frames[i - 1].header().stamp_ns()) * 1e-6, 30.0,
                0.01)
        << "frame " << i;
  // The target: one photograph (latched) and its truth projection, nothing else.
  const auto target = h.outputs<sensing::Image>("target_image");
  ASSERT_EQ(target.size(), 1u);
  EXPECT_EQ(target[0].width(), 480u);
  const auto truth_target = h.outputs<sensing::Contour2D>("truth_target_contour");
  ASSERT_EQ(truth_target.size(), 1u);
  const auto& pts = truth_target[0].points();
  ASSERT_EQ(pts.size(), 100u);
  EXPECT_EQ(h.topic("truth_target_contour").rfind("truth/") != std::string::npos, true);
  // Grippers: at both clamp points the photograph shows the jaws (205 DN), not the cable's
  // flat end (~110 DN half-covered) or the cable (~35 DN); mid-cable stays dark.
  const cv::Mat t = view(target[0]);
  EXPECT_GT(patch_mean(t, pts.front().x(), pts.front().y(), 2), 180.0);
  EXPECT_GT(patch_mean(t, pts.back().x(), pts.back().y(), 2), 180.0);
  EXPECT_LT(patch_mean(t, pts[50].x(), pts[50].y(), 1), 80.0);
  // The same in the live frames, at the current (start) shape's clamps.
  const auto truth = h.outputs<sensing::Contour2D>("truth_contour");
  ASSERT_FALSE(truth.empty());
  const cv::Mat f = view(frames.back());
  const auto& cp = truth.back().points();
  EXPECT_GT(patch_mean(f, cp.front().x(), cp.front().y(), 2), 180.0);
  EXPECT_GT(patch_mean(f, cp.back().x(), cp.back().y(), 2), 180.0);

  // Without the grippers the clamp points are the cable's flat ends.
  ComponentHarness bare(options({{"lighting_amplitude", "0"}, {"lighting_gradient", "0"}, {"draw_grippers", "false"}}),
                        make_cable_bench);
  bare.activate();
  bare.run_for(0.05, 0.005);
  const cv::Mat b = view(bare.outputs<sensing::Image>("target_image").at(0));
  EXPECT_LT(patch_mean(b, pts.front().x(), pts.front().y(), 2), 150.0);
}

TEST(CableBenchComponent, LightingDriftsSlowlyWithinItsAmplitude) {
  const double amplitude = 0.2, period = 2.0;
  const std::vector<std::pair<std::string, std::string>> lit = {
      {"lighting_amplitude", "0.2"}, {"lighting_gradient", "0"}, {"lighting_period", "2"}};
  ComponentHarness h(options(lit), make_cable_bench);
  ComponentHarness ref(options({{"lighting_amplitude", "0"}, {"lighting_gradient", "0"}}), make_cable_bench);
  h.activate();
  ref.activate();
  const double t0 = h.now_s();
  h.run_for(period, 0.005);
  ref.run_for(period, 0.005);
  const auto a = h.outputs<sensing::Image>("image");
  const auto b = ref.outputs<sensing::Image>("image");
  ASSERT_EQ(a.size(), b.size());
  double lo = 1e9, hi = -1e9;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double ratio = cv::mean(view(a[i]))[0] / cv::mean(view(b[i]))[0];
    const double t = static_cast<double>(a[i].header().stamp_ns()) * 1e-9 - t0;
    EXPECT_LE(std::abs(ratio - 1.0), amplitude + 0.005) << "frame " << i;
    EXPECT_NEAR(ratio, lighting_at(t, amplitude, 0.0, period, 3).gain, 0.01) << "frame " << i << " t " << t;
    lo = std::min(lo, ratio);
    hi = std::max(hi, ratio);
  }
  EXPECT_GT(hi - lo, 1.5 * amplitude);  // one period: the light really drifts (not a constant)
}

}  // namespace
}  // namespace pliant::hwsim
