# Pure 2-D mass-spring-damper library (no DDS): boundaries, ring meshes, Voigt and
# three-element element laws, implicit integrators. README.md.
pliant_add_library(pliant_mass_spring
  SOURCES boundary.cpp mesh.cpp network.cpp object.cpp
  DEPS Eigen3::Eigen)

pliant_add_gtest(mass_spring_test
  SOURCES mass_spring_test.cpp
  DEPS pliant_mass_spring
  LABELS unit internal_point
  TIMEOUT 120)

pliant_add_benchmark(mass_spring_bench
  SOURCES mass_spring_bench.cpp
  DEPS pliant_mass_spring)
