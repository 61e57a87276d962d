// The `cable_bench` executable (the component: cable_bench_component.cpp).
#include "hwsim/cable_bench/cable_bench_component.hpp"
#include "pliant/runtime/main.hpp"

int main(int argc, char** argv) {
  return pliant::runtime::run_component(
      argc, argv, "cable_bench",
      "Planar cable held by two velocity-commanded grippers, seen by an uncalibrated camera",
      [] { return pliant::hwsim::make_cable_bench(); });
}
