// needle_ekf component logic (ekf_component_logic.hpp): timing of measurements against the
// filter clock, initial states, noise profiles, trial resets, covariance packing.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "estimation/needle_ekf/ekf_component_logic.hpp"

using namespace pliant::estimation;
using namespace pliant::estimation::ekf_component;

TEST(EkfComponent, NoiseProfiles) {
  const auto spec = noise_profile("spec");
  ASSERT_TRUE(spec.has_value());
  EXPECT_DOUBLE_EQ(spec->position_sigma_m, 1e-3);
  EXPECT_DOUBLE_EQ(spec->axis_sigma_rad, 0.5 * kDegToRad / std::sqrt(2.0));  // 0.5 deg total tilt
  const auto paper = noise_profile("paper");
  ASSERT_TRUE(paper.has_value());
  EXPECT_DOUBLE_EQ(paper->position_sigma_m, 3e-3);
  EXPECT_DOUBLE_EQ(paper->axis_sigma_rad, 1.5 * kDegToRad / std::sqrt(2.0));
  EXPECT_FALSE(noise_profile("Spec").has_value());
}

TEST(EkfComponent, InitialStateParameterIsMillimetresAndDegrees) {
  const State q = state_from_parameter({1, 2, 3, 3, 5, 5});
  EXPECT_DOUBLE_EQ(q[0], 1e-3);
  EXPECT_DOUBLE_EQ(q[2], 3e-3);
  EXPECT_DOUBLE_EQ(q[3], 3 * kDegToRad);
  EXPECT_DOUBLE_EQ(q[5], 5 * kDegToRad);
}

TEST(EkfComponent, StateFromPositionAxisReproducesTheHeading) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> ang(-1.4, 1.4);
  for (int i = 0; i < 200; ++i) {
    State truth;
    truth << 0.01, -0.02, 0.05, ang(rng), ang(rng), ang(rng);
    const Eigen::Vector3d axis = pliant::needle::heading(truth);
    const State q = state_from_position_axis(truth.head<3>(), axis, 0.25);
    EXPECT_NEAR((q.head<3>() - truth.head<3>()).norm(), 0.0, 1e-15);
    EXPECT_NEAR(q[3], truth[3], 1e-9);
    EXPECT_NEAR(q[4], truth[4], 1e-9);
    EXPECT_DOUBLE_EQ(q[5], 0.25);  // roll is not in a 5-DOF sample
    EXPECT_NEAR((pliant::needle::heading(q) - axis).norm(), 0.0, 1e-9);
  }
  // The paper's entry pose (3, 5, 5 deg): alpha and beta recovered, gamma as given.
  State entry;
  entry << 0, 0, 0, 3 * kDegToRad, 5 * kDegToRad, 5 * kDegToRad;
  const State q = state_from_position_axis(Eigen::Vector3d::Zero(), 2.0 * pliant::needle::heading(entry), entry[5]);
  EXPECT_NEAR((q - entry).norm(), 0.0, 1e-12);
}

