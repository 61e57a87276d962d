# Soft-object bench (seed 000 ch. V): pure physics library, bench + metrics components,
# unit tests and the internal-point integration test (tests/CMakeLists.txt). README.md.
pliant_add_library(pliant_soft_object_sim
  SOURCES soft_object_sim.cpp
  DEPS pliant_mass_spring Eigen3::Eigen)

pliant_add_gtest(test_soft_object_closed_loop
  SOURCES tests/test_soft_object_closed_loop.cpp
  DEPS pliant_soft_object_sim pliant_finger_contacts pliant_finger_control
  LABELS unit internal_point
  TIMEOUT 120)

# soft_object_bench: the physics at a fixed step on the deployment clock (clock master).
pliant_add_component(soft_object_bench
  SOURCES soft_object_bench_component.cpp
  DEPS pliant_soft_object_sim)

# soft_object_metrics: scores the internal-point task from truth and the controller status.
pliant_add_component(soft_object_metrics
  SOURCES soft_object_metrics_component.cpp
  DEPS pliant_soft_object_sim Eigen3::Eigen)

# The internal-point integration test (launches deployments/internal_point.xml) is defined
# in tests/integration/CMakeLists.txt with the other bundles'.
