#pragma once
// The `shape_servo` component (shape_servo_component.cpp; ports, parameters and behaviour:
// README.md section 1). Exposed as a factory so that the executable (shape_servo_main.cpp) and
// in-process tests (pliant/runtime/testing.hpp) construct the same class.
#include <memory>

#include "pliant/runtime/component.hpp"

namespace pliant::actuation {

/// A new shape servo component (call under the runner's or the test harness's construction).
std::unique_ptr<runtime::Component> make_shape_servo();

}  // namespace pliant::actuation
