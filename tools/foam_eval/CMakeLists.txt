# foam_eval: the blind-FEM experiments of seed 002 (§4.1 sensing, 7 trials per pose; §5.2-5.3
# pose control) through `pliant launch`: calibration, sensing table beside the seed's Fig. 9
# figures, box plots and pose-control traces (pliant_plot PNG).
add_executable(foam_eval foam_eval.cpp)
target_compile_options(foam_eval PRIVATE ${PLIANT_WARNINGS})
target_link_libraries(foam_eval PRIVATE pliant_deployment_process pliant_plot pliant_cli pliant_material_fit fmt::fmt)
add_dependencies(foam_eval foam_press)
