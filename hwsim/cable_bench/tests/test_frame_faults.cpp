// The bench's garbage frames (frame_faults.hpp): schedule parsing and windows, the intruding
// cable's geometry, and that each kind, rendered by the bench camera, is what the pipeline's
// extractor refuses (status and a reason), while the clean frame between them is accepted.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "hwsim/cable_bench/cable_camera.hpp"
#include "hwsim/cable_bench/dual_gripper_bench.hpp"
#include "hwsim/cable_bench/frame_faults.hpp"
#include "sensing/camera_contours/contour_extractor.hpp"

namespace pliant::hwsim {
namespace {

TEST(FrameFaults, ScheduleParsesKindsAndWindows) {
  const FaultSchedule s(" black, blank ,no_cable,two_cables,crossing_cable", 2.0, 0.5);
  ASSERT_EQ(s.size(), 5u);
  EXPECT_EQ(s.window(1.99), -1);
  EXPECT_EQ(s.window(2.0), 0);
  EXPECT_EQ(s.kind(s.window(2.49)), FrameFault::kBlack);
  EXPECT_EQ(s.kind(s.window(2.5)), FrameFault::kBlank);
  EXPECT_EQ(s.kind(s.window(3.2)), FrameFault::kNoCable);
  EXPECT_EQ(s.kind(s.window(3.7)), FrameFault::kTwoCables);
  EXPECT_EQ(s.kind(s.window(4.3)), FrameFault::kCrossingCable);
  EXPECT_EQ(s.window(4.5), -1);
  EXPECT_EQ(s.kind(-1), FrameFault::kNone);
  EXPECT_DOUBLE_EQ(s.window_start(3), 3.5);
  EXPECT_DOUBLE_EQ(s.window_end(3), 4.0);
  EXPECT_TRUE(FaultSchedule("", 0.0, 1.0).empty());
  EXPECT_EQ(FaultSchedule("", 0.0, 1.0).window(0.5), -1);
}

TEST(FrameFaults, BadSchedulesNameTheEntry) {
  auto message = [](const std::string& kinds, double start, double duration) {
    try {
      FaultSchedule s(kinds, start, duration);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no throw");
  };
  EXPECT_NE(message("black,smoke", 0, 1).find("entry 2: unknown frame fault 'smoke'"), std::string::npos)
      << message("black,smoke", 0, 1);
  EXPECT_NE(message("black,,blank", 0, 1).find("empty entry at position 2"), std::string::npos);
  EXPECT_NE(message("black,", 0, 1).find("empty entry"), std::string::npos);
  EXPECT_NE(message("black", -1, 1).find("start"), std::string::npos);
  EXPECT_NE(message("black", 0, 0).find("duration"), std::string::npos);
  EXPECT_NE(message("black", 0, NAN).find("duration"), std::string::npos);
  EXPECT_THROW(parse_frame_fault("Black"), std::invalid_argument);
}

TEST(FrameFaults, IntrudingCableGeometry) {
  std::vector<Eigen::Vector2d> c;
  for (int i = 0; i <= 100; ++i) c.emplace_back(-0.2 + 0.004 * i, 0.05);  // 0.4 m, above y = 0
  const auto two = intruding_cable(c, FrameFault::kTwoCables);
  ASSERT_EQ(two.size(), c.size());
  for (std::size_t i = 0; i < c.size(); ++i) {
    EXPECT_NEAR(two[i].x(), c[i].x(), 1e-12);
    EXPECT_NEAR(two[i].y(), c[i].y() - 0.12, 1e-12);  // 0.3 L towards y = 0
  }
  const auto cross = intruding_cable(c, FrameFault::kCrossingCable);
  EXPECT_NEAR((cross[50] - c[50]).norm(), 0.0, 1e-12);  // through the middle point
  EXPECT_NEAR(cross[0].x(), c[50].x(), 1e-12);          // turned 90 degrees
  EXPECT_NEAR(std::abs(cross[0].y() - c[50].y()), 0.2, 1e-12);
  EXPECT_THROW(intruding_cable(c, FrameFault::kBlack), std::invalid_argument);
  EXPECT_THROW(intruding_cable({c[0]}, FrameFault::kTwoCables), std::invalid_argument);
}

TEST(FrameFaults, EachKindIsRefusedByTheExtractorWithAReason) {
  CableCamera cam(CameraOptions{}, RenderOptions{});
  DualGripperBench bench(DualGripperOptions{});
  std::vector<Eigen::Vector2d> nodes;
  bench.cable().nodes(&nodes);
  sensing::ContourExtractor ex(sensing::ContourOptions{});
  cv::Mat img;
  cam.render(nodes, &img);
  ASSERT_TRUE(ex.extract(img).ok());  // the clean start shape
  struct Case {
    FrameFault kind;
    sensing::ContourStatus status;
  };
  for (const Case& k : {Case{FrameFault::kBlack, sensing::ContourStatus::kNotFound},
                        Case{FrameFault::kBlank, sensing::ContourStatus::kNotFound},
                        Case{FrameFault::kNoCable, sensing::ContourStatus::kNotFound},
                        Case{FrameFault::kTwoCables, sensing::ContourStatus::kAmbiguous},
                        Case{FrameFault::kCrossingCable, sensing::ContourStatus::kRejected}}) {
    SCOPED_TRACE(to_string(k.kind));
    std::vector<Eigen::Vector2d> intruder;
    if (k.kind == FrameFault::kBlack) cam.render_uniform(0, &img);
    else if (k.kind == FrameFault::kBlank) cam.render_uniform(255, &img);
    else if (k.kind == FrameFault::kNoCable) cam.render(std::vector<const std::vector<Eigen::Vector2d>*>{}, &img);
    else {
      intruder = intruding_cable(nodes, k.kind);
      cam.render(std::vector<const std::vector<Eigen::Vector2d>*>{&nodes, &intruder}, &img);
    }
    ASSERT_EQ(img.type(), CV_8UC1);
    ASSERT_EQ(img.cols, 1936);
    const sensing::ContourResult r = ex.extract(img);
    EXPECT_EQ(r.status, k.status) << sensing::to_string(r.status) << ": " << r.reason;
    EXPECT_FALSE(r.reason.empty());
    EXPECT_TRUE(r.points.empty());
    std::printf("[fault] %-14s -> %s: %s\n", to_string(k.kind), sensing::to_string(r.status), r.reason.c_str());
  }
  cam.render(nodes, &img);
  EXPECT_TRUE(ex.extract(img).ok());  // and the cable is found again afterwards
  EXPECT_THROW(cam.render_uniform(256, &img), std::invalid_argument);
}

}  // namespace
}  // namespace pliant::hwsim
