# pliant_mcap: MCAP files (writer, reader, checker, recovery), written by the project from the
# published specification (Debian has no MCAP library). No DDS: `pliant plot` and other tools
# read recordings through tools/pliant/bag/mcap_reader.hpp.
find_package(PkgConfig REQUIRED)
pkg_check_modules(PLIANT_ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(PLIANT_LZ4 REQUIRED IMPORTED_TARGET liblz4)
find_package(ZLIB REQUIRED)

pliant_add_library(pliant_mcap
  SOURCES
    mcap_format.cpp
    mcap_codec.cpp
    mcap_writer.cpp
    mcap_reader.cpp
    split_writer.cpp
  DEPS PkgConfig::PLIANT_ZSTD PkgConfig::PLIANT_LZ4 ZLIB::ZLIB fmt::fmt)

if(PLIANT_BUILD_TESTS)
  pliant_add_gtest(mcap_unit_test
    SOURCES test/mcap_unit_test.cpp
    DEPS pliant_mcap
    LABELS unit tools
    TIMEOUT 60)
endif()

# The omgidl schema of every idl/ struct, compiled in (tools/pliant/bag/idl_schema.hpp):
# idl_schema_gen runs at build time over the same files as pliant_idl.
pliant_add_library(pliant_idl_catalog SOURCES idl_schema.cpp DEPS fmt::fmt)
add_executable(idl_schema_gen idl_schema_gen.cpp)
target_compile_options(idl_schema_gen PRIVATE ${PLIANT_WARNINGS})
target_link_libraries(idl_schema_gen PRIVATE pliant_idl_catalog)
# A build tool, not a component: kept out of bin/, where the launcher looks up component types.
set_target_properties(idl_schema_gen PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set(PLIANT_IDL_SCHEMAS_CPP ${CMAKE_CURRENT_BINARY_DIR}/idl_schemas.cpp)
add_custom_command(
  OUTPUT ${PLIANT_IDL_SCHEMAS_CPP}
  COMMAND idl_schema_gen ${PLIANT_IDL_SCHEMAS_CPP} ${PLIANT_IDL_FILES}
  DEPENDS idl_schema_gen ${PLIANT_IDL_FILES}
  COMMENT "omgidl schemas of idl/*.idl"
  VERBATIM)
pliant_add_library(pliant_idl_schemas SOURCES ${PLIANT_IDL_SCHEMAS_CPP} DEPS pliant_idl_catalog)

if(PLIANT_BUILD_TESTS)
  pliant_add_gtest(idl_schema_unit_test
    SOURCES test/idl_schema_unit_test.cpp
    DEPS pliant_idl_schemas pliant_idl
    LABELS unit tools
    TIMEOUT 60)
endif()

# pliant_bag: `pliant record`, `pliant play`, `pliant bag info|check` (the DDS side reuses
# pliant_topic's graph monitor, raw payload type and tool readers/writers).
pliant_add_library(pliant_bag
  SOURCES
    recorder.cpp
    record_command.cpp
    play_command.cpp
    lockstep_master.cpp
    bag_command.cpp
  DEPS pliant_mcap pliant_idl_schemas pliant_topic)

if(PLIANT_BUILD_TESTS)
  # `pliant play --clock lockstep`'s master against a scripted follower (busy notes, exclusion):
  # ~12 s of wall waits (the protocol's 5 s timeout, twice), DDS domain 12.
  pliant_add_gtest(play_lockstep_master_test
    SOURCES test/lockstep_master_test.cpp
    DEPS pliant_bag
    LABELS integration tools clock
    TIMEOUT 60)
endif()
