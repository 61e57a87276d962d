# Tracker-to-entry registration of the needle bench (issue 14): the record (no Ceres, the
# tracker links it), the fit (Eigen + Ceres, no DDS) and the component.
pliant_add_library(pliant_needle_registration_record
  SOURCES registration_record.cpp
  DEPS pliant_needle_calibration_record)

pliant_add_library(pliant_needle_registration
  SOURCES registration_fit.cpp
  DEPS Ceres::ceres Eigen3::Eigen fmt::fmt)

pliant_add_gtest(needle_registration_test
  SOURCES test/registration_fit_test.cpp test/station_collector_test.cpp test/registration_record_test.cpp
  DEPS pliant_needle_registration pliant_needle_registration_record
  LABELS unit estimation needle
  TIMEOUT 60)

pliant_add_component(needle_registration
  SOURCES needle_registration_component.cpp
  DEPS pliant_needle_registration pliant_needle_registration_record)
