# routing_eval: the cable-routing bundle's evaluation (docs/cable_routing.md): the 8 scenarios
# and N random ones through `pliant launch`, the table, the figures (pliant_plot PNG).
add_executable(routing_eval routing_eval.cpp)
target_compile_options(routing_eval PRIVATE ${PLIANT_WARNINGS})
target_link_libraries(routing_eval PRIVATE pliant_deployment_process pliant_cli pliant_plot pliant_routing_task fmt::fmt)
target_compile_definitions(routing_eval PRIVATE "PLIANT_SOURCE_DIR_FALLBACK=\"${CMAKE_SOURCE_DIR}\"")
set_target_properties(routing_eval PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
