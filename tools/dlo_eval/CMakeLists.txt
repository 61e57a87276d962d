# dlo_eval: evaluations of the cable shape-servoing bundle (docs/dlo_shape_servo.md): the
# Jacobian comparison (receding window vs Broyden), library-level loops on the cable model,
# the 20-target deployment runs through `pliant launch`, and the figure (pliant_plot PNG).
if(TARGET pliant_dual_gripper_bench AND TARGET pliant_cable_camera)
  add_executable(dlo_eval dlo_eval.cpp)
  target_compile_options(dlo_eval PRIVATE ${PLIANT_WARNINGS})
  target_link_libraries(dlo_eval PRIVATE pliant_deployment_process pliant_dlo_shape_servo pliant_dual_gripper_bench pliant_cable_camera
                        pliant_plot fmt::fmt)
  target_compile_definitions(dlo_eval PRIVATE "PLIANT_SOURCE_DIR_FALLBACK=\"${CMAKE_SOURCE_DIR}\"")
  set_target_properties(dlo_eval PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
endif()
