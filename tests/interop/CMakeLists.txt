# Interoperability with another DDS vendor: Eclipse Cyclone DDS 0.10 (Debian's cyclonedds-tools
# for idlc, cyclonedds-dev for libddsc; tools/setup.sh installs both). Required: without them the
# configure fails instead of these tests silently disappearing. Domains 180-189.
find_program(PLIANT_CYCLONE_IDLC idlc REQUIRED)
find_package(CycloneDDS REQUIRED)
enable_language(C)

# Every idl/*.idl compiles with Cyclone's idlc and with fastddsgen (the files are globbed when
# the test runs); a failure quotes the tool.
add_test(NAME idl_vendor_compile_test
  COMMAND ${CMAKE_COMMAND} -DIDL_DIR=${CMAKE_SOURCE_DIR}/idl -DIDLC=${PLIANT_CYCLONE_IDLC}
          -DFASTDDSGEN=${FASTDDSGEN} -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/idl_compile
          -P ${CMAKE_CURRENT_SOURCE_DIR}/idl_compile.cmake)
set_tests_properties(idl_vendor_compile_test PROPERTIES LABELS "unit;interop" TIMEOUT 120)

# The participant property pliant.type_information (components/runtime/src/dds.cpp).
pliant_add_gtest(type_information_test
  SOURCES type_information_test.cpp
  DEPS pliant_runtime
  LABELS unit interop
  TIMEOUT 30)

# A Cyclone DDS C program built from idlc's output of the project's IDL.
idlc_generate(TARGET pliant_idl_cyclone FILES ${PLIANT_IDL_FILES} INCLUDES ${CMAKE_SOURCE_DIR}/idl)
add_executable(cyclone_peer cyclone_peer.c)
target_compile_options(cyclone_peer PRIVATE ${PLIANT_WARNINGS})
target_link_libraries(cyclone_peer PRIVATE pliant_idl_cyclone CycloneDDS::ddsc m)
set_target_properties(cyclone_peer PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)

# It discovers a running deployment, decodes its samples and writes to one of its components.
pliant_add_gtest(cyclone_interop_test
  SOURCES cyclone_interop_test.cpp
  DEPS pliant_test_deployment
  LABELS integration interop
  TIMEOUT 150)
target_compile_definitions(cyclone_interop_test PRIVATE "PLIANT_CYCLONE_PEER=\"$<TARGET_FILE:cyclone_peer>\"")
add_dependencies(cyclone_interop_test pliant test_talker test_listener cyclone_peer)

# Same-host samples of a default participant go over shared memory only, a UDP-only
# participant still gets them over UDP (runtime::DdsOptions::same_host_user_data); domains 45, 47, 50.
add_executable(same_host_writer same_host_writer.cpp)
target_compile_options(same_host_writer PRIVATE ${PLIANT_WARNINGS})
target_link_libraries(same_host_writer PRIVATE pliant_runtime pliant_test_idl)
set_target_properties(same_host_writer PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
pliant_add_gtest(same_host_transport_test
  SOURCES same_host_transport_test.cpp
  DEPS pliant_runtime pliant_test_idl
  LABELS integration interop
  SERIAL
  TIMEOUT 60)
target_compile_definitions(same_host_transport_test PRIVATE "PLIANT_SAME_HOST_WRITER=\"$<TARGET_FILE:same_host_writer>\"")
add_dependencies(same_host_transport_test same_host_writer)
