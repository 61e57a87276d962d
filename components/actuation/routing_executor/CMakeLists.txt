# Cable-routing executor (seed 001 ch. 6; docs/cable_routing.md): pure library (no DDS) and
# the thin component. README.md: ports, parameters, behaviour.
pliant_add_library(pliant_routing_executor
  SOURCES routing_executor.cpp
  DEPS fmt::fmt)

pliant_add_gtest(routing_executor_test
  SOURCES routing_executor_test.cpp
  DEPS pliant_routing_executor
  LABELS unit routing
  TIMEOUT 30)

# The task adapter (routing_task.cpp) uses the planner library's task parser and random draw.
pliant_add_library(pliant_routing_executor_component
  SOURCES routing_executor_component.cpp routing_task.cpp
  DEPS pliant_runtime pliant_routing_executor pliant_cable_routing)
pliant_add_component(routing_executor
  SOURCES routing_executor_main.cpp
  DEPS pliant_routing_executor_component)

# The component in one process (domain 74, topics under the harness's own prefix).
pliant_add_gtest(routing_executor_component_test
  SOURCES routing_executor_component_test.cpp
  DEPS pliant_routing_executor_component pliant_runtime_testing
  LABELS unit routing
  TIMEOUT 60)
