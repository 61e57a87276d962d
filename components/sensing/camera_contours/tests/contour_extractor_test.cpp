// Contour extraction on frames rendered by the cable bench camera: accuracy against the true
// projected centreline (issue 4: mean distance <= 1 px at default noise), ordering stability
// under noise and motion, rejection of garbage frames with a reason.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <opencv2/ximgproc.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>

#include "hwsim/cable_bench/cable_camera.hpp"
#include "hwsim/cable_bench/dual_gripper_bench.hpp"
#include "sensing/camera_contours/contour_extractor.hpp"

namespace pliant::sensing {
namespace {

using hwsim::CableCamera;
using hwsim::CameraOptions;
using hwsim::RenderOptions;

std::vector<cv::Point2d> to_cv(const std::vector<Eigen::Vector2d>& v) {
  std::vector<cv::Point2d> o;
  for (const auto& p : v) o.emplace_back(p.x(), p.y());
  return o;
}

struct Errors {
  double mean_to_curve = 0, max_to_curve = 0, mean_indexwise = 0, end_error = 0;
};

Errors compare(const ContourResult& r, const std::vector<cv::Point2d>& truth_px) {
  Errors e;
  const auto truth_k = resample_by_arc_length(truth_px, static_cast<int>(r.points.size()));
  for (size_t k = 0; k < r.points.size(); ++k) {
    const double d = distance_to_polyline(r.points[k], truth_px);
    e.mean_to_curve += d;
    e.max_to_curve = std::max(e.max_to_curve, d);
    e.mean_indexwise += cv::norm(r.points[k] - truth_k[k]);
  }
  e.mean_to_curve /= r.points.size();
  e.mean_indexwise /= r.points.size();
  e.end_error = std::max(cv::norm(r.points.front() - truth_px.front()), cv::norm(r.points.back() - truth_px.back()));
  return e;
}

// Random reachable cable shapes of the bench (the targets the servo is asked to reach).
std::vector<std::vector<Eigen::Vector2d>> random_shapes(int n, std::uint64_t seed) {
  hwsim::DualGripperOptions o;
  std::mt19937_64 rng(seed);
  std::vector<std::vector<Eigen::Vector2d>> out;
  for (int i = 0; i < n; ++i)
    out.push_back(hwsim::DualGripperBench::draw_target(o, rng, 0.15, 30.0 * M_PI / 180.0, 200, nullptr).centreline);
  return out;
}

void accuracy_run(const RenderOptions& ropt, const ContourOptions& copt, const char* label) {
  CableCamera cam(CameraOptions{}, ropt);
  const auto shapes = random_shapes(30, 42);
  double worst_mean = 0, sum_mean = 0, sum_idx = 0, worst_end = 0, worst_max = 0;
  cv::Mat img;
  for (const auto& s : shapes) {
    ContourExtractor ex(copt);
    cam.render(s, &img);
    std::vector<Eigen::Vector2d> px;
    cam.project_centreline(s, &px);
    const auto truth = to_cv(px);
    const ContourResult r = ex.extract(img);
    ASSERT_TRUE(r.ok()) << r.reason;
    ASSERT_EQ(r.points.size(), 100u);
    const Errors e = compare(r, truth);
    const double e0 = cv::norm(r.points.front() - truth.front()), e1 = cv::norm(r.points.back() - truth.back());
    SCOPED_TRACE(::testing::Message() << "shape " << (&s - &shapes[0]) << ": to-curve " << e.mean_to_curve
                                      << " index-wise " << e.mean_indexwise << " ends " << e0 << " " << e1
                                      << " length " << r.length_px << " vs " << polyline_length(truth));
    EXPECT_LE(e.mean_to_curve, 1.0);
    EXPECT_LE(e.mean_indexwise, 1.0);
    EXPECT_LE(e.end_error, 3.0);
    worst_mean = std::max(worst_mean, e.mean_to_curve);
    worst_max = std::max(worst_max, e.max_to_curve);
    worst_end = std::max(worst_end, e.end_error);
    sum_mean += e.mean_to_curve;
    sum_idx += e.mean_indexwise;
  }
  std::printf(
      "[accuracy %s] 30 shapes, 1936x1456: mean distance to the true projected centreline %.3f px (worst frame %.3f, "
      "worst point %.3f); index-wise mean %.3f px; worst end-point error %.3f px\n",
      label, sum_mean / 30, worst_mean, worst_max, sum_idx / 30, worst_end);
}

TEST(ContourExtractor, AccuracyGrayDefaultNoise) { accuracy_run(RenderOptions{}, ContourOptions{}, "mono8 gray"); }

// The honest bench's camera (issue 14): jaws drawn over the cable ends, lighting at both
// extremes of the bench's default drift (gain 0.9 and 1.1 with a +-5 % gradient). The pipeline
// copes: every frame OK, the points on the true axis, each end at the jaw's edge (where the
// visible cable ends, not at the hidden clamp point), and the same contour under both lights.
// (Measured limit: at gain >= 1.15 one of these 15 shapes, whose end lies near the image
// centre, gets that end 4.4-4.9 px short; docs/cable_bench.md.)
TEST(ContourExtractor, CopesWithGrippersAndLightingDrift) {
  RenderOptions ropt;
  ropt.draw_grippers = true;
  CableCamera cam(CameraOptions{}, ropt);
  const auto shapes = random_shapes(15, 7);
  cv::Mat img;
  double worst_curve = 0, worst_end = 0, worst_light = 0;
  for (const auto& s : shapes) {
    std::vector<Eigen::Vector2d> px;
    cam.project_centreline(s, &px);
    const auto truth = to_cv(px);
    // Expected visible ends: the first / last truth point outside the jaws' silhouettes.
    cv::Point2d visible[2];
    for (int end : {0, 1}) {
      std::vector<cv::Point2f> poly;
      for (const auto& p : cam.gripper_silhouette(s, end)) poly.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
      ASSERT_GE(poly.size(), 4u);
      const auto dense = resample_by_arc_length(truth, 4000);
      for (std::size_t k = 0; k < dense.size(); ++k) {
        const cv::Point2d q = dense[end == 0 ? k : dense.size() - 1 - k];
        if (cv::pointPolygonTest(poly, cv::Point2f(static_cast<float>(q.x), static_cast<float>(q.y)), false) < 0) {
          visible[end] = q;
          break;
        }
      }
    }
    ContourResult lit[2];
    const hwsim::Lighting lights[2] = {{0.9, -0.05}, {1.1, 0.05}};
    for (int l = 0; l < 2; ++l) {
      cam.set_lighting(lights[l]);
      cam.render(s, &img);
      ContourExtractor ex{ContourOptions{}};
      lit[l] = ex.extract(img);
      ASSERT_TRUE(lit[l].ok()) << lit[l].reason;
      const Errors e = compare(lit[l], truth);
      worst_curve = std::max(worst_curve, e.mean_to_curve);
      EXPECT_LE(e.mean_to_curve, 1.0);
      const double e0 = cv::norm(lit[l].points.front() - visible[0]), e1 = cv::norm(lit[l].points.back() - visible[1]);
      worst_end = std::max({worst_end, e0, e1});
      EXPECT_LE(std::max(e0, e1), 1.5) << "shape " << (&s - &shapes[0]) << " light " << l;
    }
    double d = 0;
    for (std::size_t k = 0; k < lit[0].points.size(); ++k) d += cv::norm(lit[0].points[k] - lit[1].points[k]);
    d /= static_cast<double>(lit[0].points.size());
    worst_light = std::max(worst_light, d);
    EXPECT_LE(d, 0.25);
  }
  cam.set_lighting({1.0, 0.0});
  std::printf("[grippers + lighting] 15 shapes: worst mean distance to the true axis %.3f px; worst end vs the jaw's "
              "edge %.2f px; worst mean point change between gain 0.9 and 1.1 %.3f px\n",
              worst_curve, worst_end, worst_light);
}

TEST(ContourExtractor, AccuracyHsvRedCable) {
  RenderOptions r;
  r.color = true;
  r.cable_bgr = {40, 40, 170};
  ContourOptions c;
  c.mode = "hsv";
  c.hsv_low = {0, 100, 60};
  c.hsv_high = {10, 255, 255};
  accuracy_run(r, c, "bgr8 hsv red");
}

TEST(ContourExtractor, PixelSkeletonBaselineIsWorse) {
  // Without the sub-pixel step the ends are short by ~width/2 and points sit on the pixel grid.
  CableCamera cam(CameraOptions{}, RenderOptions{});
  const auto s = random_shapes(1, 3)[0];
  cv::Mat img;
  cam.render(s, &img);
  std::vector<Eigen::Vector2d> px;
  cam.project_centreline(s, &px);
  ContourOptions c;
  c.subpixel = false;
  ContourExtractor a(c), b(ContourOptions{});
  const Errors ea = compare(a.extract(img), to_cv(px)), eb = compare(b.extract(img), to_cv(px));
  std::printf("[baseline] pixel skeleton: to-curve %.3f px, end %.2f px; sub-pixel: to-curve %.3f px, end %.2f px\n",
              ea.mean_to_curve, ea.end_error, eb.mean_to_curve, eb.end_error);
  EXPECT_GT(ea.end_error, 2.0 * eb.end_error);
}

TEST(ContourExtractor, OrderingStableUnderNoise) {
  CableCamera cam(CameraOptions{}, RenderOptions{});
  const auto s = random_shapes(1, 5)[0];
  std::vector<Eigen::Vector2d> px;
  cam.project_centreline(s, &px);
  ContourExtractor ex(ContourOptions{});
  cv::Mat img;
  std::vector<cv::Point2d> first;
  double worst = 0.0;
  for (int f = 0; f < 15; ++f) {
    cam.render(s, &img);  // fresh sensor noise each frame
    ContourExtractor fresh(ContourOptions{});  // no tracking: the first_end rule alone
    const ContourResult r = ex.extract(img), rf = fresh.extract(img);
    ASSERT_TRUE(r.ok() && rf.ok()) << r.reason << rf.reason;
    // The first point is the left gripper's end (the left end of the image at this pose).
    EXPECT_LT(cv::norm(r.points.front() - cv::Point2d(px.front().x(), px.front().y())), 1.5);
    EXPECT_LT(cv::norm(rf.points.front() - cv::Point2d(px.front().x(), px.front().y())), 1.5);
    if (first.empty()) first = r.points;
    for (size_t k = 0; k < first.size(); ++k) worst = std::max(worst, cv::norm(r.points[k] - first[k]));
  }
  std::printf("[ordering] 15 noisy frames of one shape: worst point-to-point change %.3f px\n", worst);
  EXPECT_LT(worst, 1.5);
}

TEST(ContourExtractor, OrderingFollowsTheSameEndThroughARotation) {
  // The cable turns half a turn in 6 deg steps: by the image-left rule its ends swap, but
  // tracking keeps the same physical end first.
  CameraOptions co;
  co.width = 968;
  co.height = 728;
  co.focal_px = 1000;
  CableCamera cam(co, RenderOptions{});
  const auto s0 = random_shapes(1, 9)[0];
  Eigen::Vector2d c(0, 0);
  for (const auto& p : s0) c += p / s0.size();
  ContourOptions opt;
  ContourExtractor ex(opt);
  cv::Mat img;
  for (int step = 0; step <= 30; ++step) {
    const double a = step * 6.0 * M_PI / 180.0;
    const Eigen::Matrix2d R = Eigen::Rotation2Dd(a).toRotationMatrix();
    std::vector<Eigen::Vector2d> s;
    for (const auto& p : s0) s.push_back(c + 0.8 * R * (p - c));
    cam.render(s, &img);
    std::vector<Eigen::Vector2d> px;
    cam.project_centreline(s, &px);
    const ContourResult r = ex.extract(img);
    ASSERT_TRUE(r.ok()) << "step " << step << ": " << r.reason;
    EXPECT_LT(cv::norm(r.points.front() - cv::Point2d(px.front().x(), px.front().y())), 2.0) << "step " << step;
  }
}

TEST(ContourExtractor, GarbageFramesRejectedWithReason) {
  CableCamera cam(CameraOptions{}, RenderOptions{});
  const auto shapes = random_shapes(2, 11);
  ContourExtractor ex(ContourOptions{});
  cv::Mat img;
  // Blank: the table only (cable outside the view).
  cam.render({{5.0, 5.0}, {5.01, 5.0}}, &img);
  ContourResult r = ex.extract(img);
  EXPECT_EQ(r.status, ContourStatus::kNotFound);
  EXPECT_NE(r.reason.find("blank"), std::string::npos) << r.reason;
  // All black (lens cap).
  cv::Mat black(img.size(), CV_8UC1, cv::Scalar(3));
  r = ex.extract(black);
  EXPECT_EQ(r.status, ContourStatus::kNotFound);
  EXPECT_NE(r.reason.find("dark"), std::string::npos) << r.reason;
  // Two cables: the darker of two renders, the second shape shifted away.
  std::vector<Eigen::Vector2d> shifted = shapes[1];
  for (auto& p : shifted) p.y() += 0.15;
  cv::Mat a, b;
  cam.render(shapes[0], &a);
  cam.render(shifted, &b);
  cv::Mat two = cv::min(a, b);
  r = ex.extract(two);
  EXPECT_EQ(r.status, ContourStatus::kAmbiguous);
  EXPECT_NE(r.reason.find("two cables"), std::string::npos) << r.reason;
  // A self-crossing cable (a loop): branching.
  std::vector<Eigen::Vector2d> loop;
  for (int i = 0; i <= 200; ++i) {
    const double t = -2.0 + 4.0 * i / 200.0;
    loop.emplace_back(0.15 * std::sin(2.0 * t), 0.12 * std::cos(t) - 0.05);  // crosses itself at t = +-pi/2
  }
  cam.render(loop, &img);
  r = ex.extract(img);
  EXPECT_EQ(r.status, ContourStatus::kRejected) << to_string(r.status);
  EXPECT_NE(r.reason.find("branch"), std::string::npos) << r.reason;
  // Wrong pixel type.
  r = ex.extract(cv::Mat(10, 10, CV_16UC1, cv::Scalar(0)));
  EXPECT_EQ(r.status, ContourStatus::kRejected);
  EXPECT_FALSE(ex.tracking());  // nothing accepted so far
  std::printf("[garbage] reasons: blank/black/two/loop rejected as expected\n");
}

TEST(ContourExtractor, JumpRejectedThenTrackingReset) {
  CableCamera cam(CameraOptions{}, RenderOptions{});
  const auto shapes = random_shapes(1, 13);
  ContourOptions opt;
  opt.reset_after_rejections = 3;
  ContourExtractor ex(opt);
  cv::Mat img;
  cam.render(shapes[0], &img);
  ASSERT_TRUE(ex.extract(img).ok());
  std::vector<Eigen::Vector2d> moved = shapes[0];
  for (auto& p : moved) p.y() += 0.08;  // ~190 px in one frame
  cam.render(moved, &img);
  ContourResult r = ex.extract(img);
  EXPECT_EQ(r.status, ContourStatus::kRejected);
  EXPECT_NE(r.reason.find("jumped"), std::string::npos) << r.reason;
  r = ex.extract(img);
  EXPECT_EQ(r.status, ContourStatus::kRejected);
  r = ex.extract(img);
  EXPECT_NE(r.reason.find("tracking reset"), std::string::npos) << r.reason;
  EXPECT_TRUE(ex.extract(img).ok());
}

// Tracked ROI (header: "Tracked ROI"): the same frames through an extractor with track_roi
// on and one with it off must give identical results; the tracked one must actually search a
// smaller rectangle, and fall back to the whole image whenever that is not provably equal.
std::vector<Eigen::Vector2d> shifted(const std::vector<Eigen::Vector2d>& s, double dx, double dy) {
  std::vector<Eigen::Vector2d> o = s;
  for (auto& p : o) p += Eigen::Vector2d(dx, dy);
  return o;
}

void expect_same(const ContourResult& a, const ContourResult& b, const std::string& what) {
  ASSERT_EQ(a.status, b.status) << what << ": " << a.reason << " | " << b.reason;
  EXPECT_EQ(a.reason, b.reason) << what;
  ASSERT_EQ(a.points.size(), b.points.size()) << what;
  for (size_t k = 0; k < a.points.size(); ++k) {
    EXPECT_EQ(a.points[k].x, b.points[k].x) << what << " point " << k;
    EXPECT_EQ(a.points[k].y, b.points[k].y) << what << " point " << k;
  }
  EXPECT_EQ(a.length_px, b.length_px) << what;
  EXPECT_EQ(a.width_px, b.width_px) << what;
}

ContourOptions full_frame_options(ContourOptions o) {
  o.track_roi = false;
  return o;
}

TEST(ContourExtractor, TrackedRoiGivesTheFullFrameResult) {
  CableCamera cam(CameraOptions{}, RenderOptions{});
  const auto shapes = random_shapes(3, 21);
  double searched_fraction = 0.0;
  int tracked = 0;
  for (const auto& s0 : shapes) {
    ContourExtractor roi(ContourOptions{}), full(full_frame_options(ContourOptions{}));
    cv::Mat img;
    for (int f = 0; f < 8; ++f) {  // the cable drifts ~5 px per frame, with fresh noise
      cam.render(shifted(s0, 0.002 * f, -0.0015 * f), &img);
      const ContourResult a = roi.extract(img), b = full.extract(img);
      const std::string what = "shape " + std::to_string(&s0 - &shapes[0]) + " frame " + std::to_string(f);
      expect_same(a, b, what);
      EXPECT_EQ(b.search, ContourSearch::kFull);
      if (f == 0) {
        EXPECT_EQ(a.search, ContourSearch::kFull) << what;  // nothing to track yet
        continue;
      }
      EXPECT_EQ(a.search, ContourSearch::kTrackedRoi) << what << ": " << a.fallback_reason;
      if (a.search == ContourSearch::kTrackedRoi) {
        ++tracked;
        searched_fraction += static_cast<double>(a.searched.area()) / (img.cols * img.rows);
        // The rectangle holds the contour with the auto margin (>= max_jump + 48 px).
        for (const auto& p : a.points) EXPECT_TRUE(a.searched.contains(cv::Point(p))) << what;
      }
    }
  }
  ASSERT_GT(tracked, 0);
  std::printf("[tracked roi] %d tracked frames: identical to the full frame, mean searched area %.0f %% of the image\n",
              tracked, 100.0 * searched_fraction / tracked);
  EXPECT_LT(searched_fraction / tracked, 0.7);
}

TEST(ContourExtractor, CableMovingOutOfTheTrackedRoiIsStillFound) {
  CableCamera cam(CameraOptions{}, RenderOptions{});
  const auto s0 = random_shapes(1, 23)[0];
  ContourOptions o;
  o.max_jump_px = 0;         // accept the big move (only the ROI is under test)
  o.track_margin_px = 60.0;  // a tight rectangle that the move leaves
  ContourExtractor roi(o), full(full_frame_options(o));
  cv::Mat img;
  cam.render(s0, &img);
  ASSERT_TRUE(roi.extract(img).ok());
  ASSERT_TRUE(full.extract(img).ok());
  const auto s1 = shifted(s0, 0.05, 0.03);  // ~140 px: well out of the 60 px margin
  std::vector<Eigen::Vector2d> px;
  cam.project_centreline(s1, &px);
  ASSERT_TRUE(cam.inside_image(px, 20.0));
  cam.render(s1, &img);
  const ContourResult a = roi.extract(img), b = full.extract(img);
  ASSERT_TRUE(a.ok()) << a.reason;
  EXPECT_EQ(a.search, ContourSearch::kFallback);
  // Part of the cable is outside the rectangle (and reaches its edge): either guard fires.
  EXPECT_TRUE(a.fallback_reason.find("outside the tracked ROI") != std::string::npos ||
              a.fallback_reason.find("edge") != std::string::npos)
      << a.fallback_reason;
  expect_same(a, b, "moved frame");
  double mean = 0.0;
  for (const auto& p : a.points) mean += distance_to_polyline(p, to_cv(px));
  EXPECT_LT(mean / a.points.size(), 1.0);  // it is the moved cable, found accurately
  // The next frame is tracked again around the new position.
  cam.render(s1, &img);
  const ContourResult c = roi.extract(img), d = full.extract(img);
  EXPECT_EQ(c.search, ContourSearch::kTrackedRoi) << c.fallback_reason;
  expect_same(c, d, "frame after the move");
}

TEST(ContourExtractor, TrackedRoiStillSeesGarbageOutsideIt) {
  CableCamera cam(CameraOptions{}, RenderOptions{});
  const auto shapes = random_shapes(2, 11);  // as in GarbageFramesRejectedWithReason
  ContourExtractor roi(ContourOptions{}), full(full_frame_options(ContourOptions{}));
  cv::Mat a, b;
  cam.render(shapes[0], &a);
  ASSERT_TRUE(roi.extract(a).ok());
  ASSERT_TRUE(full.extract(a).ok());
  // A second cable appears away from the tracked one: ambiguous, as on the full frame.
  cam.render(shifted(shapes[1], 0.0, 0.15), &b);
  const cv::Mat two = cv::min(a, b);
  ContourResult r = roi.extract(two);
  EXPECT_EQ(r.status, ContourStatus::kAmbiguous) << r.reason;
  EXPECT_EQ(r.search, ContourSearch::kFallback);
  expect_same(r, full.extract(two), "two cables");
  // Lens cap and blank table while tracking: same verdicts as the full frame.
  const cv::Mat black(a.size(), CV_8UC1, cv::Scalar(3));
  r = roi.extract(black);
  EXPECT_EQ(r.status, ContourStatus::kNotFound);
  expect_same(r, full.extract(black), "black");
  cv::Mat blank;
  cam.render({{5.0, 5.0}, {5.01, 5.0}}, &blank);
  r = roi.extract(blank);
  EXPECT_EQ(r.status, ContourStatus::kNotFound);
  EXPECT_EQ(r.search, ContourSearch::kFallback);
  expect_same(r, full.extract(blank), "blank");
  EXPECT_TRUE(roi.tracking());  // failures leave the tracking state unchanged
  // And the tracked cable is back: tracked again, same result.
  r = roi.extract(a);
  EXPECT_EQ(r.search, ContourSearch::kTrackedRoi) << r.fallback_reason;
  expect_same(r, full.extract(a), "back");
}

TEST(ContourExtractor, ThinningMatchesOpenCv) {
  // thin_zhang_suen must give cv::ximgproc::thinning's skeleton pixel for pixel.
  auto expect_same_skeleton = [](const cv::Mat& m, const std::string& what) {
    cv::Mat ours, theirs;
    thin_zhang_suen(m, &ours);
    cv::ximgproc::thinning(m, theirs, cv::ximgproc::THINNING_ZHANGSUEN);
    ASSERT_EQ(ours.size(), theirs.size()) << what;
    EXPECT_EQ(cv::countNonZero(ours != theirs), 0) << what << ": " << cv::countNonZero(ours) << " vs "
                                                   << cv::countNonZero(theirs) << " skeleton px";
  };
  CableCamera cam(CameraOptions{}, RenderOptions{});
  cv::Mat img, mask, small;
  for (const auto& s : random_shapes(4, 31)) {  // cable masks, full resolution and reduced by 3
    cam.render(s, &img);
    cv::threshold(img, mask, 99, 255, cv::THRESH_BINARY_INV);
    expect_same_skeleton(mask, "cable mask");
    cv::resize(mask, small, cv::Size(mask.cols / 3, mask.rows / 3), 0, 0, cv::INTER_AREA);
    expect_same_skeleton(small, "reduced cable mask (grey levels)");
  }
  std::mt19937 rng(5);
  for (int t = 0; t < 20; ++t) {  // blobs, lines, rings and speckle touching the borders
    cv::Mat m(97 + t, 131 - t, CV_8UC1, cv::Scalar(0));
    std::uniform_int_distribution<int> x(-10, m.cols + 10), y(-10, m.rows + 10), r(1, 25), th(1, 12);
    for (int k = 0; k < 6; ++k) {
      cv::line(m, {x(rng), y(rng)}, {x(rng), y(rng)}, cv::Scalar(255), th(rng));
      cv::circle(m, {x(rng), y(rng)}, r(rng), cv::Scalar(255), k % 2 ? -1 : th(rng));
    }
    for (int k = 0; k < 200; ++k) m.at<std::uint8_t>(std::abs(y(rng)) % m.rows, std::abs(x(rng)) % m.cols) = 255;
    expect_same_skeleton(m, "random drawing " + std::to_string(t));
  }
  expect_same_skeleton(cv::Mat(3, 3, CV_8UC1, cv::Scalar(255)), "3x3 full");
  expect_same_skeleton(cv::Mat(1, 5, CV_8UC1, cv::Scalar(255)), "1x5");
  expect_same_skeleton(cv::Mat(40, 40, CV_8UC1, cv::Scalar(128)), "128 = foreground");
  expect_same_skeleton(cv::Mat(40, 40, CV_8UC1, cv::Scalar(127)), "127 = background");
}

TEST(ContourExtractor, RunLabellingMatchesOpenCv) {
  // ConnectedRuns must give cv::connectedComponentsWithStats' 8-connected components: the same
  // pixel sets (painted back) with the same areas and bounding boxes.
  auto expect_same_components = [](const cv::Mat& m, const std::string& what) {
    cv::Mat labels, stats, centroids;
    const int n = cv::connectedComponentsWithStats(m, labels, stats, centroids, 8, CV_32S);
    ConnectedRuns cr;
    cr.label(m);
    ASSERT_EQ(static_cast<int>(cr.stats.size()), n - 1) << what;
    std::vector<int> seen(n, 0);
    cv::Mat ours;
    for (size_t c = 0; c < cr.stats.size(); ++c) {
      const auto& st = cr.stats[c];
      const auto it = std::find(cr.comp.begin(), cr.comp.end(), static_cast<int>(c));
      ASSERT_NE(it, cr.comp.end()) << what;
      const auto& run = cr.runs[it - cr.comp.begin()];
      const int L = labels.at<int>(run.y, run.x0);
      ASSERT_GT(L, 0) << what;
      ++seen[L];
      EXPECT_EQ(st.area, stats.at<int>(L, cv::CC_STAT_AREA)) << what << " component " << c;
      EXPECT_EQ(st.left, stats.at<int>(L, cv::CC_STAT_LEFT)) << what;
      EXPECT_EQ(st.top, stats.at<int>(L, cv::CC_STAT_TOP)) << what;
      EXPECT_EQ(st.right - st.left, stats.at<int>(L, cv::CC_STAT_WIDTH)) << what;
      EXPECT_EQ(st.bottom - st.top, stats.at<int>(L, cv::CC_STAT_HEIGHT)) << what;
      cr.paint(static_cast<int>(c), cv::Rect(0, 0, m.cols, m.rows), &ours);
      EXPECT_EQ(cv::countNonZero(ours != (labels == L)), 0) << what << " component " << c;
    }
    for (int L = 1; L < n; ++L) EXPECT_EQ(seen[L], 1) << what << " OpenCV label " << L;
    // The packed image's labelling gives the same runs, components and stats.
    BitImage bits;
    open_close_binary(m, 0, 0, &bits);
    ConnectedRuns cb;
    cb.label(bits);
    ASSERT_EQ(cb.runs.size(), cr.runs.size()) << what << " packed";
    for (size_t i = 0; i < cr.runs.size(); ++i) {
      EXPECT_EQ(cb.runs[i].y, cr.runs[i].y) << what << " packed run " << i;
      EXPECT_EQ(cb.runs[i].x0, cr.runs[i].x0) << what << " packed run " << i;
      EXPECT_EQ(cb.runs[i].x1, cr.runs[i].x1) << what << " packed run " << i;
    }
    EXPECT_EQ(cb.comp, cr.comp) << what << " packed";
    ASSERT_EQ(cb.stats.size(), cr.stats.size()) << what << " packed";
    for (size_t c = 0; c < cr.stats.size(); ++c)
      EXPECT_TRUE(cb.stats[c].area == cr.stats[c].area && cb.stats[c].left == cr.stats[c].left &&
                  cb.stats[c].top == cr.stats[c].top && cb.stats[c].right == cr.stats[c].right &&
                  cb.stats[c].bottom == cr.stats[c].bottom)
          << what << " packed component " << c;
    // A clipped paint holds the component's pixels inside the rectangle only.
    if (!cr.stats.empty() && m.cols > 20 && m.rows > 20) {
      const cv::Rect r(7, 5, m.cols - 19, m.rows - 13);
      cr.paint(0, r, &ours);
      const int L = labels.at<int>(cr.runs[0].y, cr.runs[0].x0);
      EXPECT_EQ(cv::countNonZero(ours != (labels(r) == L)), 0) << what << " clipped";
    }
  };
  std::mt19937 rng(9);
  for (int t = 0; t < 30; ++t) {  // lines, rings, blobs, speckle (isolated and diagonal pixels), borders
    cv::Mat m(61 + 3 * t, 173 - 2 * t, CV_8UC1, cv::Scalar(0));
    std::uniform_int_distribution<int> x(-10, m.cols + 10), y(-10, m.rows + 10), r(1, 20), th(1, 6);
    for (int k = 0; k < 5; ++k) {
      cv::line(m, {x(rng), y(rng)}, {x(rng), y(rng)}, cv::Scalar(255), th(rng), k % 2 ? cv::LINE_8 : cv::LINE_4);
      cv::circle(m, {x(rng), y(rng)}, r(rng), cv::Scalar(17 + k), k % 2 ? -1 : th(rng));
    }
    for (int k = 0; k < 300; ++k) m.at<std::uint8_t>(std::abs(y(rng)) % m.rows, std::abs(x(rng)) % m.cols) = 255;
    expect_same_components(m, "random drawing " + std::to_string(t));
  }
  CableCamera cam(CameraOptions{}, RenderOptions{});
  cv::Mat img, mask;
  cam.render(random_shapes(1, 31)[0], &img);
  cv::threshold(img, mask, 99, 255, cv::THRESH_BINARY_INV);
  expect_same_components(mask, "cable mask");
  expect_same_components(cv::Mat(9, 9, CV_8UC1, cv::Scalar(0)), "empty");
  expect_same_components(cv::Mat(9, 13, CV_8UC1, cv::Scalar(1)), "full");
  cv::Mat checker(16, 16, CV_8UC1, cv::Scalar(0));  // diagonal neighbours only: one component
  for (int i = 0; i < 16; ++i)
    for (int j = 0; j < 16; ++j) checker.at<std::uint8_t>(i, j) = (i + j) % 2 ? 255 : 0;
  expect_same_components(checker, "checkerboard");
}

TEST(ContourExtractor, AreaReductionMatchesOpenCv) {
  // area_reduce_binary must give cv::resize(INTER_AREA) + threshold 127 pixel for pixel: the
  // thinning's input (its integer-ratio and general paths, every size residue of the ratios
  // 2..4 the extractor uses, and arbitrary destination sizes), and findContours on the
  // component's box + 1 px must give the outline of the whole rectangle (the width guess).
  auto expect_same = [](const cv::Mat& m, cv::Size dst, const std::string& what) {
    ConnectedRuns cr;
    cr.label(m);
    cv::Mat ours, theirs;
    area_reduce_binary(cr.runs, m.size(), dst, &ours);
    cv::resize(m, theirs, dst, 0, 0, cv::INTER_AREA);
    cv::threshold(theirs, theirs, 127, 255, cv::THRESH_BINARY);
    ASSERT_EQ(ours.size(), theirs.size()) << what;
    EXPECT_EQ(cv::countNonZero(ours != theirs), 0)
        << what << " " << m.cols << "x" << m.rows << " -> " << dst.width << "x" << dst.height << ": "
        << cv::countNonZero(ours) << " vs " << cv::countNonZero(theirs) << " px";
  };
  auto by = [](const cv::Mat& m, int s) { return cv::Size((m.cols + s - 1) / s, (m.rows + s - 1) / s); };
  std::mt19937 rng(13);
  int cases = 0;
  for (int t = 0; t < 36; ++t) {  // lines, discs, speckle, borders; widths and heights of every residue
    cv::Mat m(50 + 7 * t + t % 5, 160 - 3 * t + t % 7, CV_8UC1, cv::Scalar(0));
    std::uniform_int_distribution<int> x(-10, m.cols + 10), y(-10, m.rows + 10), r(1, 20), th(1, 18);
    for (int k = 0; k < 5; ++k) {
      cv::line(m, {x(rng), y(rng)}, {x(rng), y(rng)}, cv::Scalar(255), th(rng));
      cv::circle(m, {x(rng), y(rng)}, r(rng), cv::Scalar(255), k % 2 ? -1 : th(rng));
    }
    for (int k = 0; k < 300; ++k) m.at<std::uint8_t>(std::abs(y(rng)) % m.rows, std::abs(x(rng)) % m.cols) = 255;
    for (int s = 2; s <= 4; ++s, ++cases) expect_same(m, by(m, s), "random drawing " + std::to_string(t));
    std::uniform_int_distribution<int> dw(1, m.cols), dh(1, m.rows);
    for (int k = 0; k < 3; ++k, ++cases) expect_same(m, cv::Size(dw(rng), dh(rng)), "random size " + std::to_string(t));
  }
  // Half-covered cells (sums at the threshold) for the integer-ratio path's rounding.
  for (int s = 2; s <= 4; ++s) {
    cv::Mat checker(8 * s, 8 * s + s, CV_8UC1, cv::Scalar(0));
    for (int i = 0; i < checker.rows; ++i)
      for (int j = 0; j < checker.cols; ++j) checker.at<std::uint8_t>(i, j) = (i + j) % 2 ? 255 : 0;
    expect_same(checker, by(checker, s), "checkerboard");
    cv::Mat stripes(6 * s, 6 * s, CV_8UC1, cv::Scalar(0));
    for (int j = 0; j < stripes.cols; j += 2) stripes.col(j).setTo(255);
    expect_same(stripes, by(stripes, s), "stripes");
    cases += 2;
  }
  expect_same(cv::Mat(7, 11, CV_8UC1, cv::Scalar(255)), cv::Size(3, 3), "full");
  expect_same(cv::Mat(7, 11, CV_8UC1, cv::Scalar(0)), cv::Size(4, 3), "empty");
  expect_same(cv::Mat(1, 9, CV_8UC1, cv::Scalar(255)), cv::Size(3, 1), "one row");
  // Rendered cable masks cropped to every residue of their size modulo 3 and 4 (the work
  // rectangles of the extractor), and the outline on the box.
  RenderOptions ropt;
  ropt.draw_grippers = true;
  CableCamera cam(CameraOptions{}, ropt);
  cv::Mat img, mask;
  for (const auto& sh : random_shapes(2, 41)) {
    cam.render(sh, &img);
    cv::threshold(img, mask, 99, 255, cv::THRESH_BINARY_INV);
    ConnectedRuns cr;
    cr.label(mask);
    int big = 0;
    for (size_t c = 0; c < cr.stats.size(); ++c)
      if (cr.stats[c].area > cr.stats[big].area) big = static_cast<int>(c);
    const auto& st = cr.stats[big];
    for (int ex = 0; ex < 4; ++ex) {
      const cv::Rect work = cv::Rect(st.left - 40, st.top - 40, st.right - st.left + 80 + ex, st.bottom - st.top + 80 + ex) &
                            cv::Rect(0, 0, mask.cols, mask.rows);
      cv::Mat comp;
      cr.paint(big, work, &comp);
      for (int s = 2; s <= 4; ++s, ++cases) expect_same(comp, by(comp, s), "cable work rectangle");
      std::vector<std::vector<cv::Point>> full, boxed;
      cv::findContours(comp, full, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
      const cv::Rect box = cv::Rect(st.left - work.x - 1, st.top - work.y - 1, st.right - st.left + 2,
                                    st.bottom - st.top + 2) & cv::Rect(0, 0, comp.cols, comp.rows);
      cv::findContours(comp(box), boxed, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
      double pf = 0, pb = 0;
      for (const auto& c : full) pf += cv::arcLength(c, true);
      for (const auto& c : boxed) pb += cv::arcLength(c, true);
      EXPECT_EQ(full.size(), boxed.size());
      EXPECT_EQ(pf, pb) << "outline on the box";
    }
  }
  EXPECT_GE(cases, 240);  // 36 x 6 drawings, 6 periodic, 3 edge cases, 2 x 4 x 3 cable rectangles
}

TEST(ContourExtractor, PackedMorphologyMatchesOpenCv) {
  // open_close_binary must give step 2's two cv::morphologyEx calls pixel for pixel, on ROI
  // views (OpenCV's first operation reads the parent's pixels around them) and whole masks,
  // for the default kernels and others (even sizes, one skipped), widths around the 64 px
  // words, and count the raw pixels as cv::countNonZero.
  int cases = 0;
  auto expect_same = [&](const cv::Mat& parent, const cv::Rect& area, int ko, int kc, const std::string& what) {
    const cv::Mat roi = parent(area);
    BitImage bits, packed, from_packed;
    int count = -1, count_packed = -1;
    open_close_binary(roi, ko, kc, &bits, &count);
    open_close_binary(parent, 0, 0, &packed);  // the packed parent: the same result from its bits
    open_close_binary(packed, area, ko, kc, &from_packed, &count_packed);
    cv::Mat ours, ours_packed, theirs = roi.clone();
    bits.unpack(&ours);
    from_packed.unpack(&ours_packed);
    EXPECT_EQ(cv::countNonZero(ours != ours_packed), 0) << what << " from the packed parent";
    EXPECT_EQ(count_packed, count) << what;
    if (ko > 0)
      cv::morphologyEx(roi, theirs, cv::MORPH_OPEN, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(ko, ko)));
    if (kc > 0)
      cv::morphologyEx(theirs, theirs, cv::MORPH_CLOSE, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(kc, kc)));
    ASSERT_EQ(ours.size(), theirs.size()) << what;
    EXPECT_EQ(cv::countNonZero(ours != theirs), 0) << what << " " << roi.cols << "x" << roi.rows << " kernels " << ko
                                                   << "/" << kc << ": " << cv::countNonZero(ours) << " vs "
                                                   << cv::countNonZero(theirs) << " px";
    EXPECT_EQ(count, cv::countNonZero(roi)) << what;
    ++cases;
  };
  std::mt19937 rng(17);
  const int kernels[][2] = {{3, 5}, {3, 5}, {3, 5}, {1, 1}, {2, 4}, {5, 3}, {7, 9}, {0, 5}, {3, 0}, {11, 15}, {0, 0}, {4, 6}};
  const int widths[] = {1, 7, 63, 64, 65, 127, 128, 129, 200, 257};
  for (int t = 0; t < 36; ++t) {
    cv::Mat m(20 + 7 * t, widths[t % 10] + (t / 10) * 3, CV_8UC1, cv::Scalar(0));
    std::uniform_int_distribution<int> x(-10, m.cols + 10), y(-10, m.rows + 10), r(1, 15), th(1, 9);
    for (int k = 0; k < 6; ++k) {
      cv::line(m, {x(rng), y(rng)}, {x(rng), y(rng)}, cv::Scalar(255), th(rng));
      cv::circle(m, {x(rng), y(rng)}, r(rng), cv::Scalar(255), k % 2 ? -1 : th(rng));
    }
    const int specks = static_cast<int>(m.total() / 20);
    for (int k = 0; k < specks; ++k) m.at<std::uint8_t>(std::abs(y(rng)) % m.rows, std::abs(x(rng)) % m.cols) = 255;
    for (int k = 0; k < specks / 4; ++k) m.at<std::uint8_t>(std::abs(y(rng)) % m.rows, std::abs(x(rng)) % m.cols) = 0;
    const int ko = kernels[t % 12][0], kc = kernels[t % 12][1];
    expect_same(m, cv::Rect(0, 0, m.cols, m.rows), ko, kc, "whole drawing " + std::to_string(t));
    std::uniform_int_distribution<int> rx(0, m.cols / 2), ry(0, m.rows / 2);
    const int x0 = t % 4 == 0 ? 0 : rx(rng), y0 = t % 5 == 0 ? 0 : ry(rng);
    const cv::Rect roi(x0, y0, std::max(1, m.cols - x0 - (t % 3 ? rx(rng) / 2 : 0)),
                       std::max(1, m.rows - y0 - (t % 2 ? ry(rng) / 2 : 0)));
    expect_same(m, roi, ko, kc, "ROI of drawing " + std::to_string(t));
  }
  cv::Mat full(20, 70, CV_8UC1, cv::Scalar(255)), empty(20, 70, CV_8UC1, cv::Scalar(0));
  expect_same(full, cv::Rect(0, 0, 70, 20), 3, 5, "full");
  expect_same(full, cv::Rect(3, 2, 60, 10), 3, 5, "full ROI");
  expect_same(empty, cv::Rect(0, 0, 70, 20), 3, 5, "empty");
  expect_same(cv::Mat(1, 1, CV_8UC1, cv::Scalar(255)), cv::Rect(0, 0, 1, 1), 3, 5, "1x1");
  // A rendered cable frame (speckle of the noise included) and tracked-size ROIs of it, one at
  // each image edge.
  CableCamera cam(CameraOptions{}, RenderOptions{});
  cv::Mat img, mask;
  cam.render(random_shapes(1, 43)[0], &img);
  cv::threshold(img, mask, 99, 255, cv::THRESH_BINARY_INV);
  expect_same(mask, cv::Rect(0, 0, mask.cols, mask.rows), 3, 5, "cable mask");
  expect_same(mask, cv::Rect(301, 157, 1001, 777), 3, 5, "cable mask ROI");
  expect_same(mask, cv::Rect(0, 0, 837, 519), 3, 5, "cable mask ROI top left");
  expect_same(mask, cv::Rect(mask.cols - 838, mask.rows - 520, 838, 520), 3, 5, "cable mask ROI bottom right");
  EXPECT_EQ(cases, 80);
}

TEST(ContourExtractor, PackedSegmentationMatchesOpenCv) {
  // pack_below must give cv::threshold(gray, threshold - 1, THRESH_BINARY_INV) bit for bit and
  // its count (cv::countNonZero), for thresholds at the ends and widths around the 64 px words.
  std::mt19937 rng(23);
  std::uniform_int_distribution<int> v(0, 255);
  int cases = 0;
  for (const int w : {1, 13, 63, 64, 65, 128, 191, 300}) {
    cv::Mat g(17, w, CV_8UC1);
    for (int y = 0; y < g.rows; ++y)
      for (int x = 0; x < g.cols; ++x) g.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(v(rng));
    for (const int t : {1, 2, 100, 128, 129, 255, 256}) {
      BitImage bits;
      const int count = pack_below(g, t, &bits);
      cv::Mat ours, theirs;
      bits.unpack(&ours);
      cv::threshold(g, theirs, t - 1, 255, cv::THRESH_BINARY_INV);
      EXPECT_EQ(cv::countNonZero(ours != theirs), 0) << w << " px wide, threshold " << t;
      EXPECT_EQ(count, cv::countNonZero(theirs)) << w << " px wide, threshold " << t;
      ++cases;
    }
  }
  CableCamera cam(CameraOptions{}, RenderOptions{});
  cv::Mat img, theirs, ours;
  cam.render(random_shapes(1, 47)[0], &img);
  BitImage bits;
  const int count = pack_below(img, 100, &bits);
  bits.unpack(&ours);
  cv::threshold(img, theirs, 99, 255, cv::THRESH_BINARY_INV);
  EXPECT_EQ(cv::countNonZero(ours != theirs), 0) << "cable frame";
  EXPECT_EQ(count, cv::countNonZero(theirs)) << "cable frame";
  EXPECT_EQ(cases, 56);
}

TEST(ContourExtractor, BlockProfileMarchMatchesScalar) {
  // Step 5's block march must give the scalar loop's edge offsets bit for bit (NaN where it
  // finds none) on random lines: across tile borders, image borders, outside, with both signs.
  std::mt19937 rng(31);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<std::pair<cv::Mat, bool>> images;
  CableCamera cam(CameraOptions{}, RenderOptions{});
  cv::Mat frame;
  cam.render(random_shapes(1, 53)[0], &frame);
  images.emplace_back(frame(cv::Rect(300, 200, 700, 500)).clone(), true);
  for (const cv::Size sz : {cv::Size(97, 70), cv::Size(2, 40), cv::Size(64, 64)}) {
    cv::Mat r(sz, CV_8UC1);
    cv::randu(r, 0, 256);
    cv::GaussianBlur(r, r, cv::Size(0, 0), 2.0);  // smoother profiles: longer marches
    images.emplace_back(r, false);
  }
  int lines_total = 0, found = 0, nan = 0;
  for (const auto& [img, invert] : images) {
    for (const float level : {40.0f, 110.0f, 127.5f, 140.0f, 200.0f}) {
      std::vector<ProfileLine> lines;
      for (int i = 0; i < 1500; ++i) {
        const double a = 2.0 * M_PI * u(rng);
        ProfileLine l{{u(rng) * (img.cols + 8) - 4, u(rng) * (img.rows + 8) - 4},
                      {std::cos(a), std::sin(a)},
                      u(rng) < 0.5 ? -1.0 : 1.0};
        if (i % 5 == 0) l.nrm = {0.0, 1.0};  // axis-aligned lines stay in one tile column
        if (i % 5 == 1 || i % 5 == 2) {  // on the quarter-pixel grid: steps land on pixels, tile and image borders
          l.p = {std::round(4.0 * l.p.x) / 4.0, std::round(4.0 * l.p.y) / 4.0};
          l.nrm = i % 5 == 1 ? cv::Point2d(1.0, 0.0) : cv::Point2d(0.0, 1.0);
        }
        lines.push_back(l);
      }
      const double reach = 4.0 + 30.0 * u(rng);
      const auto fast = profile_edges(img, invert, lines, reach, level, true);
      const auto ref = profile_edges(img, invert, lines, reach, level, false);
      ASSERT_EQ(fast.size(), lines.size());
      for (size_t i = 0; i < lines.size(); ++i) {
        const bool both_nan = std::isnan(fast[i]) && std::isnan(ref[i]);
        EXPECT_TRUE(both_nan || std::memcmp(&fast[i], &ref[i], sizeof(double)) == 0)
            << "line " << i << " level " << level << ": " << fast[i] << " vs " << ref[i];
        found += std::isfinite(ref[i]);
        nan += std::isnan(ref[i]);
      }
      lines_total += static_cast<int>(lines.size());
    }
  }
  EXPECT_EQ(lines_total, 30000);
  EXPECT_GT(found, 6000);  // enough edges found (and enough misses) for the comparison to mean something
  EXPECT_GT(nan, 3000);
  std::printf("profile march: %d lines, %d edges, %d none\n", lines_total, found, nan);
}

TEST(ContourExtractor, OptionsValidation) {
  ContourOptions o;
  o.mode = "rgb";
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("mode"), std::string::npos);
  o = ContourOptions{};
  o.K = 1;
  EXPECT_THROW(ContourExtractor{o}, std::invalid_argument);
  o = ContourOptions{};
  o.track_margin_px = -1.0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("track_margin_px"), std::string::npos);
}

}  // namespace
}  // namespace pliant::sensing
