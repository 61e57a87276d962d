# Dual-arm cable shape servo (seed 001 ch. 4.3-4.4): pure library (Eigen, no DDS).
pliant_add_library(pliant_dlo_shape_servo
  SOURCES servo_law.cpp loop_sim.cpp
  DEPS pliant_dlo_shape_features pliant_dlo_interaction Eigen3::Eigen)

pliant_add_gtest(dlo_shape_servo_test
  SOURCES servo_law_test.cpp
  DEPS pliant_dlo_shape_servo
  LABELS unit dlo
  TIMEOUT 120)

# Library-level closed-loop evaluation on the synthetic plant (README.md section 6).
add_executable(dlo_loop_eval loop_eval_main.cpp)
target_compile_options(dlo_loop_eval PRIVATE ${PLIANT_WARNINGS})
target_link_libraries(dlo_loop_eval PRIVATE pliant_dlo_shape_servo)

# DDS components (docs/dlo_shape_servo.md).
pliant_add_component(shape_servo
  SOURCES shape_servo_component.cpp
  DEPS pliant_dlo_conversions pliant_dlo_shape_servo)

pliant_add_component(dlo_metrics
  SOURCES dlo_metrics_component.cpp
  DEPS pliant_dlo_conversions)

# The integration test (deployments/dlo_shape_servo*.xml) is in tests/integration/.
