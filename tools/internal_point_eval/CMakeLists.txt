# internal_point_eval: runs the internal-point deployment for tasks 2-4 of seed 000 ch. V
# through `pliant launch`, prints the figures table and draws target paths and per-finger
# observer energies (pliant_plot PNG).
add_executable(internal_point_eval internal_point_eval.cpp)
target_compile_options(internal_point_eval PRIVATE ${PLIANT_WARNINGS})
target_link_libraries(internal_point_eval PRIVATE pliant_deployment_process pliant_soft_object_sim pliant_plot pliant_cli fmt::fmt)
target_compile_definitions(internal_point_eval PRIVATE "PLIANT_SOURCE_DIR_FALLBACK=\"${CMAKE_SOURCE_DIR}\"")
