# routing_metrics: the scorer of the cable-routing task (reads truth/routing/state; only
# scorers do). docs/cable_routing.md "Result".
pliant_add_library(pliant_routing_score
  SOURCES routing_score.cpp
  DEPS fmt::fmt)

pliant_add_gtest(routing_score_test
  SOURCES routing_score_test.cpp
  DEPS pliant_routing_score
  LABELS unit routing
  TIMEOUT 30)

pliant_add_library(pliant_routing_metrics_component
  SOURCES routing_metrics_component.cpp
  DEPS pliant_runtime pliant_routing_score pliant_cable_routing)
pliant_add_component(routing_metrics
  SOURCES routing_metrics_main.cpp
  DEPS pliant_routing_metrics_component)

# The scorer in one process (domain 74): truth, status and plan injected, the result read back.
pliant_add_gtest(routing_metrics_component_test
  SOURCES routing_metrics_component_test.cpp
  DEPS pliant_routing_metrics_component pliant_runtime_testing
  LABELS unit routing
  TIMEOUT 60)
