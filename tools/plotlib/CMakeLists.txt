# pliant_plot: the one plotting library (figures with axes, series, box plots, legends; PNG
# through PLplot's pngcairo driver, SVG through its svg driver) and the CSV trace
# reader/writer, shared by `pliant plot` and the evaluation tools. No DDS.
# Debian 12: libplplot-dev + plplot-driver-cairo (tools/setup.sh).
find_package(PkgConfig REQUIRED)
pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot)

pliant_add_library(pliant_plot
  SOURCES
    figure.cpp
    csv_trace.cpp
  DEPS PkgConfig::PLPLOT fmt::fmt)

if(PLIANT_BUILD_TESTS)
  pliant_add_gtest(plot_unit_test
    SOURCES test/plot_unit_test.cpp
    DEPS pliant_plot opencv_core opencv_imgcodecs
    LABELS unit tools
    TIMEOUT 30)
  target_include_directories(plot_unit_test SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
endif()
