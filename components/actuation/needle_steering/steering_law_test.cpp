#include "actuation/needle_steering/steering_law.hpp"

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <complex>
#include <utility>
#include <cstdlib>
#include <limits>
#include <new>
#include <random>
#include <stdexcept>
#include <string>

// Counts heap allocations so the test can pin "no allocation in step()".
namespace {
std::atomic<long> g_allocations{0};
}
void* operator new(std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace pliant::needle {
namespace {

constexpr double kKappa = 1.0 / 0.121;
constexpr double kPi = 3.14159265358979323846;

State random_state(std::mt19937_64& g) {
  std::uniform_real_distribution<double> pos(-0.05, 0.05), ang(-kPi, kPi), b(-1.0, 1.0);
  State q;
  q << pos(g), pos(g), pos(g) + 0.05, ang(g), b(g), ang(g);
  return q;
}

// Signs of eqs. 6.21-6.24 as reconstructed in the digest, checked on the exact model:
// h' = e.Re3, h'' = 1 - kappa e.Re2, h''' = rho u + psi with rho = kappa e.Re1 and
// psi = -kappa^2 h'.
TEST(OutputDerivatives, MatchFiniteDifferencesAlongTheModel) {
  std::mt19937_64 g(11);
  const double h = 1e-6;  // truncation ~ h^2 kappa u^2 |e| stays < 1e-8 for |u| <= 200
  for (int k = 0; k < 50; ++k) {
    const State q = random_state(g);
    const Eigen::Vector3d target(0.02, -0.01, 0.15);
    const double u = std::uniform_real_distribution<double>(-200.0, 200.0)(g);
    const auto at = [&](double l) {
      return output_derivatives(propagate(q, kKappa, l, u * l), target, kKappa);
    };
    const OutputDerivatives d = at(0.0), p = at(h), m = at(-h);
    EXPECT_NEAR(d.h1, (p.h - m.h) / (2 * h), 1e-8);
    EXPECT_NEAR(d.h2, (p.h1 - m.h1) / (2 * h), 1e-7);
    EXPECT_NEAR(d.rho * u + d.psi, (p.h2 - m.h2) / (2 * h), 1e-5 * (1.0 + std::abs(u)));
    EXPECT_NEAR(d.psi, -kKappa * kKappa * d.h1, 1e-12);
  }
}

TEST(SteeringOptions, DefaultsAreValid) {
  std::string why;
  EXPECT_TRUE(SteeringOptions().IsValid(&why)) << why;
  SteeringOptions robust;
  robust.robust = true;
  EXPECT_TRUE(robust.IsValid(&why)) << why;
}

// Each invalid value must be rejected with a message naming the field.
TEST(SteeringOptions, IsValidNamesTheField) {
  struct Case {
    const char* field;
    void (*mutate)(SteeringOptions&);
  };
  const Case cases[] = {
      {"k1", [](SteeringOptions& o) { o.k1 = -1.0; }},
      {"k3", [](SteeringOptions& o) { o.k3 = std::numeric_limits<double>::quiet_NaN(); }},
      // The paper's k1 = k2 = k3 = 0.1: s^3 + 0.1 s^2 + 0.1 s + 0.1 is not Hurwitz.
      {"Hurwitz", [](SteeringOptions& o) { o.k1 = o.k2 = o.k3 = 0.1; }},
      {"insertion_speed", [](SteeringOptions& o) { o.insertion_speed = 0.0; }},
      {"insertion_speed", [](SteeringOptions& o) { o.insertion_speed = 2.0 * o.max_insertion_speed; }},
      {"max_insertion_speed", [](SteeringOptions& o) { o.max_insertion_speed = -1.0; }},
      {"max_rotation_speed", [](SteeringOptions& o) { o.max_rotation_speed = 0.0; }},
      {"rho_min", [](SteeringOptions& o) { o.rho_min = 0.0; }},
      {"kappa_uncertainty", [](SteeringOptions& o) { o.kappa_uncertainty = 1.0; }},
      {"robust_lambda", [](SteeringOptions& o) { o.robust_lambda = 0.0; }},
      {"stop_lead", [](SteeringOptions& o) { o.stop_lead = -1e-3; }},
      {"stop_hysteresis", [](SteeringOptions& o) { o.stop_hysteresis = -1.0; }},
      {"stop_window", [](SteeringOptions& o) { o.stop_window = 0; }},
      {"depth_margin", [](SteeringOptions& o) { o.depth_margin = -1.0; }},
      {"max_arc_length", [](SteeringOptions& o) { o.max_arc_length = 0.0; }},
      {"lyapunov_q_diag", [](SteeringOptions& o) {
         o.robust = true;
         o.lyapunov_q_matched = false;
         o.lyapunov_q_diag = Eigen::Vector3d(1.0, 0.0, 1.0);
       }},
      // Hurwitz, but an all-real pole set: k2^2 >= 3 k1 k3.
      {"k2^2 < 2*k1*k3", [](SteeringOptions& o) { o.set_poles(10.0, 10.0, 1.0); }},
      // Hurwitz and no repulsion, but k3^2 < k2: not strictly positive real, so no
      // matched Q exists.
      {"lyapunov_q_matched", [](SteeringOptions& o) {
         o.robust = true;
         o.k1 = 1.0;
         o.k2 = 1.2;
         o.k3 = 1.0;
       }},
  };
  for (const Case& c : cases) {
    SteeringOptions o;
    c.mutate(o);
    std::string why;
    EXPECT_FALSE(o.IsValid(&why)) << c.field;
    EXPECT_NE(why.find(c.field), std::string::npos) << "message '" << why << "' lacks " << c.field;
    EXPECT_THROW(SteeringLaw{o}, std::invalid_argument) << c.field;
  }
  SteeringOptions o;
  o.stop_window = 0;
  EXPECT_FALSE(o.IsValid(nullptr));  // a null message pointer is allowed
}

TEST(SteeringOptions, SetPolesPlacesTheRoots) {
  SteeringOptions o;
  o.set_poles(80.0, 40.0, 0.5);
  EXPECT_DOUBLE_EQ(o.k1, 128000.0);
  EXPECT_DOUBLE_EQ(o.k2, 4800.0);
  EXPECT_DOUBLE_EQ(o.k3, 120.0);
  EXPECT_EQ(o.k1, SteeringOptions().k1);  // the documented default
  // Characteristic polynomial vanishes at the poles.
  const std::complex<double> pole(-20.0, 40.0 * std::sqrt(0.75));
  const std::complex<double> val = pole * pole * pole + o.k3 * pole * pole + o.k2 * pole + o.k1;
  EXPECT_LT(std::abs(val), 1e-6 * o.k1);
}

TEST(Lyapunov, SolvesTheEquationAndMatchedQGivesPBEqualK) {
  const SteeringOptions o;
  Eigen::Matrix3d Ac;
  Ac << 0, 1, 0, 0, 0, 1, -o.k1, -o.k2, -o.k3;
  for (bool matched : {false, true}) {
    Eigen::Matrix3d Q = Eigen::Matrix3d::Identity();
    if (matched) {
      ASSERT_TRUE(matched_lyapunov_q(o.k1, o.k2, o.k3, &Q));
    }
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(Q).eigenvalues().minCoeff(), 0.0);
    const Eigen::Matrix3d P = solve_chain_lyapunov(o.k1, o.k2, o.k3, Q);
    EXPECT_LT((Ac.transpose() * P + P * Ac + Q).norm(), 1e-9 * Q.norm());
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(P).eigenvalues().minCoeff(), 0.0);
    if (matched) {
      EXPECT_LT((P.col(2) - Eigen::Vector3d(o.k1, o.k2, o.k3)).norm(), 1e-6 * o.k1);
    } else {
      // With Q = I, B'P e is negative along a straight approach (h = s^2/2, h' = -s,
      // h'' = 1) at s = 5 cm while K e is positive: the reason Q is matched by default.
      const Eigen::Vector3d e(0.5 * 0.05 * 0.05, -0.05, 1.0);
      EXPECT_LT(P.row(2).dot(e), 0.0);
      EXPECT_GT(Eigen::RowVector3d(o.k1, o.k2, o.k3).dot(e), 0.0);
    }
  }
  SteeringLaw law{SteeringOptions{}};
  EXPECT_GT(law.lyapunov_P().determinant(), 0.0);
}

TEST(SteeringLaw, IdleUntilReset) {
  SteeringLaw law{SteeringOptions{}};
  EXPECT_EQ(law.status(), SteeringStatus::kIdle);
  const Command c = law.step(State::Zero(), kKappa);
  EXPECT_EQ(c.reason, SteeringReason::kNoTarget);
  EXPECT_EQ(c.u1, 0.0);
  EXPECT_EQ(c.u2, 0.0);
  EXPECT_FALSE(c.stop);
}

TEST(SteeringLaw, InvalidInputHoldsAndResumes) {
  SteeringLaw law{SteeringOptions{}};
  law.reset(Eigen::Vector3d(0.01, 0.02, 0.15));
  State bad = State::Zero();
  bad[1] = std::numeric_limits<double>::quiet_NaN();
  for (const auto& [q, kappa] : {std::pair<State, double>{bad, kKappa},
                                 std::pair<State, double>{State::Zero(), 0.0},
                                 std::pair<State, double>{State::Zero(), -kKappa}}) {
    const Command c = law.step(q, kappa);
    EXPECT_EQ(c.reason, SteeringReason::kInvalidInput);
    EXPECT_EQ(c.u1, 0.0);
    EXPECT_EQ(c.u2, 0.0);
    EXPECT_FALSE(c.stop);
    EXPECT_EQ(law.status(), SteeringStatus::kHolding);
  }
  State gimbal = State::Zero();
  gimbal[4] = 0.5 * kPi;
  EXPECT_EQ(law.step(gimbal, kKappa).reason, SteeringReason::kInvalidInput);
  const Command ok = law.step(State::Zero(), kKappa);
  EXPECT_EQ(law.status(), SteeringStatus::kInserting);
  EXPECT_GT(ok.u1, 0.0);
}

TEST(SteeringLaw, CommandsRespectTheLimits) {
  SteeringOptions o;
  o.max_rotation_speed = 0.7;
  o.insertion_speed = 2e-3;
  std::mt19937_64 g(12);
  for (bool robust : {false, true}) {
    o.robust = robust;
    SteeringLaw law(o);
    int saturated = 0;
    for (int k = 0; k < 2000; ++k) {
      law.reset(Eigen::Vector3d(0.03, -0.02, 0.18));
      const Command c = law.step(random_state(g), kKappa);
      if (c.stop) continue;
      EXPECT_LE(std::abs(c.u2), o.max_rotation_speed);
      EXPECT_LE(c.u1, o.max_insertion_speed);
      EXPECT_EQ(c.u1, o.insertion_speed);
      saturated += c.saturated;
      if (c.saturated) {
        EXPECT_EQ(std::abs(c.u2), o.max_rotation_speed);
      }
    }
    EXPECT_GT(saturated, 100);  // the limits were exercised, not just respected by luck
  }
}

TEST(SteeringLaw, RhoGuardKeepsTheCommandFinite) {
  SteeringOptions o;
  o.max_rotation_speed = 1e9;  // let the guard, not the saturation, bound u
  SteeringLaw law(o);
  // Target straight ahead: e.Re1 = 0, rho = 0.
  law.reset(Eigen::Vector3d(0.0, 0.0, 0.15));
  const Command c = law.step(State::Zero(), kKappa);
  EXPECT_EQ(c.rho, 0.0);
  EXPECT_TRUE(std::isfinite(c.u2));
  EXPECT_NEAR(std::abs(c.u2 / c.u1), std::abs((c.v + kKappa * kKappa * -0.15) / o.rho_min), 1e-6);
}

// Straight line past a target at 1 cm lateral offset: the closest approach is at z = 0.1.
TEST(StopRule, StopsAtTheClosestApproach) {
  SteeringLaw law{SteeringOptions{}};
  const Eigen::Vector3d target(0.0, 0.01, 200 * 0.5e-3);  // on a sample: h' = 0 exactly
  law.reset(target);
  State q = State::Zero();
  double z_stop = -1.0;
  for (int k = 0; k <= 300; ++k) {
    q[2] = k * 0.5e-3;
    const Command c = law.step(q, kKappa);
    if (c.stop) {
      EXPECT_EQ(c.reason, SteeringReason::kClosestApproach);
      EXPECT_EQ(c.u1, 0.0);
      EXPECT_EQ(c.u2, 0.0);
      z_stop = q[2];
      break;
    }
  }
  EXPECT_EQ(z_stop, target.z());  // first sample with h' >= 0
  EXPECT_EQ(law.status(), SteeringStatus::kStopped);
  // Latched until reset.
  q[2] = 0.0;
  EXPECT_TRUE(law.step(q, kKappa).stop);
  law.reset(target);
  EXPECT_FALSE(law.step(q, kKappa).stop);
}

TEST(StopRule, StopLeadStopsAtTheNearestSample) {
  SteeringOptions o;
  o.stop_lead = 0.25e-3;
  SteeringLaw law(o);
  law.reset(Eigen::Vector3d(0.0, 0.01, 0.1002));  // closest approach between samples
  State q = State::Zero();
  for (int k = 0; k <= 300; ++k) {
    q[2] = k * 0.5e-3;
    if (law.step(q, kKappa).stop) break;
  }
  EXPECT_DOUBLE_EQ(q[2], 0.1000);  // 0.2 mm before, not 0.3 mm after
}

// With a noisy depth estimate (sigma = 0.5 mm per sample, 0.5 mm steps), a window of 1
// often stops before the target because a single sample shows h' >= 0; a window of 3
// rarely does and still stops within a few samples after the target.
TEST(StopRule, WindowRejectsNoise) {
  SteeringOptions o;
  o.stop_hysteresis = 2e-3;
  const double step = 0.5e-3;
  const Eigen::Vector3d target(0.0, 0.002, 200 * step);
  std::mt19937_64 g(13);
  std::normal_distribution<double> noise(0.0, 0.5e-3);
  int early[2] = {0, 0};
  const int windows[2] = {1, 3};
  for (int w = 0; w < 2; ++w) {
    o.stop_window = windows[w];
    for (int trial = 0; trial < 200; ++trial) {
      SteeringLaw law(o);
      law.reset(target);
      int k_stop = -1;
      for (int k = 0; k <= 400; ++k) {
        State q = State::Zero();
        q[2] = k * step + noise(g);
        if (law.step(q, kKappa).stop) {
          k_stop = k;
          break;
        }
      }
      ASSERT_GE(k_stop, 0) << "never stopped";
      EXPECT_LE(k_stop, 200 + 6) << "window " << windows[w];
      if (k_stop < 200) ++early[w];
    }
  }
  EXPECT_GT(early[0], 20);            // ~18 % expected
  EXPECT_LT(early[1] * 5, early[0]);  // the window removes most of them
}

TEST(StopRule, ErrorRisingTriggersWithHysteresis) {
  SteeringOptions o;
  o.stop_hysteresis = 1e-3;
  SteeringLaw law(o);
  const Eigen::Vector3d target(0.0, 0.0, 0.10);
  law.reset(target);
  // Heading straight at the target (h' < 0 throughout) but the "estimate" jumps away:
  // only the error-rising rule can stop this (armed past stop_arming_depth).
  State q = State::Zero();
  EXPECT_FALSE(law.step(q, kKappa).stop);  // the entry
  q[2] = 0.05;
  EXPECT_FALSE(law.step(q, kKappa).stop);
  q[0] = 0.0009;  // |e| grows by < hysteresis: keep going
  EXPECT_FALSE(law.step(q, kKappa).stop);
  q[0] = 0.0330;  // |e| = 0.0600 > 0.0500 + 1 mm
  const Command c = law.step(q, kKappa);
  EXPECT_TRUE(c.stop);
  EXPECT_EQ(c.reason, SteeringReason::kErrorRising);
}

// The entry transient: estimates that jump by mm within the first stop_arming_depth do not
// stop the insertion (they did with the rule armed from the entry), the rule arms after it.
TEST(StopRule, ArmedOnlyPastTheArmingDepth) {
  const Eigen::Vector3d target(0.0, 0.0, 0.10);
  for (double arming : {0.0, 5e-3}) {
    SCOPED_TRACE(arming);
    SteeringOptions o;
    o.stop_hysteresis = 2e-3;
    o.stop_window = 3;
    o.stop_arming_depth = arming;
    SteeringLaw law(o);
    law.reset(target);
    bool stopped_early = false;
    // The first estimate 4 mm too deep, then the true 0.5 mm steps: |e| is above its first
    // value by more than the hysteresis for the next three steps.
    for (int k = 0; k < 8; ++k) {
      State q = State::Zero();
      q[2] = k == 0 ? 0.004 : 0.5e-3 * k;
      stopped_early = stopped_early || law.step(q, kKappa).stop;
    }
    EXPECT_EQ(stopped_early, arming == 0.0);
  }
  SteeringOptions o;
  o.stop_hysteresis = 2e-3;
  SteeringLaw law(o);
  law.reset(target);
  State q = State::Zero();
  EXPECT_FALSE(law.step(q, kKappa).stop);
  q[2] = 0.006;
  EXPECT_FALSE(law.step(q, kKappa).stop);  // armed, the minimum is 94 mm
  q[0] = 0.035;                             // |e| = 100 mm > 94 + 2
  const Command c = law.step(q, kKappa);
  EXPECT_TRUE(c.stop);
  EXPECT_EQ(c.reason, SteeringReason::kErrorRising);
  o.stop_arming_depth = -1.0;
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("stop_arming_depth"), std::string::npos);
}

