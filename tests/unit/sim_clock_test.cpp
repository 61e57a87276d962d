// The sim clock's building blocks, without DDS: the free-mode reference (clock.hpp), the
// FixedStepIntegrator (clock.hpp) and the lockstep executor pass that runs every activity at
// its own due instant (src/execution.hpp), the activity watch and the long-running declaration. The protocols end to end: integration/clock_test.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "execution.hpp"
#include "pliant/runtime/component.hpp"
#include "pliant/runtime/clock.hpp"
#include "pliant/runtime/logger.hpp"

namespace {

using pliant::runtime::Clock;
using pliant::runtime::ClockKind;
using pliant::runtime::FixedStepIntegrator;

TEST(FreeClock, ExtrapolatesTheReferenceAtItsRate) {
  Clock c(ClockKind::kSim);
  EXPECT_FALSE(c.has_reference());
  EXPECT_EQ(c.wall_ns_until(1'000'000), -1);  // does not run by itself yet
  const std::int64_t w0 = Clock::wall_ns();
  c.set_reference(5'000'000'000, w0, 10.0);
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const std::int64_t elapsed_wall = Clock::wall_ns() - w0;
  const std::int64_t t = c.now_ns();
  // 10 sim ns per wall ns: within the few ms a loaded machine takes between the two reads.
  EXPECT_GE(t, 5'000'000'000 + 10 * 50'000'000);
  EXPECT_LE(t, 5'000'000'000 + 10 * (elapsed_wall + 20'000'000));
  // 1 s of sim time ahead is 0.1 s of wall time at rtf 10.
  EXPECT_NEAR(static_cast<double>(c.wall_ns_until(t + 1'000'000'000)), 1e8, 2e7);
  EXPECT_EQ(c.wall_ns_until(t - 1), 0);
}

TEST(FreeClock, NeverGoesBack) {
  Clock c(ClockKind::kSim);
  c.set_reference(10'000'000'000, Clock::wall_ns(), 1.0);
  const std::int64_t before = c.now_ns();
  // A reference behind what the clock showed (a restarted master) holds the clock ...
  c.set_reference(2'000'000'000, Clock::wall_ns(), 1.0);
  EXPECT_GE(c.now_ns(), before);
  // ... and one ahead moves it on.
  c.set_reference(20'000'000'000, Clock::wall_ns(), 1.0);
  EXPECT_GE(c.now_ns(), 20'000'000'000);
  EXPECT_THROW(c.set_reference(0, 0, 0.0), std::invalid_argument);
}

TEST(FixedStepIntegrator, StepsEveryWholeStepUpToNow) {
  FixedStepIntegrator f(0.005, 1000);
  f.reset(1.0);
  std::vector<double> starts;
  auto r = f.advance(1.0124, [&](double t, double dt) {
    EXPECT_DOUBLE_EQ(dt, 0.005);
    starts.push_back(t);
  });
  ASSERT_EQ(r.steps, 2);  // [1.000, 1.005), [1.005, 1.010); 1.010 + 0.005 > 1.0124
  EXPECT_DOUBLE_EQ(starts[0], 1.0);
  EXPECT_NEAR(starts[1], 1.005, 1e-12);
  EXPECT_NEAR(f.time(), 1.010, 1e-12);
  // A step ending exactly at now (ns rounding of the sim clock) is taken.
  r = f.advance(1.015, [](double, double) {});
  EXPECT_EQ(r.steps, 1);
  EXPECT_EQ(r.skipped_s, 0.0);
}

TEST(FixedStepIntegrator, SkipsAheadWhenTooFarBehind) {
  FixedStepIntegrator f(0.001, 10);
  f.reset(0.0);
  int n = 0;
  const auto r = f.advance(1.0, [&](double, double) { ++n; });
  EXPECT_EQ(n, 10);
  EXPECT_NEAR(r.skipped_s, 0.99, 1e-9);
  EXPECT_DOUBLE_EQ(f.time(), 1.0);
  EXPECT_EQ(f.skips(), 1u);
  EXPECT_THROW(f.configure(0.0), std::invalid_argument);
  EXPECT_THROW(f.configure(0.01, 0), std::invalid_argument);
}

TEST(LockstepPass, RunsEachActivityAtItsOwnInstantInOrder) {
  // 100 Hz and 40 Hz through a grant to t = 50 ms: each run sees the clock at its due time.
  Clock clock(ClockKind::kSim);
  pliant::runtime::Logger log("test", &clock);
  std::deque<pliant::runtime::Activity> activities(2);
  std::vector<std::pair<char, std::int64_t>> runs;
  activities[0].name = "fast";
  activities[0].rate_hz = 100;
  activities[0].fn = [&] { runs.emplace_back('f', clock.now_ns()); };
  activities[1].name = "slow";
  activities[1].rate_hz = 40;
  activities[1].fn = [&] { runs.emplace_back('s', clock.now_ns()); };
  pliant::runtime::detail::schedule_timers(activities, 0);
  const auto pass = pliant::runtime::detail::run_timers_through(activities, clock, 50'000'000, log, [] { return true; });
  EXPECT_TRUE(pass.failure.empty());
  EXPECT_EQ(pass.overruns, 0u);
  const std::vector<std::pair<char, std::int64_t>> expected{
      {'f', 10'000'000}, {'f', 20'000'000}, {'s', 25'000'000}, {'f', 30'000'000},
      {'f', 40'000'000}, {'f', 50'000'000}, {'s', 50'000'000}};
  EXPECT_EQ(runs, expected);
  EXPECT_EQ(clock.now_ns(), 50'000'000);
  EXPECT_EQ(pliant::runtime::detail::next_due_ns(activities), 60'000'000);
}

// The executor tells its watch which activity runs (the lockstep runner's heartbeat thread reads
// it for busy notes, runner.cpp report_long_activity): set for each run, cleared after it, a
// throwing run included.
TEST(LockstepPass, TheWatchNamesTheActivityWhileItRuns) {
  Clock clock(ClockKind::kSim);
  pliant::runtime::Logger log("test", &clock);
  pliant::runtime::detail::ActivityWatch watch;
  std::deque<pliant::runtime::Activity> activities(2);
  std::vector<const pliant::runtime::Activity*> seen;
  activities[0].name = "fit";
  activities[0].rate_hz = 10;
  activities[0].fn = [&] { seen.push_back(watch.running.load()); };
  activities[1].name = "fails";
  activities[1].rate_hz = 10;
  activities[1].fn = [&] {
    seen.push_back(watch.running.load());
    throw std::runtime_error("boom");
  };
  pliant::runtime::detail::schedule_timers(activities, 0);
  const std::int64_t before = Clock::steady_ns();
  const auto pass =
      pliant::runtime::detail::run_timers_through(activities, clock, 100'000'000, log, [] { return true; }, &watch);
  EXPECT_EQ(pass.failure, "activity 'fails' failed: boom");
  ASSERT_EQ(seen.size(), 2u);
  EXPECT_EQ(seen[0], &activities[0]);
  EXPECT_EQ(seen[1], &activities[1]);
  EXPECT_EQ(watch.running.load(), nullptr);
  EXPECT_GE(watch.since_steady_ns.load(), before);
}

// Component::declare_long_running: the bound goes to the named activity (--describe prints it
// as max_wall_s); an unknown activity or a bound that is not > 0 is a declaration error.
class LongFit : public pliant::runtime::Component {
 public:
  LongFit() {
    add_periodic("fit", 1.0, [] {});
    add_periodic("quick", 1.0, [] {});
    declare_long_running("fit", 120.0);
  }
  void declare(const std::string& activity, double s) { declare_long_running(activity, s); }
};

TEST(LongRunning, TheDeclarationNamesAnActivityAndABound) {
  LongFit c;
  ASSERT_EQ(c.activities().size(), 2u);
  EXPECT_EQ(c.activities()[0].max_wall_s, 120.0);
  EXPECT_EQ(c.activities()[1].max_wall_s, 0.0);
  try {
    c.declare("nope", 1.0);
    ADD_FAILURE() << "an unknown activity was accepted";
  } catch (const std::logic_error& e) {
    EXPECT_NE(std::string(e.what()).find("declare_long_running('nope'): no such activity"), std::string::npos) << e.what();
  }
  EXPECT_THROW(c.declare("quick", 0.0), std::logic_error);
  EXPECT_THROW(c.declare("quick", std::nan("")), std::logic_error);
  EXPECT_EQ(c.activities()[1].max_wall_s, 0.0);
}

// A free-mode master whose activity takes longer than its period: the deployment's time slows,
// no period is skipped (the old run_due_timers path dropped them: the cable bench's 100 Hz state
// came out at 31-47 samples/s).
TEST(FreeMasterPace, ASlowMasterSlowsTimeAndRunsEveryPeriod) {
  namespace d = pliant::runtime::detail;
  Clock clock(ClockKind::kSim);
  pliant::runtime::Logger log("test", &clock);
  std::deque<pliant::runtime::Activity> activities(1);
  std::vector<std::int64_t> runs;
  activities[0].name = "state";
  activities[0].rate_hz = 100;
  activities[0].fn = [&] { runs.push_back(clock.now_ns()); };
  d::schedule_timers(activities, 0);
  d::FreeMasterPace pace;
  pace.rate = 1.0;
  pace.ref_sim_ns = 0;
  pace.ref_wall_ns = 1'000'000'000'000;
  // 1 s of wall time passed before the master's first pass (it was busy): the reference moves
  // to 50 ms ahead of the master instead of the master skipping 95 periods.
  const auto first = d::run_free_master_timers(activities, clock, pace, pace.ref_wall_ns + 1'000'000'000, log,
                                               [] { return true; });
  EXPECT_TRUE(first.rebased);
  EXPECT_EQ(first.timers.overruns, 0u);
  EXPECT_EQ(pace.ref_sim_ns, 50'000'000);
  EXPECT_EQ(pace.ref_wall_ns, 1'001'000'000'000);
  EXPECT_EQ(runs, (std::vector<std::int64_t>{10'000'000, 20'000'000, 30'000'000, 40'000'000, 50'000'000}));
  EXPECT_EQ(clock.now_ns(), 50'000'000);
  // Keeping up now: 25 ms of wall later the time is the reference's, two more periods, no move.
  const auto second = d::run_free_master_timers(activities, clock, pace, pace.ref_wall_ns + 25'000'000, log,
                                                [] { return true; });
  EXPECT_FALSE(second.rebased);
  EXPECT_EQ(clock.now_ns(), 75'000'000);
  EXPECT_EQ(runs.size(), 7u);
  EXPECT_EQ(runs.back(), 70'000'000);
  EXPECT_EQ(pace.rebases, 1u);
  // The next period (80 ms) is 5 ms of wall away at rate 1; at rate 5 it is 1 ms.
  EXPECT_EQ(d::free_master_wait_ns(activities, pace, pace.ref_wall_ns + 25'000'000), 5'000'000);
  pace.rate = 5.0;
  pace.ref_sim_ns = 75'000'000;
  pace.ref_wall_ns = 2'000'000'000'000;
  EXPECT_EQ(d::free_master_wait_ns(activities, pace, pace.ref_wall_ns), 1'000'000);
  EXPECT_EQ(d::free_master_wait_ns(activities, pace, pace.ref_wall_ns + 2'000'000), 0);
}

}  // namespace
