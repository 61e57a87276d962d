#pragma once
// The `routing_executor` component (routing_executor_component.cpp; ports, parameters and
// behaviour: README.md). A factory, so that the executable (routing_executor_main.cpp) and the
// in-process tests (pliant/runtime/testing.hpp) construct the same class.
#include <memory>

#include "pliant/runtime/component.hpp"

namespace pliant::actuation {

/// A new routing executor component (call under the runner's or the test harness's construction).
std::unique_ptr<runtime::Component> make_routing_executor();

}  // namespace pliant::actuation
