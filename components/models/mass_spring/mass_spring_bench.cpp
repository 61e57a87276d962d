// Step time of the bench's network against real time: a 145-element Voigt disc (rings 10,
// 19, 29; ch. V parameters, table support) at the bench's 1 ms step, and the dough
// parameters of ch. III. Real-time factor = step / (time per step).
#include <benchmark/benchmark.h>

#include "models/mass_spring/network.hpp"

namespace ms = pliant::mass_spring;

static void run(benchmark::State& state, ms::ElementParams p, double h) {
  ms::NetworkOptions o;
  o.ground_stiffness = 3.0;
  o.ground_damping = 0.5;
  ms::Network net(ms::make_ring_mesh(ms::Boundary::Circle(0.04), {10, 19, 29}), {0.006}, {p}, o);
  const ms::MaterialPoint a = net.mesh().boundary_point(3.6), b = net.mesh().boundary_point(4.4);
  net.add_force(a, {0.5, 0.8});
  net.add_force(b, {0.2, 0.9});
  std::int64_t iters = 0;
  for (auto _ : state) {
    const auto rep = net.step(h);
    iters += rep.iterations;
    benchmark::DoNotOptimize(net.positions().data());
  }
  state.counters["elements"] = net.mesh().element_count();
  state.counters["newton_iters_per_step"] = static_cast<double>(iters) / state.iterations();
  // Simulated seconds per wall second.
  state.counters["real_time_factor"] = benchmark::Counter(h * state.iterations(), benchmark::Counter::kIsRate);
}

static void BM_Disc145_ChapterV_1ms(benchmark::State& s) { run(s, ms::ElementParams{}, 1e-3); }
static void BM_Disc145_Dough_1ms(benchmark::State& s) {
  ms::ElementParams p;
  p.law = ms::ElementLaw::kThreeElement;
  p.k = 460;
  p.c = 2452;
  p.c2 = 4904;
  run(s, p, 1e-3);
}
BENCHMARK(BM_Disc145_ChapterV_1ms);
BENCHMARK(BM_Disc145_Dough_1ms);
BENCHMARK_MAIN();
