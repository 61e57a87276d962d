# Optimal finger contacts (seed 000 ch. V, eqs. 5.3-5.6): pure library + thin component.
pliant_add_library(pliant_finger_contacts
  SOURCES contact_optimizer.cpp target_model.cpp
  DEPS pliant_mass_spring Eigen3::Eigen)

pliant_add_gtest(finger_contacts_test
  SOURCES contact_optimizer_test.cpp
  DEPS pliant_finger_contacts
  LABELS unit internal_point
  TIMEOUT 300)

pliant_add_benchmark(finger_contacts_bench
  SOURCES contact_optimizer_bench.cpp
  DEPS pliant_finger_contacts)

# DDS component: plans once at configure, publishes latched (docs/internal_point.md).
pliant_add_component(finger_contacts
  SOURCES finger_contacts_component.cpp
  DEPS pliant_finger_contacts)
