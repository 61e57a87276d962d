# Dual-arm cable shape servo (seed 001 ch. 4.3-4.4): pure library (Eigen, no DDS).
pliant_add_library(pliant_dlo_shape_servo
  SOURCES servo_law.cpp servo_orchestrator.cpp loop_sim.cpp
  DEPS pliant_dlo_shape_features pliant_dlo_interaction Eigen3::Eigen fmt::fmt)

pliant_add_gtest(dlo_shape_servo_test
  SOURCES servo_law_test.cpp
  DEPS pliant_dlo_shape_servo
  LABELS unit dlo
  TIMEOUT 120)

pliant_add_gtest(shape_servo_orchestrator_test
  SOURCES servo_orchestrator_test.cpp
  DEPS pliant_dlo_shape_servo
  LABELS unit dlo
  TIMEOUT 60)

# Library-level closed-loop evaluation on the synthetic plant (README.md section 6).
add_executable(dlo_loop_eval loop_eval_main.cpp)
target_compile_options(dlo_loop_eval PRIVATE ${PLIANT_WARNINGS})
target_link_libraries(dlo_loop_eval PRIVATE pliant_dlo_shape_servo)

# DDS components (docs/dlo_shape_servo.md). The shape servo's class is a library so that
# the in-process test (pliant/runtime/testing.hpp) constructs the component the executable runs.
pliant_add_library(pliant_shape_servo_component
  SOURCES shape_servo_component.cpp
  DEPS pliant_runtime pliant_dlo_conversions pliant_dlo_shape_servo)
pliant_add_component(shape_servo
  SOURCES shape_servo_main.cpp
  DEPS pliant_shape_servo_component)

pliant_add_gtest(shape_servo_component_test
  SOURCES shape_servo_component_test.cpp
  DEPS pliant_shape_servo_component pliant_runtime_testing
  LABELS unit dlo
  TIMEOUT 60)

# The integration test (deployments/dlo_shape_servo*.xml) is in tests/integration/.