TEST(StopRule, DepthPassedAndArcLengthLimit) {
  SteeringOptions o;
  o.depth_margin = 2e-3;
  o.max_arc_length = 0.12;
  {
    SteeringLaw law(o);
    // Target 5 cm to the side at 8 cm depth; the tip's estimate jumps beyond 8.2 cm depth
    // while still approaching (h' < 0), so only the depth rule applies.
    law.reset(Eigen::Vector3d(0.05, 0.0, 0.08));
    State q = State::Zero();
    EXPECT_FALSE(law.step(q, kKappa).stop);
    q[0] = 0.040;
    q[4] = 1.0;  // heading mostly +x, towards the target
    q[2] = 0.0819;
    EXPECT_FALSE(law.step(q, kKappa).stop);
    q[2] = 0.0821;
    const Command c = law.step(q, kKappa);
    EXPECT_TRUE(c.stop);
    EXPECT_EQ(c.reason, SteeringReason::kDepthPassed);
  }
  {
    SteeringLaw law(o);
    law.reset(Eigen::Vector3d(0.0, 0.0, 0.2));
    EXPECT_FALSE(law.step(State::Zero(), kKappa, 0.11).stop);
    const Command c = law.step(State::Zero(), kKappa, 0.121);
    EXPECT_TRUE(c.stop);
    EXPECT_EQ(c.reason, SteeringReason::kArcLengthLimit);
  }
}

TEST(SteeringLaw, StepDoesNotAllocate) {
  for (bool robust : {false, true}) {
    SteeringOptions o;
    o.robust = robust;
    SteeringLaw law(o);
    law.reset(Eigen::Vector3d(0.02, 0.03, 0.15));
    State q = State::Zero();
    const long before = g_allocations.load();
    for (int k = 0; k < 200; ++k) {
      const Command c = law.step(q, kKappa, k * 0.5e-3);
      q = propagate(q, kKappa, 0.5e-3, c.u2 * 0.5);
    }
    EXPECT_EQ(g_allocations.load() - before, 0) << "robust = " << robust;
  }
}

TEST(SteeringLaw, ToStringCoversAllValues) {
  for (int k = 0; k < kNumSteeringReasons; ++k) {
    EXPECT_STRNE(to_string(static_cast<SteeringReason>(k)), "unknown");
  }
  EXPECT_STREQ(to_string(SteeringStatus::kHolding), "holding");
}

}  // namespace
}  // namespace pliant::needle
