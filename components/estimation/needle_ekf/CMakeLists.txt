# Needle EKF: the filter as a pure library (Eigen only, no DDS).
pliant_add_library(pliant_needle_ekf
  SOURCES ekf.cpp chi_square.cpp
  DEPS pliant_needle_model Eigen3::Eigen)

pliant_add_gtest(needle_ekf_test
  SOURCES ekf_test.cpp malloc_counter.cpp
  DEPS pliant_needle_ekf
  LABELS unit estimation
  TIMEOUT 60)

pliant_add_benchmark(needle_ekf_bench
  SOURCES ekf_bench.cpp
  DEPS pliant_needle_ekf)

# ---- needle_ekf component (DDS wiring) ----
pliant_add_component(needle_ekf
  SOURCES needle_ekf_component.cpp
  DEPS pliant_needle_ekf pliant_needle_calibration_record)

pliant_add_gtest(needle_ekf_component_test
  SOURCES ekf_component_test.cpp
  DEPS pliant_needle_ekf
  LABELS unit estimation
  TIMEOUT 30)
