# `pliant plot`: pliant_plot_fields (TOPIC.FIELD paths, field values of decoded samples, units
# from the IDL, the figure; no DDS) and pliant_plot_command (run_plot: from an MCAP file
# through pliant_mcap, or live through pliant_topic's readers and SampleCodec).
pliant_add_library(pliant_plot_fields
  SOURCES plot_fields.cpp
  DEPS pliant_plot nlohmann_json::nlohmann_json fmt::fmt)
pliant_add_library(pliant_plot_command
  SOURCES plot_command.cpp
  DEPS pliant_plot_fields pliant_topic pliant_mcap pliant_idl_schemas fmt::fmt)

if(PLIANT_BUILD_TESTS)
  pliant_add_gtest(plot_command_unit_test
    SOURCES test/plot_command_unit_test.cpp
    DEPS pliant_plot_command opencv_core opencv_imgcodecs
    LABELS unit tools
    TIMEOUT 30)
  target_include_directories(plot_command_unit_test SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
endif()

# --live against an in-process writer (domain 136, tests/README.md); a participant and
# discovery: ~2 s, so labelled integration.
if(PLIANT_BUILD_TESTS)
  pliant_add_gtest(plot_live_integration_test
    SOURCES test/plot_live_integration_test.cpp
    DEPS pliant_plot_command pliant_runtime pliant_idl
    LABELS integration tools
    TIMEOUT 60)
endif()
