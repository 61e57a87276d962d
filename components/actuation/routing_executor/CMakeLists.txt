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
