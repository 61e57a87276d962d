# pliant_cable_model: planar elastica between two grippers (pure Eigen).
pliant_add_library(pliant_cable_model
  SOURCES planar_cable.cpp planar_cable_contact.cpp
  DEPS Eigen3::Eigen fmt::fmt)

pliant_add_gtest(cable_model_test
  SOURCES planar_cable_test.cpp planar_cable_contact_test.cpp
  DEPS pliant_cable_model
  LABELS unit cable)

pliant_add_benchmark(cable_model_bench
  SOURCES planar_cable_bench.cpp
  DEPS pliant_cable_model)
