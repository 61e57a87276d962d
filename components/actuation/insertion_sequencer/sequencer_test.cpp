// Insertion sequencer state machine: trial progression, reset acknowledgement, settling,
// completion, saturation, stale input and stop handling, timeouts.
#include <gtest/gtest.h>

#include <cmath>

#include "actuation/insertion_sequencer/sequencer.hpp"

namespace pliant::actuation {
namespace {

// A unit that follows the commanded speed exactly and resets its depth on a new trial.
struct FakeUnit {
  double depth = 0.0;
  std::uint32_t trial = 0;
  void apply(const SequencerCommand& c, double dt) {
    if (c.trial != trial) {
      trial = c.trial;
      depth = 0.0;
    }
    depth += c.insertion_speed * dt;
  }
};

SequencerOptions fast_options() {
  SequencerOptions o;
  o.trials = 3;
  o.speed = 0.005;
  o.depth = 0.05;
  o.settle = 1.0;
  return o;
}

TEST(InsertionSequencer, RunsAllTrialsEachWithANewTrialNumber) {
  InsertionSequencer seq(fast_options());
  FakeUnit unit;
  const double dt = 0.02;
  std::vector<std::uint32_t> trials_seen;
  std::vector<double> max_depth(5, 0.0);
  double t = 0;
  for (; t < 100 && seq.phase() != InsertionSequencer::Phase::kDone; t += dt) {
    const SequencerCommand c = seq.update({t, true, unit.depth, false});
    EXPECT_EQ(c.rotation_speed, 0.0);
    EXPECT_GE(c.insertion_speed, 0.0);
    if (trials_seen.empty() || trials_seen.back() != c.trial) trials_seen.push_back(c.trial);
    unit.apply(c, dt);
    max_depth[c.trial] = std::max(max_depth[c.trial], unit.depth);
  }
  ASSERT_EQ(seq.phase(), InsertionSequencer::Phase::kDone);
  EXPECT_EQ(trials_seen, (std::vector<std::uint32_t>{1, 2, 3}));
  EXPECT_EQ(seq.completed(), 3);
  EXPECT_EQ(seq.timeouts(), 0);
  for (int k = 1; k <= 3; ++k) EXPECT_NEAR(max_depth[k], 0.05, 0.005 * dt + 1e-12) << "trial " << k;
  // Three insertions of 10 s plus three settles of 1 s.
  EXPECT_NEAR(t, 33.0, 0.2);
  // Done: zero commands with the last trial number, forever.
  for (int i = 0; i < 100; ++i) {
    const SequencerCommand c = seq.update({t + i, true, unit.depth, false});
    EXPECT_EQ(c.insertion_speed, 0.0);
    EXPECT_EQ(c.trial, 3u);
  }
}

TEST(InsertionSequencer, SettlesWithZeroSpeedBetweenTrials) {
  InsertionSequencer seq(fast_options());
  // Depth reached immediately (after the unit showed a reset depth first).
  EXPECT_GT(seq.update({0.0, true, 0.0, false}).insertion_speed, 0.0);
  SequencerCommand c = seq.update({0.1, true, 0.05, false});
  EXPECT_EQ(seq.phase(), InsertionSequencer::Phase::kSettling);
  EXPECT_EQ(c.insertion_speed, 0.0);
  EXPECT_EQ(c.trial, 1u);
  c = seq.update({0.9, true, 0.05, false});
  EXPECT_EQ(c.insertion_speed, 0.0);
  EXPECT_EQ(c.trial, 1u);
  c = seq.update({1.2, true, 0.05, false});
  EXPECT_EQ(c.trial, 2u);
  EXPECT_EQ(seq.phase(), InsertionSequencer::Phase::kInserting);
  EXPECT_FALSE(seq.take_event().empty());
  EXPECT_TRUE(seq.take_event().empty());
}

TEST(InsertionSequencer, OldDepthOfThePreviousTrialDoesNotEndTheNewOne) {
  InsertionSequencer seq(fast_options());
  seq.update({0.0, true, 0.0, false});
  seq.update({0.1, true, 0.05, false});   // trial 1 done
  seq.update({1.2, true, 0.05, false});   // trial 2 starts
  ASSERT_EQ(seq.trial(), 2u);
  // The readback still shows the previous trial's depth: keep inserting.
  SequencerCommand c = seq.update({1.3, true, 0.05, false});
  EXPECT_EQ(seq.phase(), InsertionSequencer::Phase::kInserting);
  EXPECT_GT(c.insertion_speed, 0.0);
  seq.update({1.4, true, 0.0, false});  // the unit reset
  c = seq.update({1.5, true, 0.05, false});
  EXPECT_EQ(seq.phase(), InsertionSequencer::Phase::kSettling);
  EXPECT_EQ(c.insertion_speed, 0.0);
}

TEST(InsertionSequencer, StaleInputOrStopGivesZeroAndFreezesTimers) {
  InsertionSequencer seq(fast_options());
  SequencerCommand c = seq.update({0.0, false, 0.0, false});
  EXPECT_TRUE(c.holding);
  EXPECT_EQ(c.insertion_speed, 0.0);
  c = seq.update({0.1, true, 0.0, false});
  EXPECT_FALSE(c.holding);
  EXPECT_GT(c.insertion_speed, 0.0);
  c = seq.update({0.2, true, 0.01, true});  // stop engaged
  EXPECT_TRUE(c.holding);
  EXPECT_EQ(c.insertion_speed, 0.0);
  c = seq.update({0.3, true, std::nan(""), false});  // garbage readback
  EXPECT_TRUE(c.holding);
  EXPECT_EQ(c.insertion_speed, 0.0);
  // Settling does not advance while holding.
  seq.update({0.4, true, 0.05, false});
  ASSERT_EQ(seq.phase(), InsertionSequencer::Phase::kSettling);
  seq.update({5.0, false, 0.05, false});
  seq.update({5.1, true, 0.05, false});
  EXPECT_EQ(seq.trial(), 1u);  // 0.1 s of fresh settling so far, not 4.7 s
  seq.update({6.2, true, 0.05, false});
  EXPECT_EQ(seq.trial(), 2u);
}

TEST(InsertionSequencer, SaturatesTheSpeed) {
  SequencerOptions o = fast_options();
  o.speed = 0.05;
  o.max_speed = 0.01;
  InsertionSequencer seq(o);
  const SequencerCommand c = seq.update({0.0, true, 0.0, false});
  EXPECT_EQ(c.insertion_speed, 0.01);
  EXPECT_TRUE(c.saturated);
}

TEST(InsertionSequencer, TrialTimesOutWhenTheUnitNeverGetsThere) {
  SequencerOptions o = fast_options();
  o.trials = 1;
  o.trial_timeout = 3.0;
  InsertionSequencer seq(o);
  double t = 0;
  for (; t < 10 && seq.phase() == InsertionSequencer::Phase::kInserting; t += 0.1) seq.update({t, true, 0.02, false});
  EXPECT_EQ(seq.phase(), InsertionSequencer::Phase::kSettling);
  EXPECT_NEAR(t, 3.1, 0.15);
  EXPECT_EQ(seq.timeouts(), 1);
}

TEST(InsertionSequencer, RejectsInvalidOptions) {
  SequencerOptions o;
  o.trials = 0;
  EXPECT_THROW(InsertionSequencer{o}, std::invalid_argument);
  o = SequencerOptions();
  o.speed = std::nan("");
  EXPECT_THROW(InsertionSequencer{o}, std::invalid_argument);
  o = SequencerOptions();
  o.depth = -1;
  EXPECT_THROW(InsertionSequencer{o}, std::invalid_argument);
}

}  // namespace
}  // namespace pliant::actuation

