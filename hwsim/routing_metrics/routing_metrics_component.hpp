#pragma once
// The `routing_metrics` scorer (routing_metrics_component.cpp: what it reads and publishes). A
// factory, so that the executable (routing_metrics_main.cpp) and the in-process test construct
// the same class.
#include <memory>

#include "pliant/runtime/component.hpp"

namespace pliant::hwsim {

std::unique_ptr<runtime::Component> make_routing_metrics();

}  // namespace pliant::hwsim
