#pragma once
// The `cable_routing` component (cable_routing_component.cpp; README.md). A factory so the
// executable and in-process tests construct the same class.
#include <memory>

#include "pliant/runtime/component.hpp"

namespace pliant::planning::routing {

std::unique_ptr<runtime::Component> make_cable_routing();

}  // namespace pliant::planning::routing
