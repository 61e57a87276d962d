// Cable model: warm-start solve for one bench step (1 mm / 0.5 deg) vs a cold start.
#include <benchmark/benchmark.h>

#include <cmath>

#include "models/cable/planar_cable.hpp"

using namespace pliant::cable;

static void BM_WarmStep(benchmark::State& state) {
  CableOptions o;
  o.segments = static_cast<int>(state.range(0));
  PlanarCable cable(o);
  GripperPose l{-0.15, 0.0, 0.5}, r{0.15, 0.0, -0.5};
  cable.solve_from_scratch(l, r);
  int k = 0, iters = 0;
  for (auto _ : state) {
    r.x = 0.15 + 0.02 * std::sin(0.05 * k);
    l.theta = 0.5 + 0.2 * std::cos(0.05 * k);
    ++k;
    const SolveReport rep = cable.solve(l, r);
    iters += rep.iterations;
    if (!rep.ok()) state.SkipWithError(rep.message.c_str());
  }
  state.counters["newton_iters"] = benchmark::Counter(iters, benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_WarmStep)->Arg(50)->Arg(100)->Arg(200)->Unit(benchmark::kMicrosecond);

static void BM_ColdStart(benchmark::State& state) {
  CableOptions o;
  o.segments = static_cast<int>(state.range(0));
  for (auto _ : state) {
    PlanarCable cable(o);
    const SolveReport rep = cable.solve_from_scratch({-0.12, 0.05, 0.9}, {0.2, -0.04, -0.2});
    if (!rep.ok()) state.SkipWithError(rep.message.c_str());
  }
}
BENCHMARK(BM_ColdStart)->Arg(100)->Unit(benchmark::kMillisecond);

// One bench step (1 mm-scale motion) with 3 pins the cable presses against (wrapped under
// them), jaw closed (arg 0 = 0) or open (arg 0 = 1: the cable slides in and out); arg 1: the
// cable — 0 the shape-servo bench's (EI 2e-3 N m^2, jaw friction 0.2 N), 1 the routing cable
// (EI 1e-5 N m^2, jaw friction 1 N: bending length 3.2 mm, README "Routing cable"). A step that
// does not converge is counted (`unconverged`), not fatal; the time is CPU per step.
static void BM_WarmStepThreePins(benchmark::State& state) {
  const bool routing = state.range(1) == 1;
  CableOptions o;
  o.bending_stiffness = routing ? 1e-5 : 2e-3;
  o.cable_radius = 0.00383;
  o.max_length = 0.8;
  GripperPose l{-0.17, 0.0, 0.6}, r{0.17, 0.0, -0.6};
  {  // pins 3 mm above the free shape at x = -0.08, 0, 0.08
    PlanarCable free(o);
    free.solve_from_scratch(l, r);
    std::vector<Eigen::Vector2d> p;
    free.nodes(&p);
    for (double x : {-0.08, 0.0, 0.08}) {
      double y = -1e9;
      for (const auto& q : p)
        if (std::abs(q.x() - x) < 0.01) y = std::max(y, q.y());
      o.pins.push_back({x, y + 0.012 + o.cable_radius + 0.003, 0.012});
    }
  }
  PlanarCable cable(o);
  if (!cable.solve_from_scratch(l, r).ok()) state.SkipWithError("no start shape");
  for (int k = 1; k <= 40; ++k) {  // push the cable up into the pins
    const SolveReport rep = cable.solve({l.x, l.y + 0.001 * k, l.theta}, {r.x, r.y + 0.001 * k, r.theta});
    if (!rep.ok()) state.SkipWithError(rep.message.c_str());
  }
  l.y += 0.04;
  r.y += 0.04;
  if (state.range(0) == 1) cable.set_left_jaw(false, routing ? 1.0 : 0.2);
  int k = 0, iters = 0, touching = 0, unconverged = 0, contact_nodes = 0;
  for (auto _ : state) {
    const GripperPose rk{r.x + 0.03 * std::sin(0.05 * k), r.y, r.theta + 0.2 * std::cos(0.05 * k) - 0.2};
    ++k;
    const SolveReport rep = cable.solve(l, rk);
    iters += rep.iterations;
    unconverged += !rep.ok();
    for (const auto& ps : cable.pin_states()) {
      touching += ps.touching;
      contact_nodes += ps.nodes;
    }
  }
  state.counters["newton_iters"] = benchmark::Counter(iters, benchmark::Counter::kAvgIterations);
  state.counters["pins_touching"] = benchmark::Counter(touching, benchmark::Counter::kAvgIterations);
  state.counters["contact_nodes"] = benchmark::Counter(contact_nodes, benchmark::Counter::kAvgIterations);
  state.counters["unconverged"] = unconverged;
  state.counters["active_length"] = cable.active_length();
}
BENCHMARK(BM_WarmStepThreePins)->ArgsProduct({{0, 1}, {0, 1}})->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
