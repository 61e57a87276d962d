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

# Every component type can run in a container: its module exports the entry pliant_container
# looks up (PLIANT_REGISTER_COMPONENT / _FACTORY in pliant/runtime/main.hpp). A type with a
# main() of its own builds and runs as a process, but its container member fails to load.
get_property(pliant_component_types GLOBAL PROPERTY PLIANT_COMPONENT_TYPES)
set(pliant_component_module_files "")
foreach(type IN LISTS pliant_component_types)
  list(APPEND pliant_component_module_files "$<TARGET_FILE:${type}_container_module>")
endforeach()
add_test(NAME every_component_module_has_a_container_entry
         COMMAND ${CMAKE_COMMAND} "-DMODULES=${pliant_component_module_files}"
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/check_component_modules.cmake)
set_tests_properties(every_component_module_has_a_container_entry PROPERTIES LABELS unit)
