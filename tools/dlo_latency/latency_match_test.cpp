// Seq-chain matching and percentiles of the latency probe on hand-made timelines.
#include <gtest/gtest.h>

#include "tools/dlo_latency/latency_match.hpp"

namespace pliant::tools::dlo_latency {
namespace {

constexpr std::int64_t kMs = 1000000;

TEST(LatencyMatch, FollowsTheSeqChainAndPicksTheFirstCommandAfterTheFeatures) {
  Samples s;
  // Images 10, 11, 12 at 0, 33, 66 ms. Contour seqs differ from image seqs (own writer count).
  s.images = {{10, 0, 0 * kMs, true, 2 * kMs}, {11, 0, 33 * kMs, true}, {12, 0, 66 * kMs, true}};
  s.contours = {{0, 10, 9 * kMs, true}, {1, 11, 43 * kMs, false}, {2, 12, 77 * kMs, true}};
  s.features = {{5, 0, 10 * kMs, true}, {6, 1, 44 * kMs, false}, {7, 2, 78 * kMs, true}};
  // Commands every 10 ms from -5 ms, plus one exactly at 44 ms (a command on the features).
  for (int k = 0; k < 10; ++k) s.commands.push_back((-5 + 10 * k) * kMs);
  s.commands.push_back(44 * kMs);
  const MatchReport r = match(s);
  ASSERT_EQ(r.frames.size(), 3u);
  EXPECT_EQ(r.frames[0].image_seq, 10u);
  EXPECT_DOUBLE_EQ(r.frames[0].image_to_contour_ms(), 9.0);
  EXPECT_DOUBLE_EQ(r.frames[0].contour_to_features_ms(), 1.0);
  EXPECT_DOUBLE_EQ(r.frames[0].features_to_command_ms(), 5.0);  // 15 ms command
  EXPECT_DOUBLE_EQ(r.frames[0].end_to_end_ms(), 15.0);
  EXPECT_DOUBLE_EQ(r.frames[0].image_delivery_ms(), 2.0);  // the probe received it 2 ms after
  EXPECT_EQ(r.frames[1].t_image_received, 0);
  EXPECT_DOUBLE_EQ(r.frames[1].features_to_command_ms(), 0.0);  // the command at 44 ms itself
  EXPECT_FALSE(r.frames[1].contour_ok);
  EXPECT_DOUBLE_EQ(r.frames[2].end_to_end_ms(), 19.0);  // 78 -> 85 ms
  EXPECT_EQ(r.without_contour + r.without_features + r.before_first_command + r.without_command, 0u);
}

TEST(LatencyMatch, CountsEveryKindOfUnmatchedSample) {
  Samples s;
  s.images = {{0, 0, 0, true}, {1, 0, 33 * kMs, true}, {2, 0, 66 * kMs, true}, {3, 0, 100 * kMs, true},
              {4, 0, 133 * kMs, true}};
  // Image 1 dropped by the extractor; contour of image 9 whose image the probe missed.
  s.contours = {{0, 0, 5 * kMs, true}, {1, 2, 70 * kMs, true}, {2, 3, 105 * kMs, true}, {3, 4, 138 * kMs, true},
                {4, 9, 300 * kMs, true}};
  // Features of contours 0 (before the servo commands), 2 and 3; none of contour 1.
  s.features = {{0, 0, 6 * kMs, true}, {1, 2, 106 * kMs, true}, {2, 3, 139 * kMs, true}};
  s.commands = {50 * kMs, 110 * kMs};  // nothing after 139 ms: end of the run
  const MatchReport r = match(s);
  ASSERT_EQ(r.frames.size(), 1u);
  EXPECT_EQ(r.frames[0].image_seq, 3u);
  EXPECT_EQ(r.images, 5u);
  EXPECT_EQ(r.without_contour, 1u);
  EXPECT_EQ(r.without_features, 1u);
  EXPECT_EQ(r.before_first_command, 1u);
  EXPECT_EQ(r.without_command, 1u);
  EXPECT_EQ(r.contour_without_image, 1u);
}

TEST(LatencyMatch, NegativeStagesAreCountedNotReported) {
  Samples s;
  s.images = {{0, 0, 10 * kMs, true}};
  s.contours = {{0, 0, 5 * kMs, true}};  // before its image: impossible on one clock
  s.features = {{0, 0, 6 * kMs, true}};
  s.commands = {0, 7 * kMs};
  const MatchReport r = match(s);
  EXPECT_TRUE(r.frames.empty());
  EXPECT_EQ(r.inconsistent, 1u);
}

TEST(LatencyMatch, NearestRankPercentiles) {
  std::vector<double> v;
  for (int i = 100; i >= 1; --i) v.push_back(i);  // 1..100, shuffled order does not matter
  const Percentiles p = percentiles(v);
  EXPECT_EQ(p.n, 100u);
  EXPECT_DOUBLE_EQ(p.p50, 50.0);
  EXPECT_DOUBLE_EQ(p.p90, 90.0);
  EXPECT_DOUBLE_EQ(p.p99, 99.0);
  EXPECT_DOUBLE_EQ(p.max, 100.0);
  EXPECT_DOUBLE_EQ(p.mean, 50.5);
  const Percentiles one = percentiles({3.0});
  EXPECT_DOUBLE_EQ(one.p50, 3.0);
  EXPECT_DOUBLE_EQ(one.p99, 3.0);
  EXPECT_EQ(percentiles({}).n, 0u);
}

TEST(LatencyMatch, TableNamesStagesAndCounts) {
  Samples s;
  s.images = {{0, 0, 0, true}};
  s.contours = {{0, 0, 2 * kMs, false}};
  s.features = {{0, 0, 3 * kMs, false}};
  s.commands = {1 * kMs, 4 * kMs};  // the servo was already commanding
  const std::string t = format_table(match(s));
  EXPECT_NE(t.find("image -> command (end to end)"), std::string::npos) << t;
  EXPECT_NE(t.find("rejected frames"), std::string::npos) << t;  // the one frame was rejected
  EXPECT_NE(t.find("frames matched 1 of 1 images"), std::string::npos) << t;
}

}  // namespace
}  // namespace pliant::tools::dlo_latency
