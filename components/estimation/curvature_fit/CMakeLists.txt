# Curvature identification (seed 000 ch. VI): plane + circle fits and the multi-insertion
# calibration protocol. Pure library: Eigen + Ceres, no DDS.
pliant_add_library(pliant_curvature_fit
  SOURCES circle_fit.cpp calibration.cpp
  DEPS Ceres::ceres Eigen3::Eigen)

pliant_add_gtest(curvature_fit_test
  SOURCES test/circle_fit_test.cpp test/calibration_test.cpp
  DEPS pliant_curvature_fit
  LABELS unit estimation
  TIMEOUT 60)

# The identified curvature as a file (needle_calibration.xml -> needle_insertion.xml); no
# Ceres, so the filter and the controller link it cheaply.
pliant_add_library(pliant_needle_calibration_record
  SOURCES calibration_record.cpp)

pliant_add_gtest(calibration_record_test
  SOURCES test/calibration_record_test.cpp
  DEPS pliant_needle_calibration_record
  LABELS unit estimation
  TIMEOUT 30)

# ---- curvature_fit component (DDS wiring) ----
pliant_add_component(curvature_fit
  SOURCES curvature_fit_component.cpp
  DEPS pliant_curvature_fit pliant_needle_calibration_record)

pliant_add_gtest(curvature_fit_component_test
  SOURCES test/insertion_segmenter_test.cpp
  DEPS pliant_curvature_fit
  LABELS unit estimation
  TIMEOUT 60)
