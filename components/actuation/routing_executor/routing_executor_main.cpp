// The `routing_executor` executable (the component: routing_executor_component.cpp).
#include "actuation/routing_executor/routing_executor_component.hpp"
#include "pliant/runtime/main.hpp"

int main(int argc, char** argv) {
  return pliant::runtime::run_component(
      argc, argv, "routing_executor",
      "Executes cable-routing primitives with gripper M (F fixed), verifies each contact in the view, re-plans",
      [] { return pliant::actuation::make_routing_executor(); });
}
