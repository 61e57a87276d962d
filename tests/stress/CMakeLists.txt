# Stress tests: built with the tests, NOT registered with ctest (each takes minutes and
# exists to measure a rate, not to pass/fail the suite). Run by hand; tests/README.md.

# respawn_stress: SIGKILL and respawn a reliable component N times under `pliant launch` and
# check that every incarnation is reached by its peers over the chosen transports.
add_executable(respawn_stress ${CMAKE_CURRENT_LIST_DIR}/respawn_stress.cpp)
target_compile_options(respawn_stress PRIVATE ${PLIANT_WARNINGS})
target_link_libraries(respawn_stress PRIVATE pliant_runtime pliant_test_idl pliant_deployment_process)
set_target_properties(respawn_stress PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
add_dependencies(respawn_stress pliant test_relay)
