// The in-process component harness (components/runtime/include/pliant/runtime/testing.hpp) on
// a small probe component: parameters parsed and range-checked as at start, periodic
// activities at the right sim times, injected samples reaching the callback (or held while
// inactive), outputs captured in order and gated by the lifecycle, the stop, and failures
// reported with the runner's messages; run-time parameter changes with the checks of
// `pliant param set`; task results and shutdown requests recorded.
#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "pliant/idl/system_traits.hpp"
#include "pliant/runtime/testing.hpp"

namespace {

namespace rt = pliant::runtime;
using pliant::common::VectorStamped;
using pliant::system::LifecycleState;
using rt::testing::ComponentHarness;
using rt::testing::HarnessOptions;

constexpr int kDomain = 200;  // this test's own (issue 12: 200-209); topics are unique per harness anyway

VectorStamped vec(std::vector<double> data) {
  VectorStamped v;
  v.data(std::move(data));
  return v;
}

// Echoes each input sample times `gain` on "out"; "tick" writes the sim time at `rate`;
// "slow" counts at 1 Hz; a stop or deactivation writes one [-1] (a hold) on "out".
class Probe : public rt::Component {
 public:
  Probe() {
    in_ = &declare_input<VectorStamped>("in", "probe/in", "numbers");
    out_ = &declare_output<VectorStamped>("out", "probe/out", "numbers times gain");
    ticks_ = &declare_output<VectorStamped>("ticks", "probe/ticks", "[sim time s] per tick", "sensor");
    gain_ = declare_parameter("gain", 2.0, "echo factor").range(0.0, 10.0);
    rate_ = declare_parameter("rate", 10.0, "tick rate").range(0.1, 1000.0).unit("Hz");
    throw_on_ = declare_parameter("throw_on", "nothing", "which callback throws (tests)")
                    .choices({"nothing", "configure", "sample", "tick"});
    add_periodic("tick", rate_, [this] {
      if (*throw_on_ == "tick") throw std::runtime_error("tick refused");
      tick_times.push_back(now_s());
      auto v = vec({now_s()});
      ticks_->write(v);
    });
    add_periodic("slow", 1.0, [this] { ++slow_ticks; });
    add_on_sample("echo", *in_, [this](const VectorStamped& s) {
      if (*throw_on_ == "sample") throw std::runtime_error("sample refused");
      received.push_back(s.data().at(0));
      auto v = vec({s.data().at(0) * *gain_});
      out_->write(v);
    });
  }
  std::vector<double> tick_times, received;
  int slow_ticks = 0;
  std::vector<std::pair<bool, std::string>> stops;
  double configured_gain = 0.0;

 private:
  void on_configure() override {
    if (*throw_on_ == "configure") throw rt::ConfigureError("probe refuses to configure");
    configured_gain = *gain_;
  }
  void on_deactivate() override { hold(); }
  void on_stop(bool engaged, const std::string& reason) override {
    stops.emplace_back(engaged, reason);
    if (engaged) hold();
  }
  void hold() {
    auto v = vec({-1.0});
    out_->write(v);
  }

