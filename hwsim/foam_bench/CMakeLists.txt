# ---- foam bench (seed 002): truth foam FEM, 7-DOF arm, ATI Net F/T emulator, wrist IMU ----
# pliant_foam_truth: neo-Hookean + viscous branch on a fine tet mesh (pure model, no DDS).
pliant_add_library(pliant_foam_truth
  SOURCES foam_truth.cpp
  DEPS pliant_fem_mesh Eigen3::Eigen)

pliant_add_gtest(test_foam_truth
  SOURCES tests/test_foam_truth.cpp
  DEPS pliant_foam_truth
  LABELS unit blind_fem TIMEOUT 60)
