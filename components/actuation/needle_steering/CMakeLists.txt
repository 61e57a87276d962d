# Pure algorithm library (no DDS): the steering law and the batch evaluator.
pliant_add_library(pliant_needle_steering
  SOURCES steering_law.cpp batch_eval.cpp
  DEPS pliant_needle_model Eigen3::Eigen)

add_executable(needle_batch_eval batch_eval_main.cpp)
target_compile_options(needle_batch_eval PRIVATE ${PLIANT_WARNINGS})
target_link_libraries(needle_batch_eval PRIVATE pliant_needle_steering)

pliant_add_gtest(needle_steering_test
  SOURCES steering_law_test.cpp batch_eval_test.cpp
  DEPS pliant_needle_steering
  LABELS unit needle
  TIMEOUT 300)

pliant_add_benchmark(needle_steering_bench
  SOURCES steering_law_bench.cpp
  DEPS pliant_needle_steering)

# DDS component: binds the law to ports and parameters (docs/needle_insertion.md).
pliant_add_component(needle_steering
  SOURCES needle_steering_component.cpp
  DEPS pliant_needle_steering pliant_needle_calibration_record)
