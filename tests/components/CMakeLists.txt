# Test components: real component executables, used by the integration tests only.
pliant_add_idl_library(pliant_test_idl IDL_DIR ${CMAKE_SOURCE_DIR}/tests/idl FILES ${CMAKE_SOURCE_DIR}/tests/idl/test_types.idl)
pliant_add_component(test_talker SOURCES test_talker.cpp)
pliant_add_component(test_listener SOURCES test_listener.cpp)
pliant_add_component(test_relay SOURCES test_relay.cpp DEPS pliant_test_idl)
pliant_add_component(test_pinger SOURCES test_pinger.cpp DEPS pliant_test_idl)
