// The routing task's score against hand-made truth (routing_score.hpp): the chain's pin
// numbering from the bench's order, a contact made / on the wrong side / off in wrap, order.
#include "hwsim/routing_metrics/routing_score.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace pliant::hwsim::routing {
namespace {

constexpr double kDeg = M_PI / 180.0;

TEST(RoutingScore, ChainOrderIsIncreasingXThenY) {
  const auto o = chain_order({{0.1, 0.0}, {-0.2, 0.05}, {0.1, -0.1}});
  ASSERT_EQ(o.size(), 3u);
  EXPECT_EQ(o[0], 1);
  EXPECT_EQ(o[1], 2);
  EXPECT_EQ(o[2], 0);
}

TEST(RoutingScore, EveryContactMadeInOrderWithinTheTolerance) {
  // Bench order: pin B (x 0.1) first, pin A (x -0.1) second; the task's pin 1 is A.
  const std::vector<Point> centers{{0.1, 0.0}, {-0.1, 0.0}};
  const std::vector<TruthContact> truth{{true, -1, 170 * kDeg, 0.30}, {true, 1, 100 * kDeg, 0.12}};
  const Score s = score({{1, 1, 90 * kDeg}, {2, -1, 180 * kDeg}}, centers, {}, truth, 15 * kDeg, 1);
  ASSERT_EQ(s.contacts.size(), 2u);
  EXPECT_EQ(s.contacts[0].bench_index, 1);
  EXPECT_NEAR(s.contacts[0].wrap_error, 10 * kDeg, 1e-12);
  EXPECT_NEAR(s.contacts[1].wrap_error, -10 * kDeg, 1e-12);
  EXPECT_TRUE(s.all_made);
  EXPECT_EQ(s.contacts_made, 2);
  EXPECT_NEAR(s.max_abs_wrap_error, 10 * kDeg, 1e-12);
  EXPECT_EQ(s.summary, "pin 1 ccw 100.0 deg (err +10.0), pin 2 cw 170.0 deg (err -10.0)");
}

TEST(RoutingScore, WrongSideWrapOffNotTouchingAndOutOfOrderAreNotMade) {
  const std::vector<Point> centers{{-0.1, 0.0}, {0.1, 0.0}};
  // Pin 1 on the wrong side.
  Score s = score({{1, 1, 90 * kDeg}}, centers, {}, {{true, -1, 90 * kDeg, 0.1}, {}}, 15 * kDeg, 1);
  EXPECT_FALSE(s.contacts[0].side_ok);
  EXPECT_FALSE(s.all_made);
  EXPECT_EQ(s.contacts_made, 0);
  // Wrap 16 deg off: not made; the second is made but does not count (in order only).
  s = score({{1, 1, 90 * kDeg}, {2, 1, 90 * kDeg}}, centers, {}, {{true, 1, 106 * kDeg, 0.1}, {true, 1, 90 * kDeg, 0.3}},
            15 * kDeg, 1);
  EXPECT_FALSE(s.contacts[0].made);
  EXPECT_TRUE(s.contacts[1].made);
  EXPECT_EQ(s.contacts_made, 0);
  // Not touching: wrap 0, error = -nominal.
  s = score({{2, -1, 45 * kDeg}}, centers, {}, {{}, {false, 0, 0.0, 0.0}}, 15 * kDeg, 1);
  EXPECT_NEAR(s.contacts[0].wrap_error, -45 * kDeg, 1e-12);
  EXPECT_EQ(s.summary, "pin 2 cw 0.0 deg (err -45.0) not touching");
  // Both made but in the reverse order along the cable (pin 2 nearer F than pin 1).
  s = score({{1, 1, 90 * kDeg}, {2, 1, 90 * kDeg}}, centers, {}, {{true, 1, 90 * kDeg, 0.3}, {true, 1, 90 * kDeg, 0.1}},
            15 * kDeg, 1);
  EXPECT_EQ(s.contacts_made, 1);
  EXPECT_FALSE(s.all_made);
  // A pin the bench does not have.
  s = score({{3, 1, 90 * kDeg}}, centers, {}, {{}, {}}, 15 * kDeg, 1);
  EXPECT_EQ(s.contacts[0].bench_index, -1);
  EXPECT_FALSE(s.all_made);
}

// The first contact's wrap is judged when it was completed (90 deg then), not at the end
// (the second contact pulled it to 150 deg); the side must hold at both times.
TEST(RoutingScore, AContactsWrapIsJudgedAtItsCompletion) {
  const std::vector<Point> centers{{-0.1, 0.0}, {0.1, 0.0}};
  const std::vector<TruthContact> after_first{{true, 1, 92 * kDeg, 0.1}, {false, 0, 0.0, 0.0}};
  const std::vector<TruthContact> end{{true, 1, 150 * kDeg, 0.1}, {true, -1, 88 * kDeg, 0.35}};
  Score s = score({{1, 1, 90 * kDeg}, {2, -1, 90 * kDeg}}, centers, {after_first, end}, end, 15 * kDeg, 1);
  EXPECT_TRUE(s.all_made);
  EXPECT_NEAR(s.contacts[0].wrap, 92 * kDeg, 1e-12);
  EXPECT_NEAR(s.contacts[0].final_wrap, 150 * kDeg, 1e-12);
  EXPECT_NEAR(s.max_abs_wrap_error, 2 * kDeg, 1e-12);
  // The cable slipped off pin 1 by the end: not made.
  const std::vector<TruthContact> slipped{{false, 0, 0.0, 0.0}, {true, -1, 88 * kDeg, 0.35}};
  s = score({{1, 1, 90 * kDeg}, {2, -1, 90 * kDeg}}, centers, {after_first, slipped}, slipped, 15 * kDeg, 1);
  EXPECT_FALSE(s.contacts[0].made);
  EXPECT_EQ(s.contacts_made, 0);
}

}  // namespace
}  // namespace pliant::hwsim::routing
