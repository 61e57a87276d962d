// The `cable_routing` executable (the component: cable_routing_component.cpp).
#include "planning/cable_routing/cable_routing_component.hpp"
#include "pliant/runtime/main.hpp"

int main(int argc, char** argv) {
  return pliant::runtime::run_component(
      argc, argv, "cable_routing",
      "Cable routing planner (seed 001 ch. 6): per contact OMPL position planning, reach and wrap rotations, release + pull",
      [] { return pliant::planning::routing::make_cable_routing(); });
}
