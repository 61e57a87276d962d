# Per-finger PI control with passivity observer / controller (seed 000 ch. V): pure library
# + thin component. README.md.
pliant_add_library(pliant_finger_control
  SOURCES passivity.cpp finger_pi.cpp
  DEPS Eigen3::Eigen)

pliant_add_gtest(finger_control_test
  SOURCES finger_control_test.cpp
  DEPS pliant_finger_control
  LABELS unit internal_point
  TIMEOUT 120)

# DDS component (docs/internal_point.md).
pliant_add_component(finger_control
  SOURCES finger_control_component.cpp
  DEPS pliant_finger_control pliant_mass_spring)
