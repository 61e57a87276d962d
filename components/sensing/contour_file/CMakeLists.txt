# contour_file: publishes a contour read from a text file (a target shape for the servo).
pliant_add_component(contour_file
  SOURCES contour_file_component.cpp
  DEPS pliant_dlo_shape_features)
