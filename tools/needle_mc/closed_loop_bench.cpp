// Real-time factor of a full needle insertion computed in-process (bench model, Aurora
// noise model, driver conversion, EKF with the coil model, steering law; no DDS): sim seconds
// per wall second, i.e. the ratio against real time. The deployment's end-to-end factor is
// what `needle_eval` prints (sim/wall column); the difference is the cost of the DDS plumbing
// and the sim clock (README, Known issues).
#include <benchmark/benchmark.h>

#include "closed_loop.hpp"

namespace {

using namespace pliant::needle_mc;

void BM_FullInsertion(benchmark::State& state) {
  ClosedLoopOptions o;
  o.filter_models_coil = state.range(0) != 0;
  const auto& trial = pliant::needle::table_6_1()[4];  // trial 5: straight ahead, 127.5 mm deep
  double sim_s = 0.0;
  std::uint64_t seed = 1;
  for (auto _ : state) {
    const InsertionOutcome r = run_insertion(o, target_m(trial), seed++);
    benchmark::DoNotOptimize(r.tip_error);
    sim_s += r.duration;
  }
  state.counters["real_time_factor"] = benchmark::Counter(sim_s, benchmark::Counter::kIsRate);
  state.SetLabel(o.filter_models_coil ? "EKF with coil model" : "EKF without coil model (baseline)");
}
BENCHMARK(BM_FullInsertion)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
