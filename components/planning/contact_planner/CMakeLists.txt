# Contact planner (seed 000 ch. III): target curves and foot-point contact parameters (pure
# library) + the component that publishes them latched. docs/dough.md.
pliant_add_library(pliant_contact_planner
  SOURCES target_curve.cpp
  DEPS Eigen3::Eigen)

pliant_add_gtest(contact_planner_test
  SOURCES contact_planner_test.cpp
  DEPS pliant_contact_planner
  LABELS unit dough
  TIMEOUT 60)

pliant_add_component(contact_planner
  SOURCES contact_planner_component.cpp
  DEPS pliant_contact_planner pliant_planar_arm)
