// The `cable_routing` executable and container module (the component: cable_routing_component.cpp).
#include "planning/cable_routing/cable_routing_component.hpp"
#include "pliant/runtime/main.hpp"

PLIANT_REGISTER_COMPONENT_FACTORY(
    "cable_routing",
    "Cable routing planner (seed 001 ch. 6): per contact OMPL position planning, reach and wrap rotations, release + pull",
    [] { return pliant::planning::routing::make_cable_routing(); })