  rt::InputPort<VectorStamped>* in_;
  rt::OutputPort<VectorStamped>* out_;
  rt::OutputPort<VectorStamped>* ticks_;
  rt::Param<double> gain_, rate_;
  rt::Param<std::string> throw_on_;
};

HarnessOptions options(std::vector<std::pair<std::string, std::string>> params = {}) {
  HarnessOptions o;
  o.name = "probe";
  o.type = "probe";
  o.domain = kDomain;
  o.params = std::move(params);
  return o;
}

ComponentHarness::Factory probe() {
  return [] { return std::make_unique<Probe>(); };
}

std::vector<double> firsts(const std::vector<VectorStamped>& v) {
  std::vector<double> out;
  for (const auto& s : v) out.push_back(s.data().at(0));
  return out;
}

TEST(ComponentHarness, ParametersAreParsedAndRangeCheckedAsAtStart) {
  {
    ComponentHarness h(options({{"gain", "3.5"}}), probe());
    h.configure();
    EXPECT_EQ(h.state(), LifecycleState::INACTIVE);
    EXPECT_EQ(h.component_as<Probe>().configured_gain, 3.5);
  }
  {
    ComponentHarness h(options({{"gain", "11"}}), probe());
    try {
      h.configure();
      FAIL() << "out-of-range gain accepted";
    } catch (const rt::ConfigureError& e) {
      EXPECT_NE(std::string(e.what()).find("configure failed: "), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("gain"), std::string::npos) << e.what();
    }
    EXPECT_EQ(h.state(), LifecycleState::FAILED);
    EXPECT_THROW(h.activate(), std::logic_error) << "a failed component stays failed";
  }
  {
    ComponentHarness h(options({{"gain", "two"}}), probe());
    EXPECT_THROW(h.configure(), rt::ConfigureError);
  }
  {
    ComponentHarness h(options({{"gian", "2"}}), probe());
    try {
      h.configure();
      FAIL() << "unknown parameter accepted";
    } catch (const rt::ConfigureError& e) {
      EXPECT_EQ(std::string(e.what()), "configure failed: unknown parameter 'gian' for component type probe");
    }
  }
  {
    ComponentHarness h(options({{"throw_on", "configure"}}), probe());
    try {
      h.configure();
      FAIL();
    } catch (const rt::ConfigureError& e) {
      EXPECT_EQ(std::string(e.what()), "configure failed: probe refuses to configure");
    }
  }
}

TEST(ComponentHarness, PeriodicActivitiesFireAtTheirSimTimesWhenStepping) {
  ComponentHarness h(options({{"rate", "20"}}), probe());
  h.activate();  // configures first, at t = 0: the first tick is due at 0.05 s
  auto& p = h.component_as<Probe>();
  h.step(0.04);
  EXPECT_TRUE(p.tick_times.empty());
  h.step(0.01);
  ASSERT_EQ(p.tick_times.size(), 1u);
  EXPECT_DOUBLE_EQ(p.tick_times[0], 0.05);
  h.run_for(0.95, 0.001);
  EXPECT_EQ(p.tick_times.size(), 20u) << "20 Hz over 1 s";
  EXPECT_EQ(p.slow_ticks, 1) << "1 Hz over 1 s";
  for (std::size_t k = 0; k < p.tick_times.size(); ++k) EXPECT_NEAR(p.tick_times[k], 0.05 * (k + 1), 1e-9);
  // One step spanning several periods runs each period (at the step's time), as the runner does.
  h.step(0.2);
  EXPECT_EQ(p.tick_times.size(), 24u);
  EXPECT_EQ(h.overruns("tick"), 0u);
  // Beyond 16 periods in one step the rest are skipped and counted as one overrun.
  h.step(1.0);
  EXPECT_EQ(p.tick_times.size(), 40u);
  EXPECT_EQ(h.overruns("tick"), 1u);
  EXPECT_THROW(h.overruns("nope"), std::invalid_argument);
  EXPECT_THROW(h.step(0.0), std::invalid_argument);
  EXPECT_THROW(h.step(-1.0), std::invalid_argument);
}

TEST(ComponentHarness, InjectedSampleReachesTheCallbackAndOutputsAreCapturedInOrder) {
  ComponentHarness h(options({{"gain", "3"}}), probe());
  h.activate();
  auto& p = h.component_as<Probe>();
  for (double x : {1.0, 2.0, 5.0}) {
    h.inject("in", vec({x}));
    ASSERT_FALSE(p.received.empty());
    EXPECT_EQ(p.received.back(), x) << "delivered before inject returns";
  }
  EXPECT_EQ(firsts(h.outputs<VectorStamped>("out")), (std::vector<double>{3.0, 6.0, 15.0}));
  // Headers are filled by the port as in production: seq counts, stamp is the sim time.
  h.advance(0.5);
  h.inject("in", vec({1.0}));
  const auto out = h.outputs<VectorStamped>("out");
  ASSERT_EQ(out.size(), 4u);
  EXPECT_EQ(out[3].header().seq(), 3u);
  EXPECT_EQ(out[3].header().stamp_ns(), 500'000'000);
  h.clear_outputs();
  EXPECT_TRUE(h.outputs<VectorStamped>("out").empty());
  h.inject("in", vec({4.0}));
  EXPECT_EQ(firsts(h.outputs<VectorStamped>("out")), (std::vector<double>{12.0}));
  // The ticks go out on a best-effort "sensor" port: captured all the same, in order. (advance
  // ran nothing: the first step catches up the periods due since 0.1 s, as the runner would.)
  h.run_for(1.0, 0.01);
  const auto& ticks = h.component_as<Probe>().tick_times;
  EXPECT_EQ(ticks.size(), 15u);
  EXPECT_EQ(firsts(h.outputs<VectorStamped>("ticks")), ticks);
  EXPECT_EQ(h.topic("out").rfind("harness/", 0), 0u) << h.topic("out");
}

TEST(ComponentHarness, MisuseNamesThePortAndTheState) {
  ComponentHarness h(options(), probe());
  EXPECT_THROW(h.inject("in", vec({1.0})), std::logic_error) << "before configure";
  h.configure();
  try {
    h.inject("nope", vec({1.0}));
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "probe has no port 'nope' (ports: in, out, ticks)");
  }
  EXPECT_THROW(h.inject("out", vec({1.0})), std::invalid_argument) << "an output";
  EXPECT_THROW(h.outputs<VectorStamped>("in"), std::invalid_argument) << "an input";
  try {
    h.inject("in", pliant::common::Header{});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "port 'in' carries pliant::common::VectorStamped, not pliant::common::Header");
  }
  EXPECT_THROW(h.deactivate(), std::logic_error) << "not active";
  EXPECT_THROW(h.configure(), std::logic_error) << "configured twice";
  HarnessOptions bad = options();
  bad.qos["nope"] = "reliable";
  EXPECT_THROW(ComponentHarness(bad, probe()), std::invalid_argument);
  bad = options();
  bad.domain = 300;
  EXPECT_THROW(ComponentHarness(bad, probe()), std::invalid_argument);
}

