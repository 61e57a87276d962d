# ---- cable bench (seed 001): planar cable between two grippers + overhead camera ----

# pliant_cable_camera: synthetic uncalibrated camera rendering the cable (pure OpenCV).
pliant_add_library(pliant_cable_camera
  SOURCES cable_camera.cpp frame_faults.cpp
  DEPS Eigen3::Eigen opencv_core opencv_imgproc opencv_aruco fmt::fmt)

# pliant_dual_gripper_bench: grippers + cable physics + random targets (pure).
pliant_add_library(pliant_dual_gripper_bench
  SOURCES dual_gripper_bench.cpp
  DEPS pliant_cable_model)

pliant_add_gtest(test_cable_bench
  SOURCES tests/test_cable_camera.cpp tests/test_cable_camera_frames.cpp tests/test_dual_gripper_bench.cpp
          tests/test_routing_camera.cpp
  DEPS pliant_cable_camera pliant_dual_gripper_bench
  LABELS unit cable TIMEOUT 120)

# The garbage frames against the pipeline's extractor (test-only dependency on sensing).
pliant_add_gtest(test_cable_bench_faults
  SOURCES tests/test_frame_faults.cpp
  DEPS pliant_cable_camera pliant_dual_gripper_bench pliant_camera_contours
  LABELS unit cable TIMEOUT 120)

pliant_add_benchmark(cable_camera_bench
  SOURCES tests/cable_camera_bench.cpp
  DEPS pliant_cable_camera pliant_dual_gripper_bench)

# cable_bench: the bench component (sim clock master, camera frames, grippers, truth). The
# class is a library so that the in-process test constructs the component the executable runs.
pliant_add_library(pliant_cable_bench_component
  SOURCES cable_bench_component.cpp
  DEPS pliant_runtime pliant_cable_camera pliant_dual_gripper_bench pliant_routing_task)
pliant_add_component(cable_bench
  SOURCES cable_bench_main.cpp
  DEPS pliant_cable_bench_component)

# The component in one process: frame period, the target photograph, lighting drift, truth.
pliant_add_gtest(cable_bench_component_test
  SOURCES tests/cable_bench_component_test.cpp tests/cable_bench_routing_test.cpp
  DEPS pliant_cable_bench_component pliant_runtime_testing opencv_aruco
  LABELS unit cable TIMEOUT 120)

# dlo_metrics: the scorer of the cable shape-servoing task (reads truth/*), beside the other
# scorers in hwsim/ (issue 14: only scorers read truth).
pliant_add_component(dlo_metrics
  SOURCES dlo_metrics_component.cpp
  DEPS pliant_dlo_conversions)
