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
  DEPS PkgConfig::PLIANT_ZSTD PkgConfig::PLIANT_LZ4 ZLIB::ZLIB fmt::fmt)

if(PLIANT_BUILD_TESTS)
  pliant_add_gtest(mcap_unit_test
    SOURCES test/mcap_unit_test.cpp
    DEPS pliant_mcap
    LABELS unit tools
    TIMEOUT 60)
endif()
