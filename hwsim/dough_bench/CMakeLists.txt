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

# dough_bench: the physics at a fixed step on the deployment clock (clock master), encoders
# out, joint torques in, truth for the scorer.
pliant_add_component(dough_bench
  SOURCES dough_bench_component.cpp
  DEPS pliant_dough_sim)

# dough_metrics: the scorer (reads truth/dough/shape).
pliant_add_component(dough_metrics
  SOURCES dough_metrics_component.cpp
  DEPS pliant_contact_planner)
