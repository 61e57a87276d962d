# pliant_topic: `pliant topic list|info|echo|hz|bw|pub` and `pliant ps` over the live DDS graph.
# Linked into the `pliant` executable (tools/pliant/CMakeLists.txt); provides
# pliant::cli::run_topic and pliant::cli::run_ps (tools/pliant/commands.hpp).
pliant_add_library(pliant_topic
  SOURCES
    options.cpp
    signals.cpp
    graph.cpp
    sample_json.cpp
    rate_meter.cpp
    raw_type.cpp
    status_watch.cpp
    topic_command.cpp
    ps_command.cpp
  DEPS pliant_deployment pliant_runtime pliant_idl fastrtps fastcdr fmt::fmt nlohmann_json::nlohmann_json Threads::Threads)



# Unit tests of the pure parts (JSON printer on every member kind, QoS rules, rate meter,
# option parsing). echo_types.idl exists only to give the printer every IDL member kind.
if(PLIANT_BUILD_TESTS)
  pliant_add_idl_library(pliant_echo_test_idl
    IDL_DIR ${CMAKE_SOURCE_DIR}/tests/idl
    FILES ${CMAKE_SOURCE_DIR}/tests/idl/echo_types.idl)
  pliant_add_gtest(topic_unit_test
    SOURCES test/topic_unit_test.cpp
    DEPS pliant_topic pliant_echo_test_idl
    LABELS unit tools
    TIMEOUT 60)
endif()