TEST(ComponentHarness, DeactivateStopsActivitiesAndOutputsAndHoldsInputsUntilActivation) {
  ComponentHarness h(options(), probe());
  h.activate();
  auto& p = h.component_as<Probe>();
  h.run_for(0.5, 0.01);
  ASSERT_EQ(p.tick_times.size(), 5u);
  h.deactivate();
  EXPECT_EQ(h.state(), LifecycleState::INACTIVE);
  EXPECT_EQ(firsts(h.outputs<VectorStamped>("out")), (std::vector<double>{-1.0}))
      << "a write from on_deactivate (the hold) is published";
  h.run_for(1.0, 0.01);
  EXPECT_EQ(p.tick_times.size(), 5u) << "no activity while inactive";
  h.inject("in", vec({7.0}));
  h.inject("in", vec({8.0}));
  EXPECT_TRUE(p.received.empty()) << "taken, not delivered, while inactive";
  h.activate();
  EXPECT_EQ(p.received, (std::vector<double>{8.0})) << "the newest held sample, once, on activation";
  const double t_activate = h.now_s();
  h.step(0.1);
  ASSERT_EQ(p.tick_times.size(), 6u);
  EXPECT_NEAR(p.tick_times.back(), t_activate + 0.1, 1e-9) << "rescheduled one period after activation";
  h.finalize();
  EXPECT_EQ(h.state(), LifecycleState::FINALIZED);
  EXPECT_THROW(h.inject("in", vec({1.0})), std::logic_error);
}

TEST(ComponentHarness, StopReachesOnStopOnceEachWay) {
  ComponentHarness h(options(), probe());
  h.activate();
  auto& p = h.component_as<Probe>();
  h.set_stop(true, "operator");
  h.set_stop(true, "operator");  // no change: no callback, as under the runner
  EXPECT_TRUE(p.stop_engaged());
  h.set_stop(false, "operator");
  EXPECT_FALSE(p.stop_engaged());
  ASSERT_EQ(p.stops.size(), 2u);
  EXPECT_TRUE(p.stops[0].first);
  EXPECT_EQ(p.stops[0].second, "operator");
  EXPECT_FALSE(p.stops[1].first);
  EXPECT_EQ(firsts(h.outputs<VectorStamped>("out")), (std::vector<double>{-1.0}));
}

TEST(ComponentHarness, ThrowingCallbacksFailTheComponentWithTheRunnersMessage) {
  {
    ComponentHarness h(options({{"throw_on", "sample"}}), probe());
    h.activate();
    try {
      h.inject("in", vec({1.0}));
      FAIL();
    } catch (const rt::ComponentError& e) {
      EXPECT_EQ(std::string(e.what()), "on-sample activity of port 'in' failed: sample refused");
    }
    EXPECT_EQ(h.state(), LifecycleState::FAILED);
    EXPECT_THROW(h.step(0.1), std::logic_error);
  }
  {
    ComponentHarness h(options({{"throw_on", "tick"}}), probe());
    h.activate();
    try {
      h.step(0.1);
      FAIL();
    } catch (const rt::ComponentError& e) {
      EXPECT_EQ(std::string(e.what()), "activity 'tick' failed: tick refused");
    }
  }
}

// Dynamic parameters as `pliant param set` changes them, and a scorer's result.
// "tick" counts at `rate` (dynamic); `gain` refuses 7 in its on_change; `mode` is static;
// after `finish_after` ticks it publishes a task result and asks for shutdown.
class Tunable : public rt::Component {
 public:
  Tunable() {
    declare_role(rt::Role::kScorer);
    out_ = &declare_output<VectorStamped>("out", "tunable/out", "[gain] on each change");
    rate_ = declare_parameter("rate", 10.0, "tick rate").range(0.5, 1000.0).unit("Hz").dynamic();
    gain_ = declare_parameter("gain", 1.0, "a gain; 7 is refused").range(0.0, 10.0).on_change([this](const double& g) {
      if (g == 7.0) throw std::runtime_error("7 is unlucky");
      changes.push_back(g);
      auto v = vec({g});
      out_->write(v);
    });
    mode_ = declare_parameter("mode", "a", "read at configure").choices({"a", "b"});
    finish_after_ = declare_parameter("finish_after", 0, "ticks before the result (0: never)").min(0);
    add_periodic("tick", rate_, [this] {
      tick_times.push_back(now_s());
      if (*finish_after_ > 0 && static_cast<std::int64_t>(tick_times.size()) == *finish_after_) {
        publish_result(true, {{"ticks", static_cast<double>(tick_times.size()), "1"}}, "done");
        request_shutdown();
      }
    });
  }
  std::vector<double> changes, tick_times;

