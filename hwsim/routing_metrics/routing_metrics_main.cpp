// The `routing_metrics` executable (the scorer: routing_metrics_component.cpp).
#include "hwsim/routing_metrics/routing_metrics_component.hpp"
#include "pliant/runtime/main.hpp"

int main(int argc, char** argv) {
  return pliant::runtime::run_component(
      argc, argv, "routing_metrics", "Scores cable routing (contacts, sides, wraps, ACMI) against the bench's truth",
      [] { return pliant::hwsim::make_routing_metrics(); });
}
