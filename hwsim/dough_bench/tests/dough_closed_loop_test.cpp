// Set 1 in one process (hwsim::run_closed_loop): what a user of the dough bundle relies on, on
// the bench's mesh (uniform_rings(3, 24)) at 200 s: the area error falls with the number of
// contacts for both targets (issue 17's goal, seed Fig. 3.9), and task 2 (perturbed plant, 36
// contacts, the seed's law: G^ = 0) leaves the PD above 0.1 mm while PD + Delta v gets below.
// The runs are deterministic: the pins sit near one measurement (printed by each case), with a
// margin for another compiler or libm (docs/dough.md). 12 runs of 200 s, 1.6-2.6 s each (21 s wall at load 3).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include "hwsim/dough_bench/dough_closed_loop.hpp"

namespace dh = pliant::hwsim;

namespace {

std::string why_invalid(const dh::ClosedLoopOptions& o) {
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  try {
    dh::run_closed_loop(o);
    ADD_FAILURE() << "run_closed_loop accepted options IsValid refuses: " << why;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
  }
  return why;
}

// Set 1's case: PD with the default G^ observer, nominal plant, 200 s.
dh::ClosedLoopRun set1(const std::string& target, int n) {
  dh::ClosedLoopOptions o;
  o.target = target;
  o.contacts = n;
  o.duration = 200.0;
  return dh::run_closed_loop(o);
}

// Task 2: the perturbed plant, 36 contacts, 200 s, G^ = 0 (no compensation of the model error
// but Delta v, the seed's law).
dh::ClosedLoopRun task2(const std::string& target, bool robust) {
  dh::ClosedLoopOptions o;
  o.target = target;
  o.contacts = 36;
  o.duration = 200.0;
  o.material = dh::DoughMaterial::Perturbed();
  o.controller.g_observer = 0.0;
  o.controller.robust.enabled = robust;
  return dh::run_closed_loop(o);
}

// |area error| at 200 s for 12 / 18 / 24 / 36 contacts, measured (2026-12-22 00:22 UTC, load 3;
// the whole binary 21.1 s wall). The pins allow 3 %: the runs repeat bit for bit on one binary, and 3 % is about a
// quarter of the smallest step between neighbours (ellipse 12 -> 18: 12 %), so a pinned value
// cannot pass on the wrong side of its neighbour, while a change of compiler, libm or Eigen's
// vectorisation (which moves a 200 s viscous run in its 3rd-4th digit) does not fail it.
void expect_area_falls(const std::string& target, const std::vector<double>& measured_m2) {
  const std::vector<int> ns{12, 18, 24, 36};
  std::vector<double> err;
  for (std::size_t k = 0; k < ns.size(); ++k) {
    const auto r = set1(target, ns[k]);
    err.push_back(std::abs(r.area_signed_m2));
    std::printf("%s, %d contacts, 200 s: area error %+.4e m^2, rms %.4f mm\n", target.c_str(), ns[k], r.area_signed_m2, r.rms_end_mm);
    EXPECT_NEAR(err.back(), measured_m2[k], 0.03 * measured_m2[k]) << target << ", " << ns[k] << " contacts";
  }
  for (std::size_t k = 1; k < err.size(); ++k)
    EXPECT_LT(err[k], err[k - 1]) << target << ": " << ns[k] << " contacts against " << ns[k - 1];
}

// Task 2's pins, measured in the same run (PD 0.1457 / 0.5078 mm at 200 s, PD + Delta v below
// 0.1 mm at 68.56 / 125.94 s, ellipse / diamond). PD: above 0.1 mm at 200 s and never below it, its RMS within 5 % of the
// measurement (a slow viscous creep at 200 s; 5 % is far from the 0.1 mm line either way).
// PD + Delta v: below 0.1 mm, first at the measured time +- 2 s (the RMS falls through 0.1 mm
// at 3.9 um/s (ellipse) and 2.7 um/s (diamond) there, so 2 s is a 5-8 um shift of the RMS
// curve, 5-8 % of its value: more than a compiler's rounding moves it, less than a change of
// the law or the plant does).
void expect_task2(const std::string& target, double pd_rms_mm, double robust_reached_s) {
  const auto pd = task2(target, false);
  const auto rb = task2(target, true);
  // The RMS curve's slope where it crosses 0.1 mm (from the 0.1 s samples 1 s either side).
  double slope = std::nan("");
  const long at = std::lround(rb.reached_s / 0.1) - 1;
  if (at >= 10 && at + 10 < static_cast<long>(rb.rms_mm.size())) slope = (rb.rms_mm[at - 10] - rb.rms_mm[at + 10]) / 2.0 * 1e3;
  std::printf("task 2, %s, 36 contacts, perturbed, G^ = 0: PD rms %.4f mm at 200 s (below 0.1 mm %s), PD + Delta v %.4f mm, "
              "below 0.1 mm at %.2f s, falling %.2f um/s there\n",
              target.c_str(), pd.rms_end_mm, pd.reached_s < 0 ? "never" : "once", rb.rms_end_mm, rb.reached_s, slope);
  EXPECT_GT(pd.rms_end_mm, 0.1);
  EXPECT_LT(pd.reached_s, 0.0) << "PD below 0.1 mm at " << pd.reached_s << " s";
  EXPECT_NEAR(pd.rms_end_mm, pd_rms_mm, 0.05 * pd_rms_mm);
  EXPECT_LT(rb.rms_end_mm, 0.1);
  EXPECT_GT(rb.reached_s, 0.0);
  EXPECT_NEAR(rb.reached_s, robust_reached_s, 2.0);
}

}  // namespace