// ---- registration tour ----
namespace pliant::actuation {
namespace {

// A unit that follows the commanded speeds exactly (integrated at the command rate).
struct IdealUnit {
  double depth = 0.0, angle = 0.0;
  void apply(const SequencerCommand& c, double dt) {
    depth += c.insertion_speed * dt;
    angle += c.rotation_speed * dt;
  }
};

TEST(RegistrationTour, VisitsEveryStationAndRestsThereForTheDwell) {
  RegistrationTourOptions o;
  o.depths = {0.0, 0.01};
  o.angles = {0.0, 1.0, 2.0};
  o.dwell = 0.5;
  o.start_delay = 1.0;
  RegistrationTour tour(o);
  ASSERT_EQ(tour.stations(), 6);
  IdealUnit u;
  std::vector<std::pair<double, double>> rests;  // where the unit stood still at the start of a dwell
  const double dt = 0.02;
  RegistrationTour::Phase last = tour.phase();
  double max_depth = 0.0;
  for (int k = 0; k < 5000 && tour.phase() != RegistrationTour::Phase::kDone; ++k) {
    SequencerInput in;
    in.t = k * dt;
    in.unit_fresh = true;
    in.depth = u.depth;
    const SequencerCommand c = tour.update(in, u.angle);
    EXPECT_GE(c.insertion_speed, 0.0);  // never retracts
    if (in.t < o.start_delay) {
      EXPECT_EQ(tour.phase(), RegistrationTour::Phase::kStarting);
    }
    if (tour.phase() == RegistrationTour::Phase::kDwelling) {
      EXPECT_EQ(c.insertion_speed, 0.0);
      EXPECT_EQ(c.rotation_speed, 0.0);
      if (last != RegistrationTour::Phase::kDwelling) rests.emplace_back(u.depth, u.angle);
    }
    last = tour.phase();
    u.apply(c, dt);
    max_depth = std::max(max_depth, u.depth);
  }
  ASSERT_EQ(tour.phase(), RegistrationTour::Phase::kDone);
  EXPECT_EQ(tour.skipped(), 0);
  // Depth-major; the angles run back at the second depth (no full unwinding turn).
  const std::vector<std::pair<double, double>> want{{0.0, 0.0}, {0.0, 1.0}, {0.0, 2.0},
                                                    {0.01, 2.0}, {0.01, 1.0}, {0.01, 0.0}};
  ASSERT_EQ(rests.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) {
    EXPECT_NEAR(rests[i].first, want[i].first, 2.1e-5) << "station " << i;
    EXPECT_NEAR(rests[i].second, want[i].second, 3.1e-3) << "station " << i;
  }
  EXPECT_LT(max_depth, 0.01 + 2e-5);
}

TEST(RegistrationTour, HoldsOnAStaleReadbackAndRejectsDecreasingDepths) {
  RegistrationTour tour(RegistrationTourOptions{});
  SequencerInput in;
  in.t = 0.0;
  in.unit_fresh = false;
  const SequencerCommand c = tour.update(in, 0.0);
  EXPECT_TRUE(c.holding);
  EXPECT_EQ(c.insertion_speed, 0.0);
  RegistrationTourOptions bad;
  bad.depths = {0.02, 0.01};
  std::string why;
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_NE(why.find("does not retract"), std::string::npos) << why;
  EXPECT_THROW(RegistrationTour{bad}, std::invalid_argument);
}

}  // namespace
}  // namespace pliant::actuation
