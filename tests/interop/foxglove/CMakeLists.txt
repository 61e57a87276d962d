# pliant's recordings read by the libraries Foxglove uses (npm: @mcap/core, @mcap/support,
# @foxglove/omgidl-parser, @foxglove/omgidl-serialization; pinned in package-lock.json,
# installed by tools/setup.sh with `npm ci`). Without node or node_modules the test fails
# naming what to run; it never skips. Domain 99.
add_test(NAME foxglove_interop_test
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/foxglove_interop_test.sh $<TARGET_FILE:pliant>
          $<TARGET_FILE:record_test_publisher> ${CMAKE_CURRENT_BINARY_DIR}/work)
set_tests_properties(foxglove_interop_test PROPERTIES LABELS "integration;interop" TIMEOUT 120)
