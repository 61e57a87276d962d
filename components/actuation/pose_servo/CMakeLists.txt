# Pose servo on one pose of the estimated mesh (seed 002 eqs. 10-11): pure library (Eigen, no DDS).
pliant_add_library(pliant_pose_servo
  SOURCES pose_servo.cpp
  DEPS Eigen3::Eigen)

pliant_add_gtest(pose_servo_test
  SOURCES test/pose_servo_test.cpp
  DEPS pliant_pose_servo
  LABELS unit blind_fem
  TIMEOUT 30)

# ---- pose_servo component (DDS wiring) ----
pliant_add_component(pose_servo
  SOURCES pose_servo_component.cpp
  DEPS pliant_pose_servo)
