# camera_contours: cable centreline from camera frames (seed 001 §4.5.2, Fig. 5.15/5.19).
find_package(OpenCV REQUIRED COMPONENTS core imgproc ximgproc videoio)

pliant_add_library(pliant_camera_contours
  SOURCES contour_extractor.cpp
  DEPS opencv_core opencv_imgproc fmt::fmt)

# Tests render frames with the cable bench's camera (test-only dependency on hwsim).
pliant_add_gtest(camera_contours_test
  SOURCES tests/contour_extractor_test.cpp
  DEPS pliant_camera_contours pliant_cable_camera pliant_dual_gripper_bench opencv_ximgproc
  LABELS unit cable TIMEOUT 300)

pliant_add_benchmark(camera_contours_bench
  SOURCES tests/contour_extractor_bench.cpp
  DEPS pliant_camera_contours pliant_cable_camera pliant_dual_gripper_bench)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/camera_contours_component.cpp)
  pliant_add_component(camera_contours
    SOURCES camera_contours_component.cpp
    DEPS pliant_camera_contours opencv_videoio)
endif()
