# Shape controller (seed 000 ch. III-IV): computed-torque PD with the robust term and the
# estimation-based variant (pure library) + one component per manipulator. docs/dough.md.
pliant_add_library(pliant_shape_controller
  SOURCES shape_control.cpp
  DEPS pliant_planar_arm pliant_contact_planner Eigen3::Eigen)

# The closed loop on the dough bench's physics is a test-only dependency.
pliant_add_gtest(shape_controller_test
  SOURCES shape_control_test.cpp
  DEPS pliant_shape_controller pliant_dough_closed_loop
  LABELS unit dough
  TIMEOUT 60)

# One instance per manipulator (deployments/dough_shape_control.xml replicates it).
# The class is a library so that the component test constructs what the executable runs.
pliant_add_library(pliant_shape_controller_component
  SOURCES shape_controller_component.cpp
  DEPS pliant_runtime pliant_shape_controller)
pliant_add_component(shape_controller
  SOURCES shape_controller_main.cpp
  DEPS pliant_shape_controller_component)

# Bad input through the real ports: NaN, stale and malformed encoder frames, missing targets.
pliant_add_gtest(shape_controller_component_test
  SOURCES shape_controller_component_test.cpp
  DEPS pliant_shape_controller_component pliant_runtime_testing
  LABELS unit dough
  TIMEOUT 60)
