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

BENCHMARK_MAIN();
