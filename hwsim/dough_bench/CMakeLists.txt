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
