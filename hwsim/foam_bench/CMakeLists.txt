# ---- foam bench (seed 002): truth foam FEM, 7-DOF arm, ATI Net F/T emulator, wrist IMU ----
# pliant_foam_truth: neo-Hookean + viscous branch on a fine tet mesh (pure model, no DDS).
pliant_add_library(pliant_foam_truth
  SOURCES foam_truth.cpp
  DEPS pliant_fem_mesh Eigen3::Eigen)

# The compression press (seed 002 §4: cube to 36 mm, release to 4 mm, 44 mm) on the truth's law,
# and `foam_press`, its instrument export (CSV curve; the cube's truth only to --truth-out).
pliant_add_library(pliant_foam_press
  SOURCES foam_press.cpp
  DEPS pliant_foam_truth)

pliant_add_gtest(test_foam_truth
  SOURCES tests/test_foam_truth.cpp
  DEPS pliant_foam_truth pliant_foam_press
  LABELS unit blind_fem TIMEOUT 60)
add_executable(foam_press foam_press_main.cpp)
target_compile_options(foam_press PRIVATE ${PLIANT_WARNINGS})
target_link_libraries(foam_press PRIVATE pliant_foam_press pliant_cli)

# The arm: KUKA LWR 4+ kinematics under an EE twist interface (pure model).
pliant_add_library(pliant_lwr_arm
  SOURCES lwr_arm.cpp
  DEPS Eigen3::Eigen)

pliant_add_gtest(test_lwr_arm
  SOURCES tests/test_lwr_arm.cpp
  DEPS pliant_lwr_arm
  LABELS unit blind_fem TIMEOUT 30)

# The ATI Net F/T emulator (RDT on UDP, calibration on TCP), tested against the real client.
pliant_add_library(pliant_netft_emulator
  SOURCES netft_emulator.cpp
  DEPS pliant_netft Eigen3::Eigen Threads::Threads)

pliant_add_gtest(test_netft_emulator
  SOURCES tests/test_netft_emulator.cpp
  DEPS pliant_netft_emulator pliant_netft_client
  LABELS unit blind_fem TIMEOUT 30)

# foam_bench: the rig in one process (truth FEM, arm, hand payload, Net F/T emulator, IMU).
pliant_add_component(foam_bench
  SOURCES foam_bench_component.cpp
  DEPS pliant_foam_truth pliant_lwr_arm pliant_netft_emulator pliant::idl)

# foam_motion: the scripted calibration swing / grasp / excitation of the force-observer test.
pliant_add_component(foam_motion
  SOURCES foam_motion_component.cpp
  DEPS pliant::idl Eigen3::Eigen)

# foam_force_metrics: scorer, contact-force error of the observer against truth/foam/*.
pliant_add_component(foam_force_metrics
  SOURCES foam_force_metrics_component.cpp
  DEPS pliant::idl Eigen3::Eigen)

# foam_sensing_metrics: scorer, the estimator's pose against the truth mesh's grasp centroid.
pliant_add_component(foam_sensing_metrics
  SOURCES foam_sensing_metrics_component.cpp
  DEPS pliant::idl pliant_fem_mesh Eigen3::Eigen)

# foam_calibration_metrics: scorer, the fitted E against the bench's drawn modulus.
pliant_add_component(foam_calibration_metrics
  SOURCES foam_calibration_metrics_component.cpp
  DEPS pliant::idl)

# foam_pose_metrics: scorer, the pose control's true grasp pose against its target.
pliant_add_component(foam_pose_metrics
  SOURCES foam_pose_metrics_component.cpp
  DEPS pliant::idl Eigen3::Eigen)
