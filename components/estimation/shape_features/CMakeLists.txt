# Shape features of a cable contour (seed 001 ch. 4-5): pure library (Eigen, no DDS).
pliant_add_library(pliant_dlo_shape_features
  SOURCES contour.cpp fourier_features.cpp learned_features.cpp
  DEPS Eigen3::Eigen)

pliant_add_gtest(dlo_shape_features_test
  SOURCES shape_features_test.cpp
  DEPS pliant_dlo_shape_features
  LABELS unit dlo
  TIMEOUT 60)

# IDL <-> Eigen conversions shared by the DLO shape-servoing components.
pliant_add_library(pliant_dlo_conversions
  SOURCES dlo_conversions.cpp
  DEPS pliant_dlo_shape_features pliant_idl Eigen3::Eigen)

# DDS component (docs/dlo_shape_servo.md).
pliant_add_component(shape_features
  SOURCES shape_features_component.cpp
  DEPS pliant_dlo_conversions pliant_dlo_shape_features pliant_dlo_interaction)

pliant_add_gtest(dlo_conversions_test
  SOURCES dlo_conversions_test.cpp
  DEPS pliant_dlo_conversions
  LABELS unit dlo
  TIMEOUT 30)
