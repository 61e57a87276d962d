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

pliant_add_component(shape_observer
  SOURCES shape_observer_component.cpp
  DEPS pliant_shape_observer)