TEST(EkfComponent, MeasurementPlan) {
  const std::int64_t t0 = 1'700'000'000'000'000'000;  // a wall-clock stamp (ns)
  EXPECT_EQ(plan_measurement(false, 0, t0, 60.0).action, StepAction::kInitialise);

  auto p = plan_measurement(true, t0, t0 + 25'000'000, 60.0);
  EXPECT_EQ(p.action, StepAction::kPredictUpdate);
  EXPECT_NEAR(p.dt_s, 0.025, 1e-12);  // ns -> s

  p = plan_measurement(true, t0, t0, 60.0);
  EXPECT_EQ(p.action, StepAction::kPredictUpdate);
  EXPECT_EQ(p.dt_s, 0.0);

  p = plan_measurement(true, t0, t0 - 1'000'000, 60.0);
  EXPECT_EQ(p.action, StepAction::kDropOutOfOrder);
  EXPECT_NEAR(p.dt_s, -1e-3, 1e-12);

  EXPECT_EQ(plan_measurement(true, t0, t0 + 61'000'000'000, 60.0).action, StepAction::kReinitialise);
  EXPECT_EQ(plan_measurement(true, t0, t0 + 59'000'000'000, 60.0).action, StepAction::kPredictUpdate);
}

TEST(EkfComponent, PredictionAcrossStampsFollowsTheInsertion) {
  // 2 s of noiseless 40 Hz samples at 1 mm/s: predicting by the planned dt with the unit's
  // speed keeps the filter on the true arc, so every innovation stays tiny.
  const double kappa = 1.0 / 0.121, u1 = 1e-3;
  State truth;
  truth << 0, 0, 0, 3 * kDegToRad, 5 * kDegToRad, 5 * kDegToRad;
  NeedleEkf f;
  ASSERT_TRUE(f.reset(truth));
  std::int64_t filter_ns = 5'000'000'000;
  for (int k = 1; k <= 80; ++k) {
    const std::int64_t stamp = 5'000'000'000 + k * 25'000'000;
    const StepPlan plan = plan_measurement(true, filter_ns, stamp, f.options().max_prediction_s);
    ASSERT_EQ(plan.action, StepAction::kPredictUpdate);
    const Speeds sp = speeds_for_prediction(true, 0.01, 0.5, u1, 0.0);
    ASSERT_EQ(f.predict(sp.u1, sp.u2, kappa, plan.dt_s), PredictStatus::kOk);
    filter_ns = stamp;
    truth = pliant::needle::propagate(truth, kappa, u1 * 0.025, 0.0);
    const auto r = f.update(Measurement::PositionAxis(truth.head<3>(), pliant::needle::heading(truth)));
    ASSERT_TRUE(r.accepted);
    EXPECT_LT(r.nis, 1e-3);
  }
  EXPECT_NEAR((f.state().head<3>() - truth.head<3>()).norm(), 0.0, 1e-6);
  EXPECT_NEAR(truth.head<3>().norm(), 2e-3, 1e-7);  // 2 s at 1 mm/s (chord deficit 2.3e-8)
}

TEST(EkfComponent, StaleOrMissingUnitStateMeansZeroSpeed) {
  auto s = speeds_for_prediction(true, 0.1, 0.5, 1e-3, 0.2);
  EXPECT_FALSE(s.stale);
  EXPECT_EQ(s.u1, 1e-3);
  EXPECT_EQ(s.u2, 0.2);
  s = speeds_for_prediction(true, 0.6, 0.5, 1e-3, 0.2);
  EXPECT_TRUE(s.stale);
  EXPECT_EQ(s.u1, 0.0);
  EXPECT_EQ(s.u2, 0.0);
  EXPECT_TRUE(speeds_for_prediction(false, 0.0, 0.5, 1e-3, 0.2).stale);
  EXPECT_TRUE(speeds_for_prediction(true, std::numeric_limits<double>::infinity(), 0.5, 1e-3, 0.2).stale);
  EXPECT_TRUE(speeds_for_prediction(true, 0.1, 0.5, std::nan(""), 0.2).stale);
}

TEST(EkfComponent, DepthResetDetector) {
  DepthResetDetector d(0.5e-3, 2e-3);
  // Jitter at the entry point and the start of an insertion: no reset.
  for (double z : {0.0, 0.3e-3, 0.0, 1.0e-3, 0.2e-3}) EXPECT_FALSE(d.update(z));
  for (double z : {5e-3, 50e-3, 150e-3, 150e-3, std::nan("")}) EXPECT_FALSE(d.update(z));
  EXPECT_TRUE(d.update(0.0));   // back at the entry: a new trial
  EXPECT_FALSE(d.update(0.0));  // once
  EXPECT_FALSE(d.update(1e-3));
  EXPECT_FALSE(d.update(3e-3));
  EXPECT_TRUE(d.update(0.4e-3));
}

TEST(EkfComponent, CovarianceIsPackedRowMajor) {
  Covariance P;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) P(i, j) = 10 * i + j;
  double out[36];
  pack_row_major(P, out);
  EXPECT_EQ(out[1 * 6 + 2], 12.0);
  EXPECT_EQ(out[2 * 6 + 1], 21.0);
  EXPECT_EQ(out[35], 55.0);
}

TEST(EkfComponent, DiagonalParameters) {
  EXPECT_TRUE(positive_diagonal({1, 2, 3, 4, 5, 6}).has_value());
  EXPECT_FALSE(positive_diagonal({1, 2, 3, 4, 5}).has_value());
  EXPECT_FALSE(positive_diagonal({1, 2, 0, 4, 5, 6}).has_value());
  EXPECT_FALSE(positive_diagonal({1, 2, std::nan(""), 4, 5, 6}).has_value());
}

TEST(EkfComponent, LogOccurrences) {
  EXPECT_FALSE(log_this_occurrence(0));
  EXPECT_TRUE(log_this_occurrence(1));
  EXPECT_TRUE(log_this_occurrence(2));
  EXPECT_FALSE(log_this_occurrence(3));
  EXPECT_TRUE(log_this_occurrence(1024));
  EXPECT_FALSE(log_this_occurrence(1025));
}

// ---------------------------------------------------------------- encoder odometry

TEST(EncoderOdometry, MeanSpeedsAreTheExactPositionIncrements) {
  // A shaft angle that changes speed between and within readbacks: the mean speed over
  // any interval inside the window is the angle increment over it (linear interpolation
  // between readbacks), not the latest sampled speed.
  EncoderOdometry odo;
  auto angle = [](double t) { return 2.0 * t + 0.5 * std::sin(7.0 * t); };
  for (int k = 0; k <= 50; ++k) {
    const double t = 0.01 * k;
    ASSERT_TRUE(odo.add(t, 1e-3 * t, angle(t)));
  }
  // Interval ends on readbacks: exact.
  auto s = odo.mean_speeds(0.10, 0.35, 0.02);
  ASSERT_TRUE(s.has_value());
  EXPECT_NEAR(s->first, 1e-3, 1e-12);
  EXPECT_NEAR(s->second, (angle(0.35) - angle(0.10)) / 0.25, 1e-9);
  // Ends between readbacks: the interpolation error of a 10 ms chord.
  s = odo.mean_speeds(0.105, 0.333, 0.02);
  ASSERT_TRUE(s.has_value());
  EXPECT_NEAR(s->second, (angle(0.333) - angle(0.105)) / 0.228, 2e-3);
  // Slightly past the newest readback: continues at the last interval's speed.
  s = odo.mean_speeds(0.49, 0.51, 0.02);
  ASSERT_TRUE(s.has_value());
  EXPECT_NEAR(s->second, (angle(0.50) - angle(0.49)) / 0.01, 1e-9);
}

TEST(EncoderOdometry, RefusesWhatItDoesNotCover) {
  EncoderOdometry odo;
  EXPECT_FALSE(odo.mean_speeds(0.0, 0.1, 0.02).has_value());  // empty
  odo.add(1.0, 0.0, 0.0);
  EXPECT_FALSE(odo.mean_speeds(1.0, 1.01, 0.02).has_value());  // one readback: no speed
  odo.add(1.01, 1e-5, 0.01);
  EXPECT_TRUE(odo.mean_speeds(1.0, 1.01, 0.02).has_value());
  EXPECT_FALSE(odo.mean_speeds(0.99, 1.01, 0.02).has_value());  // before the oldest
  EXPECT_FALSE(odo.mean_speeds(1.0, 1.05, 0.02).has_value());   // too far past the newest
  EXPECT_FALSE(odo.mean_speeds(1.01, 1.0, 0.02).has_value());   // backwards
  // Out-of-order and non-finite readbacks are dropped, the window unchanged.
  EXPECT_FALSE(odo.add(1.005, 0.0, 0.0));
  EXPECT_FALSE(odo.add(1.02, std::nan(""), 0.0));
  EXPECT_DOUBLE_EQ(odo.newest_time(), 1.01);
  // The ring keeps the newest kCapacity readbacks.
  for (int k = 2; k < 200; ++k) odo.add(1.0 + 0.01 * k, 0.0, 0.0);
  EXPECT_NEAR(odo.oldest_time(), 1.0 + 0.01 * (200 - EncoderOdometry::kCapacity), 1e-9);
  odo.clear();
  EXPECT_TRUE(odo.empty());
}

TEST(PredictionSpeeds, OdometryWhenCoveredElseTheReadbackAndAFreshTrack) {
  EncoderOdometry odo;
  for (int k = 0; k <= 10; ++k) odo.add(0.01 * k, 1e-3 * 0.01 * k, 0.5 * 0.01 * k);  // 1 mm/s, 0.5 rad/s
  OdometryTrack track;
  const Speeds readback{2e-3, -1.0, false};
  // Covered: the encoder increments, and the track remembers where the prediction ended.
  PredictionSpeeds u = prediction_speeds(track, odo, 0.02, 0.105, true, readback);
  EXPECT_TRUE(u.from_odometry);
  EXPECT_NEAR(u.u1, 1e-3, 1e-12);
  EXPECT_NEAR(u.u2, 0.5, 1e-9);
  // Past the extrapolation bound: the readback speeds, and the track forgets its end ...
  u = prediction_speeds(track, odo, 0.105, 0.10 + kOdometryMaxExtrapolation_s + 0.01, true, readback);
  EXPECT_FALSE(u.from_odometry);
  EXPECT_EQ(u.u1, 2e-3);
  EXPECT_EQ(u.u2, -1.0);
  // ... so that the next covered prediction starts from the readbacks, not from 0.105's end.
  odo.add(0.11, 1e-3 * 0.11, 0.9);  // the angle jumped: 0.9 rad instead of 0.055
  u = prediction_speeds(track, odo, 0.105, 0.11, true, readback);
  ASSERT_TRUE(u.from_odometry);
  double d0 = 0, a0 = 0;
  ASSERT_TRUE(odo.position(0.105, kOdometryMaxExtrapolation_s, &d0, &a0));
  EXPECT_NEAR(u.u2, (0.9 - a0) / 0.005, 1e-6);
  // A prediction on a copy (commit = false) leaves the track as it was.
  OdometryTrack copy = track;
  prediction_speeds(track, odo, 0.11, 0.115, false, readback);
  EXPECT_NEAR(prediction_speeds(track, odo, 0.11, 0.12, true, readback).u2,
              prediction_speeds(copy, odo, 0.11, 0.12, true, readback).u2, 1e-12);
}
