# FEM deformation estimator (seed 002 §2-3): co-rotational linear tetrahedral FEM, implicit
# backward Euler, force spreading, pose extraction (eqs. 6-9). Pure library: Eigen, no DDS.
pliant_add_library(pliant_fem_deformation
  SOURCES corotational_fem.cpp pose_extraction.cpp rigid_grasp.cpp
  DEPS pliant_fem_mesh Eigen3::Eigen)
# CHOLMOD (SuiteSparse, already a Ceres dependency) for the step's factorisation: its solves are
# ~2x Eigen's SimplicialLDLT's on the block mesh (fewer fill-ins). Without it, Eigen's.
find_path(PLIANT_CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse)
find_library(PLIANT_CHOLMOD_LIBRARY cholmod)
if(PLIANT_CHOLMOD_INCLUDE_DIR AND PLIANT_CHOLMOD_LIBRARY)
  target_compile_definitions(pliant_fem_deformation PUBLIC PLIANT_FEM_USE_CHOLMOD)
  target_include_directories(pliant_fem_deformation SYSTEM PUBLIC ${PLIANT_CHOLMOD_INCLUDE_DIR})
  target_link_libraries(pliant_fem_deformation PUBLIC ${PLIANT_CHOLMOD_LIBRARY})
endif()

pliant_add_gtest(fem_deformation_test
  SOURCES test/corotational_fem_test.cpp test/pose_extraction_test.cpp test/rigid_grasp_test.cpp
  DEPS pliant_fem_deformation
  LABELS unit blind_fem
  TIMEOUT 60)

pliant_add_benchmark(fem_deformation_bench
  SOURCES fem_deformation_bench.cpp
  DEPS pliant_fem_deformation)

# ---- fem_deformation component (DDS wiring); the class is a library for the in-process test ----
pliant_add_library(pliant_fem_deformation_component
  SOURCES fem_deformation_component.cpp
  DEPS pliant_runtime pliant_fem_deformation)
pliant_add_component(fem_deformation
  SOURCES fem_deformation_main.cpp
  DEPS pliant_fem_deformation_component)

pliant_add_gtest(fem_deformation_component_test
  SOURCES test/fem_deformation_component_test.cpp
  DEPS pliant_fem_deformation_component pliant_runtime_testing
  LABELS unit blind_fem
  TIMEOUT 60)
