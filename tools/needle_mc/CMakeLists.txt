# pliant_needle_closed_loop: one needle insertion simulated in-process over the bench,
# tracker, EKF and steering libraries (no DDS); needle_mc runs it over many seeds.
pliant_add_library(pliant_needle_closed_loop
  SOURCES closed_loop.cpp
  DEPS pliant_needle_steering pliant_needle_ekf pliant_needle_tissue pliant_aurora_emulator pliant_ndi)

add_executable(needle_mc needle_mc.cpp)
target_compile_options(needle_mc PRIVATE ${PLIANT_WARNINGS})
target_link_libraries(needle_mc PRIVATE pliant_needle_closed_loop)

pliant_add_gtest(needle_closed_loop_test
  SOURCES closed_loop_test.cpp
  DEPS pliant_needle_closed_loop
  LABELS unit needle
  TIMEOUT 120)

pliant_add_benchmark(needle_closed_loop_bench
  SOURCES closed_loop_bench.cpp
  DEPS pliant_needle_closed_loop)
