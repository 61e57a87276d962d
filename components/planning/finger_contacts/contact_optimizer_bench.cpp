// Contact optimiser (grid 2 deg + pattern search) against the 1 deg brute force it is
// verified with: the ratio is the speed-up of the global search.
#include <benchmark/benchmark.h>

#include <cmath>

#include "planning/finger_contacts/contact_optimizer.hpp"

namespace fc = pliant::finger_contacts;

static Eigen::Vector2d disc_normal(double t) { return -Eigen::Vector2d(std::cos(t), std::sin(t)); }

static void BM_Optimise(benchmark::State& s) {
  for (auto _ : s) benchmark::DoNotOptimize(fc::optimise_contacts(disc_normal, {0.5, 0.5}).cost);
}
static void BM_BruteForce1deg(benchmark::State& s) {
  for (auto _ : s) benchmark::DoNotOptimize(fc::brute_force_contacts(disc_normal, {0.5, 0.5}, {}, M_PI / 180).cost);
}
BENCHMARK(BM_Optimise)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BruteForce1deg)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
