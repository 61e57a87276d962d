// Controller hot paths. Baseline in the same run: output_derivatives() alone, the model
// evaluation step() cannot avoid; README.md reports step() as a ratio to it and to the
// 25 ms period of a 40 Hz tracker loop.
#include "actuation/needle_steering/batch_eval.hpp"
#include "actuation/needle_steering/steering_law.hpp"

#include <benchmark/benchmark.h>

namespace {

using pliant::needle::State;
constexpr double kKappa = 1.0 / 0.121;

State start_state() {
  State q;
  q << 0.001, -0.002, 0.05, 0.1, -0.2, 0.3;
  return q;
}

void BM_BaselineOutputDerivatives(benchmark::State& st) {
  const State q = start_state();
  const Eigen::Vector3d t(0.02, 0.03, 0.15);
  for (auto _ : st) benchmark::DoNotOptimize(pliant::needle::output_derivatives(q, t, kKappa));
}
BENCHMARK(BM_BaselineOutputDerivatives);

void step_bench(benchmark::State& st, bool robust) {
  pliant::needle::SteeringOptions o;
  o.robust = robust;
  o.stop_window = 1 << 30;  // never stop: time the full law on every call
  pliant::needle::SteeringLaw law(o);
  const Eigen::Vector3d t(0.02, 0.03, 0.15);
  law.reset(t);
  const State q = start_state();
  for (auto _ : st) benchmark::DoNotOptimize(law.step(q, kKappa, 0.05));
}
void BM_StepNominal(benchmark::State& st) { step_bench(st, false); }
void BM_StepRobust(benchmark::State& st) { step_bench(st, true); }
BENCHMARK(BM_StepNominal);
BENCHMARK(BM_StepRobust);

// One full closed-loop insertion (~300 steps of 0.5 mm, law + exact propagation).
void BM_RunTarget(benchmark::State& st) {
  const pliant::needle::BatchOptions o;
  for (auto _ : st) {
    benchmark::DoNotOptimize(pliant::needle::run_target(Eigen::Vector3d(0.03, -0.02, 0.15), o));
  }
}
BENCHMARK(BM_RunTarget)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
