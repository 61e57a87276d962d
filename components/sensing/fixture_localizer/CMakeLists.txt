# fixture_localizer: pins, cable and contacts from the routing bench's camera (seed 001 §6.8,
# issue 16). The cable goes through the camera_contours pipeline (its library, not a copy).
find_package(OpenCV REQUIRED COMPONENTS core imgproc calib3d aruco)

pliant_add_library(pliant_fixture_localizer
  SOURCES fixture_localizer.cpp
  DEPS pliant_camera_contours opencv_core opencv_imgproc opencv_calib3d opencv_aruco fmt::fmt)

# Tests render frames with the cable bench's camera (test-only dependency on hwsim).
pliant_add_gtest(fixture_localizer_test
  SOURCES tests/fixture_localizer_test.cpp
  DEPS pliant_fixture_localizer pliant_cable_camera
  LABELS unit cable routing TIMEOUT 120)

pliant_add_benchmark(fixture_localizer_bench
  SOURCES tests/fixture_localizer_bench.cpp
  DEPS pliant_fixture_localizer pliant_cable_camera)

# ---- component (DDS wiring); the class is a library for the in-process test ----
pliant_add_library(pliant_fixture_localizer_component
  SOURCES fixture_localizer_component.cpp
  DEPS pliant_runtime pliant_fixture_localizer)
pliant_add_component(fixture_localizer
  SOURCES fixture_localizer_main.cpp
  DEPS pliant_fixture_localizer_component)

pliant_add_gtest(fixture_localizer_component_test
  SOURCES tests/fixture_localizer_component_test.cpp
  DEPS pliant_fixture_localizer_component pliant_runtime_testing pliant_cable_camera
  LABELS unit cable routing TIMEOUT 60)