TEST(DoughClosedLoop, DefaultOptionsAreValid) {
  std::string why;
  EXPECT_TRUE(dh::ClosedLoopOptions{}.IsValid(&why)) << why;
}

TEST(DoughClosedLoop, RefusesBadOptionsNamingTheField) {
  dh::ClosedLoopOptions o;
  o.contacts = 7;  // 72 boundary nodes
  EXPECT_NE(why_invalid(o).find("contacts (7) must divide the boundary node count (72)"), std::string::npos);
  o = {};
  o.contacts = 0;
  EXPECT_NE(why_invalid(o).find("contacts"), std::string::npos);
  for (double d : {0.0, -1.0, std::nan(""), HUGE_VAL}) {
    o = {};
    o.duration = d;
    EXPECT_NE(why_invalid(o).find("duration"), std::string::npos) << d;
  }
  o = {};
  o.planner = "gradient";
  EXPECT_NE(why_invalid(o).find("planner must be optimisation or estimation, got 'gradient'"), std::string::npos);
  o = {};
  o.target = "square";
  EXPECT_NE(why_invalid(o).find("target"), std::string::npos);
  o = {};
  o.target = "file";
  EXPECT_NE(why_invalid(o).find("target_file"), std::string::npos);
  o = {};
  o.control_every = 0;
  EXPECT_NE(why_invalid(o).find("control_every"), std::string::npos);
  o = {};
  o.mass_scatter = -0.1;
  EXPECT_NE(why_invalid(o).find("mass_scatter"), std::string::npos);
  o = {};
  o.elbow = 0;
  EXPECT_NE(why_invalid(o).find("elbow"), std::string::npos);
  o = {};
  o.rings.clear();
  EXPECT_NE(why_invalid(o).find("rings"), std::string::npos);
  o = {};
  o.controller.g_observer = -1.0;
  EXPECT_NE(why_invalid(o).find("controller: g_observer"), std::string::npos);
  o = {};
  o.plan.samples = 2;
  EXPECT_NE(why_invalid(o).find("plan: "), std::string::npos);
}

// The callback sees the state before each step's control (step k at k * 10 ms), once per
// step; two runs of the same options agree bit for bit (what the pins below rely on).
TEST(DoughClosedLoop, CallbackSeesEveryStepAndRunsRepeat) {
  dh::ClosedLoopOptions o;
  o.duration = 1.0;
  o.planner = "estimation";
  long calls = 0;
  bool in_order = true;
  const auto a = dh::run_closed_loop(o, [&](const dh::ClosedLoopState& s) {
    in_order &= s.step == calls && std::abs(s.sim.time() - s.step * dh::kClosedLoopStep) < 1e-9 && s.estimation &&
                s.controllers.size() == 12 && s.plan.size() == 12;
    ++calls;
  });
  EXPECT_EQ(calls, 100);
  EXPECT_TRUE(in_order);
  EXPECT_EQ(a.t.size(), 10u);  // every 0.1 s
  const auto b = dh::run_closed_loop(o);
  EXPECT_EQ(a.rms_end_mm, b.rms_end_mm);
  EXPECT_EQ(a.area_signed_m2, b.area_signed_m2);
  ASSERT_EQ(a.boundary.size(), 72u);
  for (std::size_t k = 0; k < a.boundary.size(); ++k) EXPECT_EQ(a.boundary[k], b.boundary[k]) << k;
}

TEST(DoughClosedLoop, EllipseAreaErrorFallsWithContacts) {
  expect_area_falls("ellipse", {11.02e-5, 9.74e-5, 8.30e-5, 4.64e-5});
}

TEST(DoughClosedLoop, DiamondAreaErrorFallsWithContacts) {
  expect_area_falls("diamond", {17.69e-5, 12.02e-5, 6.75e-5, 3.98e-5});
}

TEST(DoughClosedLoop, Task2EllipseDeltaVGetsBelowWhereThePdDoesNot) {
  expect_task2("ellipse", 0.1457, 68.56);
}

TEST(DoughClosedLoop, Task2DiamondDeltaVGetsBelowWhereThePdDoesNot) {
  expect_task2("diamond", 0.5078, 125.94);
}
