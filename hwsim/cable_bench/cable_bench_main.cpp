// The `cable_bench` executable and container module (the component: cable_bench_component.cpp).
#include "hwsim/cable_bench/cable_bench_component.hpp"
#include "pliant/runtime/main.hpp"

PLIANT_REGISTER_COMPONENT_FACTORY(
    "cable_bench",
    "Planar cable held by two velocity-commanded grippers, seen by an uncalibrated camera",
    [] { return pliant::hwsim::make_cable_bench(); })
