// curvature_fit component logic (insertion_segmenter.hpp): insertion segmentation from the
// unit readback, sample depths, the published summary; and the glue end to end with the
// calibration on synthetic insertions.
#include <gtest/gtest.h>

#include <random>

#include "estimation/curvature_fit/insertion_segmenter.hpp"
#include "synthetic_needle.hpp"

using namespace pliant::curvature_fit;
using Ev = InsertionSegmenter::Event;

namespace {

// Feeds a constant-speed segment at 20 Hz; returns the events seen (kNone left out).
struct Feeder {
  InsertionSegmenter seg;
  double t = 0.0, depth = 0.0, angle = 0.0;
  std::vector<InsertionSegmenter::Update> events;
  void run(double duration, double speed, double rot_speed = 0.0) {
    const double dt = 0.05;
    for (double e = 0.0; e < duration - 1e-9; e += dt) {
      t += dt;
      depth = std::max(0.0, depth + speed * dt);
      angle += rot_speed * dt;
      auto u = seg.update(t, depth, speed, angle);
      if (u.event != Ev::kNone) events.push_back(u);
    }
  }
  void jump_to(double d) {
    t += 0.05;
    depth = d;
    auto u = seg.update(t, depth, 0.0, angle);
    if (u.event != Ev::kNone) events.push_back(u);
  }
};

}  // namespace

TEST(InsertionSegmenter, InsertStopResetInsert) {
  Feeder f;
  f.run(1.0, 0.0);  // at the entry
  EXPECT_TRUE(f.events.empty());
  f.run(15.0, 0.01);  // 150 mm at 10 mm/s
  ASSERT_EQ(f.events.size(), 1u);
  EXPECT_EQ(f.events[0].event, Ev::kBegin);
  EXPECT_TRUE(f.seg.inserting());
  EXPECT_TRUE(f.seg.moving());
  f.run(0.5, 0.0);  // a pause shorter than stop_time (1 s) does not end it
  EXPECT_EQ(f.events.size(), 1u);
  EXPECT_FALSE(f.seg.moving());
  f.run(1.0, 0.0);
  ASSERT_EQ(f.events.size(), 2u);
  EXPECT_EQ(f.events[1].event, Ev::kEnd);
  EXPECT_NE(f.events[1].reason.find("stopped"), std::string::npos);
  EXPECT_FALSE(f.seg.inserting());
  f.run(5.0, 0.0);  // still at depth: nothing new
  EXPECT_EQ(f.events.size(), 2u);
  f.jump_to(0.0);   // the bench returns to the entry
  f.run(2.0, 0.01);
  ASSERT_EQ(f.events.size(), 3u);
  EXPECT_EQ(f.events[2].event, Ev::kBegin);
}

TEST(InsertionSegmenter, DepthResetEndsAnInsertionAndArmsTheNext) {
  Feeder f;
  f.run(0.2, 0.0);
  f.run(5.0, 0.02);
  f.jump_to(0.0);  // straight back to the entry while moving: ends it
  ASSERT_EQ(f.events.size(), 2u);
  EXPECT_EQ(f.events[1].event, Ev::kEnd);
  EXPECT_NE(f.events[1].reason.find("entry"), std::string::npos);
  f.run(1.0, 0.02);
  ASSERT_EQ(f.events.size(), 3u);
  EXPECT_EQ(f.events[2].event, Ev::kBegin);
}

TEST(InsertionSegmenter, RotationAborts) {
  Feeder f;
  f.run(0.2, 0.0);
  f.run(2.0, 0.01);
  f.run(1.0, 0.01, 0.2);  // 0.2 rad/s: beyond 0.05 rad after 0.25 s
  ASSERT_EQ(f.events.size(), 2u);
  EXPECT_EQ(f.events[1].event, Ev::kAbort);
  EXPECT_FALSE(f.seg.inserting());
  f.run(2.0, 0.01);  // continuing is not a new insertion: it did not start at the entry
  EXPECT_EQ(f.events.size(), 2u);
}

TEST(InsertionSegmenter, RetractionEnds) {
  Feeder f;
  f.run(0.2, 0.0);
  f.run(5.0, 0.01);
  f.run(0.5, -0.01);  // 5 mm back (> 2 mm)
  ASSERT_EQ(f.events.size(), 2u);
  EXPECT_EQ(f.events[1].event, Ev::kEnd);
  EXPECT_NE(f.events[1].reason.find("retracted"), std::string::npos);
}

TEST(InsertionSegmenter, StartingMidInsertionWaitsForTheEntry) {
  Feeder f;
  f.depth = 0.05;
  f.run(3.0, 0.01);
  EXPECT_TRUE(f.events.empty());
  EXPECT_FALSE(f.seg.inserting());
  f.jump_to(0.0);
  f.run(1.0, 0.01);
  ASSERT_EQ(f.events.size(), 1u);
  EXPECT_EQ(f.events[0].event, Ev::kBegin);
}

