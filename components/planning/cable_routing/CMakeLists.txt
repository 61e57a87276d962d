# Cable routing planner (seed 001 ch. 6): the task, the planner's taut-cable model, ACMI, the
# homotopy check and the per-contact planner (OMPL RRT-Connect in SE(2)) as a pure library,
# and the thin component that turns a RoutingView into a RoutingPlan. README.md here.
# OMPL's config appends Boost libraries by their .so development links, which the runtime
# packages do not install; libompl.so carries its own dependencies: link it alone.
list(GET OMPL_LIBRARIES 0 PLIANT_OMPL_LIBRARY)
# The task, the taut-cable geometry, the planner's rules (routing_geometry: validity, the search of
# primitives, check_nominal) and the random layouts: pure geometry (no OMPL), shared with
# the cable bench (its random layouts) and routing_eval.
pliant_add_library(pliant_routing_task
  SOURCES task.cpp cable_geometry.cpp routing_geometry.cpp layout.cpp
  DEPS Eigen3::Eigen fmt::fmt)
pliant_add_library(pliant_cable_routing
  SOURCES routing_planner.cpp
  DEPS pliant_routing_task Eigen3::Eigen fmt::fmt ${PLIANT_OMPL_LIBRARY})
target_include_directories(pliant_cable_routing SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS})

pliant_add_gtest(cable_routing_test
  SOURCES test/cable_routing_test.cpp
  DEPS pliant_cable_routing
  LABELS unit cable_routing
  TIMEOUT 60)

# p50/p95 of OMPL planning time per contact over random layouts (not part of the suite).
pliant_add_benchmark(cable_routing_bench
  SOURCES test/cable_routing_bench.cpp
  DEPS pliant_cable_routing)

# ---- cable_routing component (DDS wiring); the class is a library for the in-process test ----
pliant_add_library(pliant_cable_routing_component
  SOURCES cable_routing_component.cpp
  DEPS pliant_runtime pliant_cable_routing)
pliant_add_component(cable_routing
  SOURCES cable_routing_main.cpp
  DEPS pliant_cable_routing_component)

pliant_add_gtest(cable_routing_component_test
  SOURCES test/cable_routing_component_test.cpp
  DEPS pliant_cable_routing_component pliant_runtime_testing
  LABELS unit cable_routing
  TIMEOUT 60)

# One plan offline, primitive by primitive (diagnosis; not part of the suite).
pliant_add_benchmark(cable_routing_plan
  SOURCES test/cable_routing_plan.cpp
  DEPS pliant_cable_routing)
