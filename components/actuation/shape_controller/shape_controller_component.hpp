#pragma once
// The shape_controller component (shape_controller_component.cpp), constructible in a test.
#include <memory>

#include "pliant/runtime/component.hpp"

namespace pliant::shape_controller {
std::unique_ptr<runtime::Component> make_shape_controller();
}  // namespace pliant::shape_controller
