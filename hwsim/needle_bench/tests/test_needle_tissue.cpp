// Needle bench physics (needle_tissue.hpp): closed-form arcs, rotation, unit limits,
// watchdog, trial resets and curvature draws, layered media, coil pose, encoders.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "hwsim/needle_bench/needle_tissue.hpp"

namespace pliant::hwsim {
namespace {

constexpr double kDt = 0.005;  // 200 Hz physics

// The base mechanics without the bench effects (they have their own tests below).
NeedleTissueOptions base_options() {
  NeedleTissueOptions o;
  o.effects = TissueEffects::none();
  return o;
}

NeedleTissueOptions exact_options() {
  NeedleTissueOptions o = base_options();
  o.radius_sd = 0.0;  // radius = radius_mean exactly
  return o;
}

// Commands every step (fresh) until `until(sim)` holds or max_steps pass.
template <class Pred>
int drive(NeedleTissueSim& sim, double u1, double u2, Pred until, int max_steps = 1000000) {
  int n = 0;
  while (!until(sim) && n < max_steps) {
    sim.command(u1, u2, sim.trial());
    sim.step(kDt);
    ++n;
  }
  return n;
}

void stop_unit(NeedleTissueSim& sim) {
  drive(sim, 0.0, 0.0, [](const NeedleTissueSim& s) { return s.insertion_speed() == 0.0 && s.rotation_speed() == 0.0; });
}

TEST(NeedleTissue, StraightInsertionFollowsCircleOfRadiusOneOverKappa) {
  NeedleTissueSim sim(exact_options());
  const double r = 0.121;
  EXPECT_DOUBLE_EQ(sim.trial_radius(), r);
  EXPECT_NEAR(sim.kappa_at_tip(), 1.0 / r, 1e-12);
  drive(sim, 0.005, 0.0, [](const NeedleTissueSim& s) { return s.inserted_length() >= 0.10; });
  const double s = sim.inserted_length();
  const Eigen::Vector3d p = sim.tip_position();
  // Bends towards the tip's -y: a circle in the y-z plane centred at (0, -r, 0).
  EXPECT_NEAR(p.x(), 0.0, 1e-12);
  EXPECT_NEAR(p.y(), -r * (1.0 - std::cos(s / r)), 1e-9);
  EXPECT_NEAR(p.z(), r * std::sin(s / r), 1e-9);
  EXPECT_NEAR((p - Eigen::Vector3d(0, -r, 0)).norm(), r, 1e-9);
  EXPECT_GT(s, 0.10 - 1e-4);
}

TEST(NeedleTissue, HalfTurnMidInsertionBendsTheOtherWay) {
  NeedleTissueSim sim(exact_options());
  const double r = 0.121, s1 = 0.06;
  drive(sim, 0.005, 0.0, [&](const NeedleTissueSim& s) { return s.inserted_length() >= s1 - 0.005 * kDt; });
  stop_unit(sim);
  const double s1_actual = sim.inserted_length();
  // Rotate the shaft by pi on the spot (proportional approach, then hold).
  for (int i = 0; i < 100000 && !(std::abs(sim.shaft_angle() - M_PI) < 2e-5 && sim.rotation_speed() == 0.0); ++i) {
    const double e = M_PI - sim.shaft_angle();
    sim.command(0.0, std::clamp(5.0 * e, -1.0, 1.0), 0);
    sim.step(kDt);
  }
  ASSERT_NEAR(sim.shaft_angle(), M_PI, 1e-4);
  EXPECT_NEAR(sim.inserted_length(), s1_actual, 1e-15);  // rotation does not insert
  const Eigen::Vector3d p1 = sim.tip_position();
  const Eigen::Vector3d h1 = needle::heading(sim.tip_state());
  drive(sim, 0.005, 0.0, [](const NeedleTissueSim& s) { return s.inserted_length() >= 0.12; });
  const double d = sim.inserted_length() - s1_actual;
  const double phi1 = s1_actual / r;
  const Eigen::Vector3d p = sim.tip_position();
  // Second arc curves towards +y: heading angle phi1 - d / r.
  EXPECT_NEAR(p.y(), p1.y() - r * (std::cos(phi1 - d / r) - std::cos(phi1)), 2e-5);
  EXPECT_NEAR(p.z(), p1.z() - r * (std::sin(phi1 - d / r) - std::sin(phi1)), 2e-5);
  EXPECT_NEAR(p.x(), 0.0, 2e-5);
  // The heading turned back by d / r (an S-curve): from -sin(phi1) to -sin(phi1 - d / r).
  const Eigen::Vector3d h = needle::heading(sim.tip_state());
  EXPECT_NEAR(h1.y(), -std::sin(phi1), 1e-9);
  EXPECT_NEAR(h.y(), -std::sin(phi1 - d / r), 2e-4);
  EXPECT_GT(h.y() - h1.y(), 0.4);
}

TEST(NeedleTissue, SpeedLimitsClampAndAreCounted) {
  NeedleTissueSim sim(exact_options());
  const auto& lim = sim.options().unit;
  drive(sim, 1.0, -100.0, [](const NeedleTissueSim& s) { return s.time() > 1.0; });
  EXPECT_DOUBLE_EQ(sim.insertion_speed(), lim.max_insertion_speed);
  EXPECT_DOUBLE_EQ(sim.rotation_speed(), -lim.max_rotation_speed);
  EXPECT_TRUE(sim.saturated());
  EXPECT_GT(sim.counters().clamped_commands, 0u);
  // Within limits and settled: not saturated.
  drive(sim, 0.004, 1.0, [](const NeedleTissueSim& s) { return s.time() > 2.0; });
  EXPECT_DOUBLE_EQ(sim.insertion_speed(), 0.004);
  EXPECT_DOUBLE_EQ(sim.rotation_speed(), 1.0);
  EXPECT_FALSE(sim.saturated());
}

TEST(NeedleTissue, AccelerationLimitsRampTheSpeeds) {
  NeedleTissueSim sim(exact_options());
  const auto& lim = sim.options().unit;
  sim.command(0.008, 6.0, 0);
  sim.step(kDt);
  EXPECT_NEAR(sim.insertion_speed(), lim.max_insertion_accel * kDt, 1e-15);
  EXPECT_NEAR(sim.rotation_speed(), lim.max_rotation_accel * kDt, 1e-12);
  EXPECT_TRUE(sim.saturated());
  // Distance under constant acceleration: a t^2 / 2 (trapezoid is exact).
  EXPECT_NEAR(sim.inserted_length(), 0.5 * lim.max_insertion_accel * kDt * kDt, 1e-15);
  for (int i = 1; i < 20; ++i) {
    sim.command(0.008, 6.0, 0);
    sim.step(kDt);
  }
  EXPECT_NEAR(sim.insertion_speed(), 20 * lim.max_insertion_accel * kDt, 1e-12);  // 0.005 < 0.008
  EXPECT_NEAR(sim.inserted_length(), 0.5 * lim.max_insertion_accel * std::pow(20 * kDt, 2), 1e-12);
}

TEST(NeedleTissue, StaleCommandDeceleratesToZero) {
  NeedleTissueSim sim(exact_options());
  drive(sim, 0.005, 2.0, [](const NeedleTissueSim& s) { return s.time() >= 1.0; });
  ASSERT_DOUBLE_EQ(sim.insertion_speed(), 0.005);
  EXPECT_EQ(sim.counters().watchdog_stops, 0u);
  const double t_last = sim.time();
  // No more commands: still moving within the timeout...
  while (sim.time() < t_last + sim.options().command_timeout - 2 * kDt) sim.step(kDt);
  EXPECT_DOUBLE_EQ(sim.insertion_speed(), 0.005);
  EXPECT_FALSE(sim.command_stale());
  // ... then the watchdog ramps both speeds down at the acceleration limits.
  for (int i = 0; i < 4; ++i) sim.step(kDt);
  EXPECT_TRUE(sim.command_stale());
  EXPECT_LT(sim.insertion_speed(), 0.005);
  EXPECT_GT(sim.insertion_speed(), 0.0);
  while (sim.time() < t_last + 1.0) sim.step(kDt);
  EXPECT_EQ(sim.insertion_speed(), 0.0);
  EXPECT_EQ(sim.rotation_speed(), 0.0);
  EXPECT_EQ(sim.counters().watchdog_stops, 1u);
  const double s = sim.inserted_length();
  sim.step(kDt);
  EXPECT_EQ(sim.inserted_length(), s);
}

TEST(NeedleTissue, BadCommandsAreSanitisedAndCounted) {
  NeedleTissueSim sim(exact_options());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int i = 0; i < 100; ++i) {
    sim.command(nan, std::numeric_limits<double>::infinity(), 0);
    sim.step(kDt);
    sim.command(-0.01, nan, 0);
    sim.step(kDt);
  }
  EXPECT_EQ(sim.inserted_length(), 0.0);
  EXPECT_EQ(sim.shaft_angle(), 0.0);
  EXPECT_EQ(sim.counters().non_finite_commands, 300u);  // NaN + inf, then NaN
  EXPECT_EQ(sim.counters().negative_insertion_commands, 100u);
  EXPECT_TRUE(sim.tip_state().allFinite());
}

TEST(NeedleTissue, EStopHoldsTheUnit) {
  NeedleTissueSim sim(exact_options());
  sim.set_stop(true);
  drive(sim, 0.005, 1.0, [](const NeedleTissueSim& s) { return s.time() >= 0.5; });
  EXPECT_EQ(sim.inserted_length(), 0.0);
  sim.set_stop(false);
  drive(sim, 0.005, 1.0, [](const NeedleTissueSim& s) { return s.time() >= 1.0; });
  EXPECT_GT(sim.inserted_length(), 0.0);
}

TEST(NeedleTissue, NewTrialResetsToEntryAndDrawsNewCurvature) {
  NeedleTissueOptions o = base_options();
  o.seed = 7;
  NeedleTissueSim sim(o);
  const double r0 = sim.trial_radius();
  // A new trial number before anything was inserted keeps the draw.
  sim.command(0.0, 0.0, 1);
  EXPECT_EQ(sim.trial(), 1u);
  EXPECT_EQ(sim.trial_radius(), r0);
  EXPECT_EQ(sim.counters().trials, 0u);
  drive(sim, 0.005, 0.0, [](const NeedleTissueSim& s) { return s.inserted_length() >= 0.02; });
  EXPECT_GT(sim.tip_position().norm(), 0.019);
  sim.command(0.0, 0.0, 2);
  EXPECT_EQ(sim.trial(), 2u);
  EXPECT_EQ(sim.counters().trials, 1u);
  EXPECT_NE(sim.trial_radius(), r0);
  EXPECT_EQ(sim.inserted_length(), 0.0);
  EXPECT_EQ(sim.tip_position().norm(), 0.0);
  EXPECT_EQ(sim.insertion_speed(), 0.0);
  const RadiusStats st = sim.radius_stats();
  EXPECT_EQ(st.count, 1u);  // trial 2 has not inserted yet
  EXPECT_NEAR(st.mean, r0, 1e-9 * r0);
}

TEST(NeedleTissue, CurvatureDrawsHaveTheRequestedMeanAndSd) {
  NeedleTissueOptions o = base_options();
  o.seed = 42;
  NeedleTissueSim sim(o);
  const int n = 4000;
  double sum = 0, ss = 0;
  for (int i = 1; i <= n; ++i) {
    sim.reset_trial(static_cast<std::uint32_t>(i));
    const double r = sim.trial_radius();
    sum += r;
    ss += r * r;
    EXPECT_NEAR(sim.kappa_at_tip(), 1.0 / r, 1e-12);
  }
  const double mean = sum / n, sd = std::sqrt(ss / n - mean * mean);
  EXPECT_NEAR(mean, 0.121, 4.0 * 0.0035 / std::sqrt(n));
  EXPECT_NEAR(sd, 0.0035, 0.0035 * 0.06);
}

TEST(NeedleTissue, TruthStatisticsMatchTheInsertedDraws) {
  NeedleTissueOptions o = base_options();
  o.seed = 3;
  NeedleTissueSim sim(o);
  std::vector<double> drawn;
  for (std::uint32_t trial = 1; trial <= 10; ++trial) {
    sim.command(0.0, 0.0, trial);
    drawn.push_back(sim.trial_radius());
    drive(sim, 0.01, 0.0, [](const NeedleTissueSim& s) { return s.inserted_length() >= 0.01; });
  }
  double mean = 0;
  for (double r : drawn) mean += r / drawn.size();
  double ss = 0;
  for (double r : drawn) ss += (r - mean) * (r - mean);
  const RadiusStats st = sim.radius_stats();
  EXPECT_EQ(st.count, 10u);
  EXPECT_NEAR(st.mean, mean, 1e-9);
  EXPECT_NEAR(st.sd, std::sqrt(ss / 9.0), 1e-9);
}

TEST(NeedleTissue, DepthVaryingProfileBendsPerLayer) {
  NeedleTissueOptions o = exact_options();
  o.radius_mean = 0.2;
  o.curvature_profile = {0.0, 0.3, 0.05, 0.15};  // weaker near the surface, stronger deeper
  NeedleTissueSim sim(o);
  EXPECT_NEAR(sim.kappa_at_tip(), 1.0 / 0.3, 1e-12);
  drive(sim, 0.005, 0.0, [](const NeedleTissueSim& s) { return s.inserted_length() >= 0.10; });
  EXPECT_NEAR(sim.kappa_at_tip(), 1.0 / 0.15, 1e-12);
  // Closed form: arc r1 until depth 0.05, then arc r2 with continuous heading.
  const double r1 = 0.3, r2 = 0.15, s = sim.inserted_length();
  const double phi1 = std::asin(0.05 / r1), s1 = r1 * phi1;
  const double y1 = -r1 * (1 - std::cos(phi1)), z1 = 0.05;
  const double phi = phi1 + (s - s1) / r2;
  const double y = y1 - r2 * (std::cos(phi1) - std::cos(phi));
  const double z = z1 + r2 * (std::sin(phi) - std::sin(phi1));
  EXPECT_NEAR(sim.tip_position().y(), y, 1e-7);
  EXPECT_NEAR(sim.tip_position().z(), z, 1e-7);
  // Effective radius = 1 / mean curvature along the path.
  const double eff = s / (s1 / r1 + (s - s1) / r2);
  EXPECT_NEAR(sim.radius_stats().mean, eff, 1e-5);
}

TEST(NeedleTissue, ProfileRadiiScaleWithTheTrialDraw) {
  NeedleTissueOptions o = base_options();
  o.radius_mean = 0.2;
  o.radius_sd = 0.02;
  o.curvature_profile = {0.0, 0.3, 0.05, 0.15};
  NeedleTissueSim sim(o);
  const double scale = sim.trial_radius() / 0.2;
  EXPECT_NEAR(sim.profile().kappas()[0], 1.0 / (0.3 * scale), 1e-12);
  EXPECT_NEAR(sim.profile().kappas()[1], 1.0 / (0.15 * scale), 1e-12);
  ASSERT_EQ(sim.profile().breaks().size(), 1u);
  EXPECT_EQ(sim.profile().breaks()[0], 0.05);
}

TEST(NeedleTissue, InvalidOptionsAreRejected) {
  NeedleTissueOptions o = base_options();
  o.curvature_profile = {0.0, 0.1, 0.0, 0.2};  // depths not increasing
  EXPECT_THROW(NeedleTissueSim{o}, std::invalid_argument);
  o.curvature_profile = {0.0};
  EXPECT_THROW(NeedleTissueSim{o}, std::invalid_argument);
  o = base_options();
  o.radius_mean = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(NeedleTissueSim{o}, std::invalid_argument);
  o = base_options();
  o.unit.max_insertion_speed = -1;
  EXPECT_THROW(NeedleTissueSim{o}, std::invalid_argument);
}

TEST(NeedleTissue, LeavingTheMediumStopsTheUnitUntilTheNextTrial) {
  NeedleTissueOptions o = exact_options();
  o.radius_mean = 0.121;
  NeedleTissueSim sim(o);
  // Radius 12.1 cm bends in -y: the tip reaches y = -5 cm (the side wall) first.
  drive(sim, 0.01, 0.0, [](const NeedleTissueSim& s) { return s.time() > 40.0; });
  EXPECT_TRUE(sim.out_of_medium());
  EXPECT_EQ(sim.counters().medium_exits, 1u);
  EXPECT_EQ(sim.insertion_speed(), 0.0);
  EXPECT_NEAR(sim.tip_position().y(), -0.05, 1e-4);
  const double s = sim.inserted_length();
  drive(sim, 0.01, 0.0, [](const NeedleTissueSim& x) { return x.time() > 41.0; });
  EXPECT_EQ(sim.inserted_length(), s);
  sim.command(0.01, 0.0, 5);
  EXPECT_FALSE(sim.out_of_medium());
  drive(sim, 0.01, 0.0, [](const NeedleTissueSim& x) { return x.time() > 42.0; });
  EXPECT_GT(sim.inserted_length(), 0.0);
}

TEST(NeedleTissue, TravelLimitStopsTheCarriage) {
  NeedleTissueOptions o = exact_options();
  o.radius_mean = 5.0;  // nearly straight: stays inside the 20 cm block
  o.unit.travel = 0.05;
  NeedleTissueSim sim(o);
  drive(sim, 0.01, 0.0, [](const NeedleTissueSim& s) { return s.time() > 10.0; });
  EXPECT_TRUE(sim.at_travel_limit());
  EXPECT_NEAR(sim.inserted_length(), 0.05, 1e-12);
  EXPECT_EQ(sim.insertion_speed(), 0.0);
  EXPECT_FALSE(sim.out_of_medium());
  EXPECT_TRUE(sim.read_encoders().at_travel_limit);
}

TEST(NeedleTissue, CoilSitsBehindTheTipOnTheShaft) {
  NeedleTissueSim sim(exact_options());
  const double r = 0.121, off = 0.005;
  drive(sim, 0.005, 0.0, [](const NeedleTissueSim& s) { return s.inserted_length() >= 0.002; });
  CoilPose c = sim.coil_pose();
  EXPECT_NEAR(c.position.z(), sim.inserted_length() - off, 1e-12);  // still on the straight shaft
  EXPECT_NEAR((c.orientation * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitZ()).norm(), 0.0, 1e-12);
  drive(sim, 0.005, 0.0, [](const NeedleTissueSim& s) { return s.inserted_length() >= 0.08; });
  c = sim.coil_pose();
  const double sc = sim.inserted_length() - off;
  EXPECT_NEAR(c.position.y(), -r * (1 - std::cos(sc / r)), 1e-8);
  EXPECT_NEAR(c.position.z(), r * std::sin(sc / r), 1e-8);
  const Eigen::Vector3d axis = c.orientation * Eigen::Vector3d::UnitZ();
  EXPECT_NEAR(axis.y(), -std::sin(sc / r), 1e-6);
  EXPECT_NEAR(axis.z(), std::cos(sc / r), 1e-6);
  // A rigid tip offset along the coil axis misses the true tip by about kappa l^2 / 2.
  const double miss = (c.position + off * axis - sim.tip_position()).norm();
  EXPECT_NEAR(miss, off * off / (2 * r), 2e-6);
}

TEST(NeedleTissue, EncodersAreQuantised) {
  NeedleTissueSim sim(exact_options());
  const auto& lim = sim.options().unit;
  drive(sim, 0.00123, 0.7, [](const NeedleTissueSim& s) { return s.time() >= 1.0; });
  sim.read_encoders();
  drive(sim, 0.00123, 0.7, [](const NeedleTissueSim& s) { return s.time() >= 1.5; });
  const UnitReadback rb = sim.read_encoders();
  const double counts = rb.insertion_depth / lim.depth_resolution;
  EXPECT_NEAR(counts, std::round(counts), 1e-6);
  EXPECT_NEAR(rb.insertion_depth, sim.inserted_length(), lim.depth_resolution / 2 + 1e-15);
  EXPECT_NEAR(rb.rotation_angle, sim.shaft_angle(), lim.angle_resolution / 2 + 1e-15);
  EXPECT_NEAR(rb.insertion_speed, 0.00123, 2 * lim.depth_resolution / 0.5);
  EXPECT_NEAR(rb.rotation_speed, 0.7, 2 * lim.angle_resolution / 0.5);
}

TEST(NeedleTissue, EntryInTrackerConvention) {
  const Eigen::Isometry3d T = pose_from_xyz_rpy({0, 0, -150, 180, 0, 0});
  EXPECT_NEAR((T * Eigen::Vector3d::Zero() - Eigen::Vector3d(0, 0, -0.15)).norm(), 0, 1e-15);
  EXPECT_NEAR((T * Eigen::Vector3d(0, 0, 0.2) - Eigen::Vector3d(0, 0, -0.35)).norm(), 0, 1e-12);
  const Eigen::Isometry3d Y = pose_from_xyz_rpy({10, 0, 0, 0, 0, 90});
  EXPECT_NEAR((Y.linear() * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 0, 1e-12);
  // Z-Y-X order: yaw applied last.
  const Eigen::Isometry3d P = pose_from_xyz_rpy({0, 0, 0, 90, 0, 90});
  EXPECT_NEAR((P.linear() * Eigen::Vector3d::UnitY() - Eigen::Vector3d::UnitZ()).norm(), 0, 1e-12);
  EXPECT_THROW(pose_from_xyz_rpy({1, 2, 3}), std::invalid_argument);
}

// ---- bench effects (TissueEffects), one at a time on top of the base mechanics ----------

NeedleTissueOptions one_effect(void (*set)(TissueEffects&)) {
  NeedleTissueOptions o = exact_options();
  set(o.effects);
  return o;
}

TEST(TissueEffects, DefaultsAreOnAndValid) {
  const TissueEffects e;
  EXPECT_TRUE(e.IsValid());
  EXPECT_GT(e.torsion_windup_per_m, 0.0);
  EXPECT_NE(e.curvature_depth_gradient, 0.0);
  EXPECT_NE(e.curvature_speed_exponent, 0.0);
  EXPECT_GT(e.drift_slope_sd, 0.0);
  EXPECT_GT(e.slip, 0.0);
  std::string why;
  TissueEffects bad;
  bad.slip = 0.7;
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_NE(why.find("slip"), std::string::npos);
  NeedleTissueOptions o;
  o.effects.torsion_windup_per_m = -1.0;
  EXPECT_THROW(NeedleTissueSim{o}, std::invalid_argument);
}

TEST(TissueEffects, TipRollLagsTheBaseByADepthDependentWindUp) {
  NeedleTissueSim sim(one_effect([](TissueEffects& e) { e.torsion_windup_per_m = 2.0; }));
  // At the entry the band is 0: the tip turns with the base.
  drive(sim, 0.0, 1.0, [](const NeedleTissueSim& s) { return s.time() > 1.0; });
  EXPECT_NEAR(sim.tip_shaft_angle(), sim.shaft_angle(), 1e-12);
  stop_unit(sim);
  drive(sim, 0.005, 0.0, [](const NeedleTissueSim& s) { return s.inserted_length() >= 0.10; });
  stop_unit(sim);
  const double band = sim.torsion_band();
  EXPECT_NEAR(band, 2.0 * sim.inserted_length(), 1e-12);
  // Turning on: the tip lags by exactly the band.
  const double base0 = sim.shaft_angle(), tip0 = sim.tip_shaft_angle();
  drive(sim, 0.0, 1.0, [&](const NeedleTissueSim& s) { return s.shaft_angle() > base0 + 1.0; });
  stop_unit(sim);
  EXPECT_NEAR(sim.shaft_angle() - sim.tip_shaft_angle(), band, 1e-9);
  EXPECT_LT(sim.tip_shaft_angle() - tip0, sim.shaft_angle() - base0);
  // Reversal: the tip stands still until the base has crossed the whole band (2 w).
  const double tip1 = sim.tip_shaft_angle(), base1 = sim.shaft_angle(), gamma1 = sim.tip_state()(5);
  drive(sim, 0.0, -1.0, [&](const NeedleTissueSim& s) { return s.shaft_angle() < base1 - 1.5 * band; });
  EXPECT_NEAR(sim.tip_shaft_angle(), tip1, 1e-12);
  drive(sim, 0.0, -1.0, [&](const NeedleTissueSim& s) { return s.shaft_angle() < base1 - 2.0 * band - 0.3; });
  EXPECT_LT(sim.tip_shaft_angle(), tip1 - 0.1);
  // The bevel (the tip's roll) turns with the tip angle, not with the base.
  EXPECT_NEAR(needle::wrap_angle(sim.tip_state()(5) - gamma1 - (sim.tip_shaft_angle() - tip1)), 0.0, 1e-9);
}

TEST(TissueEffects, CurvatureFallsWithDepthAndWithSpeed) {
  NeedleTissueSim depth(one_effect([](TissueEffects& e) { e.curvature_depth_gradient = -0.2; }));
  drive(depth, 0.005, 0.0, [](const NeedleTissueSim& s) { return s.inserted_length() >= 0.15; });
  EXPECT_NEAR(depth.kappa_at_tip(), (1.0 - 0.2 * depth.inserted_length()) / 0.121, 1e-9);
  // The truth radius is the arc-length mean: 1 / (kappa0 (1 + g l / 2)).
  EXPECT_NEAR(depth.radius_stats().mean, 0.121 / (1.0 - 0.1 * depth.inserted_length()), 2e-6);

  auto at_speed = [](double v) {
    NeedleTissueSim sim(one_effect([](TissueEffects& e) { e.curvature_speed_exponent = 0.03; }));
    drive(sim, v, 0.0, [](const NeedleTissueSim& s) { return s.inserted_length() >= 0.05; });
    return sim.kappa_at_tip();
  };
  EXPECT_NEAR(at_speed(0.001), 1.0 / 0.121, 1e-9);               // reference speed: factor 1
  EXPECT_NEAR(at_speed(0.004) * 0.121, std::pow(4.0, -0.03), 1e-6);  // 4x faster: 4 % straighter
}

TEST(TissueEffects, EntryTransientBuildsTheCurvatureUp) {
  NeedleTissueSim sim(one_effect([](TissueEffects& e) { e.curvature_engage_length = 0.002; }));
  sim.command(0.001, 0.0, 0);
  sim.step(kDt);
  EXPECT_LT(sim.kappa_at_tip(), 0.1 / 0.121);
  drive(sim, 0.001, 0.0, [](const NeedleTissueSim& s) { return s.inserted_length() >= 0.002; });
  EXPECT_NEAR(sim.kappa_at_tip() * 0.121, 1.0 - std::exp(-sim.inserted_length() / 0.002), 1e-6);
  drive(sim, 0.005, 0.0, [](const NeedleTissueSim& s) { return s.inserted_length() >= 0.03; });
  EXPECT_NEAR(sim.kappa_at_tip() * 0.121, 1.0, 1e-6);
  // Left out of the truth radius (it is the steering curvature, as the calibration's).
  EXPECT_NEAR(sim.radius_stats().mean, 0.121, 1e-6);
}

TEST(TissueEffects, LateralDriftIsSmallSmoothAndSeeded) {
  auto run = [](std::uint64_t seed) {
    NeedleTissueOptions o = one_effect([](TissueEffects& e) {
      e.drift_slope_sd = 0.004;
      e.drift_correlation_length = 0.03;
    });
    o.seed = seed;
    NeedleTissueSim sim(o);
    NeedleTissueSim ref(exact_options());
    double max_step = 0;
    Eigen::Vector2d prev = Eigen::Vector2d::Zero();
    // 100 mm: a 121 mm radius reaches the side wall (y = -50 mm) at 114 mm.
    for (int k = 0; k < 100000 && sim.inserted_length() < 0.10; ++k) {
      sim.command(0.005, 0.0, 0);
      ref.command(0.005, 0.0, 0);
      sim.step(kDt);
      ref.step(kDt);
      max_step = std::max(max_step, (sim.lateral_drift() - prev).norm());
      prev = sim.lateral_drift();
    }
    // The path is the kinematic one shifted by the drift.
    EXPECT_NEAR((sim.tip_position().head<2>() - ref.tip_position().head<2>() - sim.lateral_drift()).norm(), 0, 1e-12);
    EXPECT_LT(max_step, 0.03 * 0.005 * kDt);  // smooth: |slope| < 30 mrad (7.5 SD) at every step
    return sim.lateral_drift();
  };
  double ss = 0;
  int n = 0;
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    const Eigen::Vector2d d = run(seed);
    ss += d.squaredNorm();
    n += 2;
  }
  const double rms = std::sqrt(ss / n);
  // OU slope integrated over 100 mm (L = 30 mm): SD = sd * sqrt(2 L (l - L (1 - e^(-l/L)))).
  const double l = 0.10, L = 0.03;
  const double expect = 0.004 * std::sqrt(2 * L * (l - L * (1 - std::exp(-l / L))));
  EXPECT_GT(rms, 0.6 * expect);
  EXPECT_LT(rms, 1.5 * expect);
  EXPECT_LT(rms, 1e-3);  // "small": well under a millimetre
  EXPECT_EQ(run(7), run(7));
}

TEST(TissueEffects, TipSlipsBehindTheCarriage) {
  NeedleTissueSim sim(one_effect([](TissueEffects& e) { e.slip = 0.02; }));
  drive(sim, 0.005, 0.0, [](const NeedleTissueSim& s) { return s.carriage_depth() >= 0.10; });
  EXPECT_NEAR(sim.inserted_length(), 0.98 * sim.carriage_depth(), 1e-12);
  const UnitReadback rb = sim.read_encoders();
  EXPECT_NEAR(rb.insertion_depth, sim.carriage_depth(), 1e-6);  // the encoder sees the carriage
  const double r = 0.121, s = sim.inserted_length();
  EXPECT_NEAR(sim.tip_position().z(), r * std::sin(s / r), 1e-9);
}

}  // namespace
}  // namespace pliant::hwsim
