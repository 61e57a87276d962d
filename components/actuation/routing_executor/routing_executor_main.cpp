// The `routing_executor` executable and container module (the component: routing_executor_component.cpp).
#include "actuation/routing_executor/routing_executor_component.hpp"
#include "pliant/runtime/main.hpp"

PLIANT_REGISTER_COMPONENT_FACTORY(
    "routing_executor",
    "Executes cable-routing primitives with gripper M (F fixed), verifies each contact in the view, re-plans",
    [] { return pliant::actuation::make_routing_executor(); })
