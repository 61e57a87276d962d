# Shape observer (issue 17): the dough's boundary, area and dissimilarity (seed 000 eq. 4.41)
# from the overhead camera. Pure library (OpenCV + Eigen) + the component. docs/dough.md.
pliant_add_library(pliant_shape_observer
  SOURCES shape_observer.cpp
  DEPS pliant_contact_planner opencv_core opencv_imgproc Eigen3::Eigen)

# Frames from the project's camera renderer (hwsim pliant_cable_camera, test-only dependency).
pliant_add_gtest(shape_observer_test
  SOURCES tests/shape_observer_test.cpp
  DEPS pliant_shape_observer pliant_cable_camera
  LABELS unit dough
  TIMEOUT 60)

# The class is a library so that the component test constructs what the executable runs.
pliant_add_library(pliant_shape_observer_component
  SOURCES shape_observer_component.cpp
  DEPS pliant_runtime pliant_shape_observer)
pliant_add_component(shape_observer
  SOURCES shape_observer_main.cpp
  DEPS pliant_shape_observer_component)

# Through the real ports: a frame processed inline and on the observer's own thread gives the
# same outputs, the threaded one at the first publish_rate tick after its arrival.
pliant_add_gtest(shape_observer_component_test
  SOURCES tests/shape_observer_component_test.cpp
  DEPS pliant_shape_observer_component pliant_runtime_testing
  LABELS unit dough
  TIMEOUT 60)
