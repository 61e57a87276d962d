# Interaction-matrix estimation for cable shape servoing (seed 001 ch. 4.3): pure library.
pliant_add_library(pliant_dlo_interaction
  SOURCES interaction_estimator.cpp rest_pairs.cpp synthetic_plant.cpp
  DEPS Eigen3::Eigen)

pliant_add_gtest(dlo_interaction_test
  SOURCES interaction_estimator_test.cpp
  DEPS pliant_dlo_interaction
  LABELS unit dlo
  TIMEOUT 60)

# DDS component (docs/dlo_shape_servo.md).
pliant_add_component(interaction_matrix
  SOURCES interaction_matrix_component.cpp
  DEPS pliant_dlo_conversions pliant_dlo_interaction)
