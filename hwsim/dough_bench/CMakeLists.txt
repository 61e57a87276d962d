# Dough bench (seed 000 ch. II-IV): three-element dough disc + n two-link arms (pure physics
# library), the bench and scorer components. docs/dough.md.
pliant_add_library(pliant_dough_sim
  SOURCES dough_sim.cpp
  DEPS pliant_mass_spring pliant_planar_arm Eigen3::Eigen)

pliant_add_gtest(dough_sim_test
  SOURCES tests/dough_sim_test.cpp
  DEPS pliant_dough_sim
  LABELS unit dough
  TIMEOUT 60)

# Set 2 (the pick-and-place) in one process: dough_eval's figures and the test's goal.
pliant_add_library(pliant_dough_pick_place
  SOURCES dough_pick_place.cpp
  DEPS pliant_dough_sim pliant_shape_controller)

pliant_add_gtest(dough_pick_place_test
  SOURCES tests/dough_pick_place_test.cpp
  DEPS pliant_dough_pick_place
  LABELS unit dough
  TIMEOUT 60)

# Set 1 (the shape-control loop) in one process: dough_eval's loop and figures, the tests' goals.
pliant_add_library(pliant_dough_closed_loop
  SOURCES dough_closed_loop.cpp
  DEPS pliant_dough_sim pliant_shape_controller)

# The bundle's goals in process: area error against n, task 2 with and without Delta v (~12
# runs of 200 s sim, ~25 s wall): integration, not unit.
pliant_add_gtest(dough_closed_loop_test
  SOURCES tests/dough_closed_loop_test.cpp
  DEPS pliant_dough_closed_loop
  LABELS integration dough
  TIMEOUT 180)

# dough_bench: the physics at a fixed step on the deployment clock (clock master), encoders
# out, joint torques in, truth for the scorer.
pliant_add_component(dough_bench
  SOURCES dough_bench_component.cpp
  DEPS pliant_dough_sim pliant_cable_camera)

# dough_metrics: the scorer (reads truth/dough/shape).
pliant_add_component(dough_metrics
  SOURCES dough_metrics_component.cpp
  DEPS pliant_contact_planner pliant_shape_observer pliant_dough_sim)

# dough_eval: bench speed against real time, the closed loop of the seed's cases and their
# figures (PNG), in one process without DDS (by hand: build/bin/dough_eval; docs/dough.md).
add_executable(dough_eval tests/dough_eval.cpp)
target_compile_options(dough_eval PRIVATE ${PLIANT_WARNINGS})
target_link_libraries(dough_eval PRIVATE pliant_dough_closed_loop pliant_dough_pick_place pliant_dough_sim pliant_shape_controller pliant_plot pliant_deployment_process pliant_cli fmt::fmt)