TEST(InsertionSegmenter, NonFiniteReadingsAreIgnored) {
  InsertionSegmenter s;
  EXPECT_EQ(s.update(0.0, 0.0, 0.0, 0.0).event, Ev::kNone);
  EXPECT_EQ(s.update(0.1, std::nan(""), 0.01, 0.0).event, Ev::kNone);
  EXPECT_FALSE(s.inserting());
  EXPECT_EQ(s.update(0.2, 1e-3, 0.01, 0.0).event, Ev::kBegin);
  EXPECT_EQ(s.update(0.3, 2e-3, std::nan(""), 0.0).event, Ev::kNone);
  EXPECT_TRUE(s.inserting());
}

TEST(InsertionSegmenter, OptionsValidate) {
  SegmenterOptions o;
  EXPECT_TRUE(o.IsValid());
  o.stop_time = 0.0;
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("stop_time"), std::string::npos);
}

TEST(InsertionSegmenter, DepthAtExtrapolatesWithinLimits) {
  EXPECT_DOUBLE_EQ(depth_at(10.05, 10.0, 0.05, 0.001), 0.05 + 0.00005);
  EXPECT_DOUBLE_EQ(depth_at(9.98, 10.0, 0.05, 0.001), 0.05 - 0.00002);
  EXPECT_DOUBLE_EQ(depth_at(20.0, 10.0, 0.05, 0.001), 0.05 + 0.0001);  // clamped to 0.1 s
}

TEST(InsertionSegmenter, SummaryOfTheResult) {
  CalibrationResult r;
  r.num_accepted = 2;
  r.mean_radius = 0.12;
  r.radius_sem = 0.001;
  r.radius_sd = 0.0014;
  r.curvature = 1 / 0.12;
  r.curvature_se = 0.001 / (0.12 * 0.12);
  InsertionResult a, b, c;
  a.accepted = b.accepted = true;
  a.fit.rms_residual = 0.003;
  b.fit.rms_residual = 0.004;
  c.accepted = false;
  c.fit.rms_residual = 1.0;  // rejected: not counted
  r.insertions = {a, b, c};
  const auto s = summarize(r);
  EXPECT_EQ(s.insertions, 2);
  EXPECT_DOUBLE_EQ(s.radius, 0.12);
  EXPECT_DOUBLE_EQ(s.radius_se, 0.001);
  EXPECT_DOUBLE_EQ(s.radius_sd, 0.0014);
  EXPECT_NEAR(s.residual_rms, std::sqrt((9e-6 + 16e-6) / 2), 1e-15);
  RobustLoss l{};
  EXPECT_TRUE(parse_loss("huber", &l));
  EXPECT_EQ(l, RobustLoss::kHuber);
  EXPECT_FALSE(parse_loss("tukey", &l));
}

TEST(InsertionSegmenter, GlueRecoversTheRadiusOfSimulatedTrials) {
  // Three trials as the bench runs them: unit_state at 50 Hz, tracker at 40 Hz, insertion at
  // 10 mm/s to 150 mm, a 3 s hold at depth, then a jump back to the entry. Points are taken
  // the way the component does (only while moving, depth from depth_at).
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 0.3e-3);
  const double radii[] = {0.118, 0.121, 0.125};
  CurvatureCalibration cal;
  InsertionSegmenter seg;
  int ended = 0, held_samples_offered = 0;
  double t = 0.0;
  for (double r : radii) {
    test::NeedlePath path = test::random_path(rng, r);
    double depth = 0.0, unit_t = 0.0, unit_depth = 0.0, unit_speed = 0.0;
    double next_unit = t, next_track = t;
    const double t_start = t + 0.5, t_stop = t_start + 15.0, t_end = t_stop + 3.0;
    while (t < t_end) {
      const double speed = (t >= t_start && t < t_stop) ? 0.01 : 0.0;
      const double dt = 0.001;
      t += dt;
      depth += speed * dt;
      if (t >= next_unit) {
        next_unit += 0.02;
        unit_t = t, unit_depth = depth, unit_speed = speed;
        const auto ev = seg.update(t, depth, speed, 0.0);
        if (ev.event == Ev::kBegin) cal.begin_insertion();
        if (ev.event == Ev::kEnd) {
          ASSERT_TRUE(cal.end_insertion().has_value());
          ++ended;
        }
      }
      if (t >= next_track) {
        next_track += 0.025;
        if (!seg.inserting()) continue;
        if (!seg.moving()) {
          ++held_samples_offered;
          continue;
        }
        const Eigen::Vector3d p = path.at(depth) + Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
        cal.add_point(p, depth_at(t, unit_t, unit_depth, unit_speed));
      }
    }
    const auto ev = seg.update(t, 0.0, 0.0, 0.0);  // back to the entry
    EXPECT_EQ(ev.event, Ev::kNone);                 // already ended by the stop
  }
  EXPECT_EQ(ended, 3);
  EXPECT_GT(held_samples_offered, 0);
  const auto res = cal.result();
  ASSERT_TRUE(res.ok) << res.FullReport();
  EXPECT_EQ(res.num_accepted, 3);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(res.insertions[i].fit.radius, radii[i], 2e-3) << res.FullReport();
  EXPECT_NEAR(res.mean_radius, (0.118 + 0.121 + 0.125) / 3, 1.5e-3);
  const auto s = summarize(res);
  EXPECT_EQ(s.insertions, 3);
  EXPECT_LT(s.residual_rms, 1e-3);
}
