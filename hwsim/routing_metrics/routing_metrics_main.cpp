// The `routing_metrics` executable and container module (the scorer: routing_metrics_component.cpp).
#include "hwsim/routing_metrics/routing_metrics_component.hpp"
#include "pliant/runtime/main.hpp"

PLIANT_REGISTER_COMPONENT_FACTORY(
    "routing_metrics",
    "Scores cable routing (contacts, sides, wraps, ACMI) against the bench's truth",
    [] { return pliant::hwsim::make_routing_metrics(); })
