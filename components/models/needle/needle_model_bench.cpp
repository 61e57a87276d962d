// Model hot paths. Baseline in the same run: a naive RK4 integration of dq/dl = g1 + g2 u
// over the same 0.5 mm step (4 substeps, what an EKF prediction would otherwise do),
// which is also only approximately on SE(3).
#include "models/needle/needle_model.hpp"

#include <benchmark/benchmark.h>

namespace {

using pliant::needle::State;
constexpr double kKappa = 1.0 / 0.121;

State start_state() {
  State q;
  q << 0.01, -0.02, 0.05, 0.1, -0.2, 0.3;
  return q;
}

State rk4(const State& q0, double kappa, double dl, double dtheta, int n) {
  const double h = dl / n, u = dtheta / dl;
  auto f = [&](const State& q) { return pliant::needle::state_derivative(q, kappa, 1.0, u); };
  State q = q0;
  for (int i = 0; i < n; ++i) {
    const State k1 = f(q), k2 = f(q + 0.5 * h * k1), k3 = f(q + 0.5 * h * k2), k4 = f(q + h * k3);
    q += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  return q;
}

void BM_PropagateExactSE3(benchmark::State& st) {
  State q = start_state();
  for (auto _ : st) {
    q = pliant::needle::propagate(q, kKappa, 0.5e-3, 0.02);
    benchmark::DoNotOptimize(q);
    if (q[2] > 0.2) q = start_state();
  }
}
BENCHMARK(BM_PropagateExactSE3);

void BM_BaselineRK4x4(benchmark::State& st) {
  State q = start_state();
  for (auto _ : st) {
    q = rk4(q, kKappa, 0.5e-3, 0.02, 4);
    benchmark::DoNotOptimize(q);
    if (q[2] > 0.2) q = start_state();
  }
}
BENCHMARK(BM_BaselineRK4x4);

void BM_G1(benchmark::State& st) {
  const State q = start_state();
  for (auto _ : st) benchmark::DoNotOptimize(pliant::needle::g1(q, kKappa));
}
BENCHMARK(BM_G1);

void BM_G1Jacobian(benchmark::State& st) {
  const State q = start_state();
  for (auto _ : st) benchmark::DoNotOptimize(pliant::needle::g1_jacobian(q, kKappa));
}
BENCHMARK(BM_G1Jacobian);

void BM_PropagateDepthLayers(benchmark::State& st) {
  const pliant::needle::CurvatureProfile profile({0.04, 0.08}, {kKappa, 0.5 * kKappa, kKappa});
  State q = State::Zero();
  for (auto _ : st) {
    q = pliant::needle::propagate(q, profile, pliant::needle::ProfileAxis::kDepth, 0.0, 0.5e-3,
                                  0.02);
    benchmark::DoNotOptimize(q);
    if (q[2] > 0.12) q = State::Zero();
  }
}
BENCHMARK(BM_PropagateDepthLayers);

}  // namespace

BENCHMARK_MAIN();
