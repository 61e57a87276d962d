# Tests. Each folder joins the build once it has a CMakeLists.txt.
add_subdirectory(support)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/unit/CMakeLists.txt)
  add_subdirectory(unit)
endif()

# Test components and their IDL (lead).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/components/CMakeLists.txt)
  add_subdirectory(components)
endif()

# Multi-process integration tests.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/integration/CMakeLists.txt)
  add_subdirectory(integration)
endif()

# Another DDS vendor (Cyclone DDS) on pliant's IDL and a running deployment.
add_subdirectory(interop)
# MCAP recordings read by Foxglove's npm libraries (tests/interop/foxglove/README.md).
add_subdirectory(interop/foxglove)

# Stress tests: built, not in the ctest suite (run by hand, tests/README.md).
add_subdirectory(stress)

# Benchmarks (not part of the pass/fail suite).
if(PLIANT_BUILD_BENCHMARKS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
