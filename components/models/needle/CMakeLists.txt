pliant_add_library(pliant_needle_model
  SOURCES needle_model.cpp
  DEPS Eigen3::Eigen)

pliant_add_gtest(needle_model_test
  SOURCES needle_model_test.cpp
  DEPS pliant_needle_model
  LABELS unit needle)

pliant_add_benchmark(needle_model_bench
  SOURCES needle_model_bench.cpp
  DEPS pliant_needle_model)
