# Pose servo on one pose of the estimated mesh (seed 002 eqs. 10-11): pure library (Eigen, no DDS).
pliant_add_library(pliant_pose_servo
  SOURCES pose_servo.cpp
  DEPS Eigen3::Eigen)

pliant_add_gtest(pose_servo_test
  SOURCES test/pose_servo_test.cpp
  DEPS pliant_pose_servo
  LABELS unit blind_fem
  TIMEOUT 30)

# ---- pose_servo component (DDS wiring); the class is a library for the in-process test ----
pliant_add_library(pliant_pose_servo_component
  SOURCES pose_servo_component.cpp
  DEPS pliant_runtime pliant_pose_servo)
pliant_add_component(pose_servo
  SOURCES pose_servo_main.cpp
  DEPS pliant_pose_servo_component)

pliant_add_gtest(pose_servo_component_test
  SOURCES test/pose_servo_component_test.cpp
  DEPS pliant_pose_servo_component pliant_runtime_testing
  LABELS unit blind_fem
  TIMEOUT 60)
