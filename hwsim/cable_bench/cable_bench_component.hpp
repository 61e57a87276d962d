#pragma once
// The `cable_bench` component (cable_bench_component.cpp; ports, parameters, model:
// README.md, docs/cable_bench.md). A factory so that the executable (cable_bench_main.cpp) and
// in-process tests (pliant/runtime/testing.hpp) construct the same class.
#include <memory>

#include "pliant/runtime/component.hpp"

namespace pliant::hwsim {

/// A new cable bench component (call under the runner's or the test harness's construction).
std::unique_ptr<runtime::Component> make_cable_bench();

}  // namespace pliant::hwsim
