# pliant_cli: the `--flag value` reader of the evaluation tools and benchmarks (header only).
add_library(pliant_cli INTERFACE)
target_include_directories(pliant_cli INTERFACE ${CMAKE_SOURCE_DIR})