 private:
  rt::OutputPort<VectorStamped>* out_;
  rt::Param<double> rate_, gain_;
  rt::Param<std::string> mode_;
  rt::Param<std::int64_t> finish_after_;
};

ComponentHarness::Factory tunable() {
  return [] { return std::make_unique<Tunable>(); };
}

std::string refusal(ComponentHarness& h, const std::string& name, const std::string& text) {
  try {
    h.set_parameter(name, text);
  } catch (const rt::ParameterError& e) {
    return e.what();
  }
  return "(accepted)";
}

TEST(ComponentHarness, SetParameterHasTheChecksAndCallbackOfPliantParamSet) {
  ComponentHarness h(options(), tunable());
  auto& t = h.component_as<Tunable>();
  EXPECT_NE(refusal(h, "gain", "2").find("not configured yet"), std::string::npos) << refusal(h, "gain", "2");
  h.activate();
  h.set_parameter("gain", "2.5");
  EXPECT_EQ(t.changes, (std::vector<double>{2.5}));
  EXPECT_EQ(std::get<double>(t.parameters()[1].value), 2.5);
  EXPECT_EQ(firsts(h.outputs<VectorStamped>("out")), (std::vector<double>{2.5})) << "a write from on_change is published";

  const std::string out_of_range = refusal(h, "gain", "11");
  EXPECT_NE(out_of_range.find("parameter 'gain' = '11'"), std::string::npos) << out_of_range;
  EXPECT_NE(out_of_range.find("range [0, 10]"), std::string::npos) << out_of_range;
  EXPECT_NE(refusal(h, "gain", "fast").find("not a real number"), std::string::npos);
  const std::string refused = refusal(h, "gain", "7");
  EXPECT_EQ(refused, "parameter 'gain' = '7' refused by the component: 7 is unlucky (the value stays '2.5')");
  EXPECT_EQ(std::get<double>(t.parameters()[1].value), 2.5) << "a refused change restores the old value";
  EXPECT_EQ(refusal(h, "mode", "b"),
            "parameter 'mode' is not dynamic: it is read at configure; restart the component to change it");
  EXPECT_EQ(std::get<std::string>(t.parameters()[2].value), "a");
  EXPECT_THROW(h.set_parameter("gian", "1"), std::invalid_argument);
  EXPECT_EQ(t.changes.size(), 1u);

  // A dynamic rate reschedules its activity from now: 100 Hz over the next 0.1 s is 10 ticks.
  h.step(0.1);
  ASSERT_EQ(t.tick_times.size(), 1u);  // 10 Hz: the first tick at 0.1 s
  h.set_parameter("rate", "100");
  h.run_for(0.1, 0.001);
  EXPECT_EQ(t.tick_times.size(), 11u);
  EXPECT_NEAR(t.tick_times[1], 0.11, 1e-9);
  EXPECT_NE(refusal(h, "rate", "0").find("rate"), std::string::npos);
  h.finalize();
  EXPECT_NE(refusal(h, "gain", "3").find("is finalized"), std::string::npos) << refusal(h, "gain", "3");
}

TEST(ComponentHarness, TaskResultAndShutdownRequestAreRecorded) {
  ComponentHarness h(options({{"finish_after", "3"}}), tunable());
  EXPECT_EQ(h.component().role(), rt::Role::kScorer);
  EXPECT_STREQ(rt::to_string(h.component().role()), "scorer");
  h.activate();
  h.step(0.25);
  EXPECT_TRUE(h.results().empty());
  EXPECT_FALSE(h.shutdown_requested());
  h.step(0.05);  // the third tick, at 0.3 s
  ASSERT_EQ(h.results().size(), 1u);
  const auto& r = h.results()[0];
  EXPECT_TRUE(r.success);
  EXPECT_EQ(r.message, "done");
  ASSERT_EQ(r.figures.size(), 1u);
  EXPECT_EQ(r.figures[0].name, "ticks");
  EXPECT_EQ(r.figures[0].value, 3.0);
  EXPECT_EQ(r.stamp_ns, 300'000'000);
  EXPECT_TRUE(h.shutdown_requested());
  // As under the runner, nothing periodic runs after the request; the test finalizes.
  h.step(1.0);
  EXPECT_EQ(h.component_as<Tunable>().tick_times.size(), 3u);
  h.finalize();
  EXPECT_EQ(h.state(), LifecycleState::FINALIZED);
}

}  // namespace
