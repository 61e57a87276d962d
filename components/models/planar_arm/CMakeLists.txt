# Planar two-link arm: kinematics and dynamics (pure Eigen, no DDS), shared by the dough bench
# and the shape controller (docs/dough.md).
pliant_add_library(pliant_planar_arm
  SOURCES two_link_arm.cpp
  DEPS Eigen3::Eigen)

pliant_add_gtest(planar_arm_test
  SOURCES two_link_arm_test.cpp
  DEPS pliant_planar_arm
  LABELS unit dough
  TIMEOUT 60)
