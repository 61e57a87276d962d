# Foam material identification (issue 15): Ceres fit of E (and optionally nu) of the
# estimator's co-rotational FEM from probing data (grasp displacements vs contact forces).
# Pure library: Eigen + Ceres, no DDS.
pliant_add_library(pliant_material_fit
  SOURCES material_fit.cpp press_fit.cpp
  DEPS pliant_fem_deformation Ceres::ceres Eigen3::Eigen)

pliant_add_gtest(material_fit_test
  SOURCES test/material_fit_test.cpp test/probe_collector_test.cpp test/press_fit_test.cpp
  DEPS pliant_material_fit
  LABELS unit blind_fem
  TIMEOUT 60)

# ---- material_fit component (DDS wiring) ----
pliant_add_component(material_fit
  SOURCES material_fit_component.cpp
  DEPS pliant_material_fit)
