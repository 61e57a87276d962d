# dlo_latency: camera-frame-to-command latency through the running cable shape-servoing
# deployment (issue 4 benchmark, target p50 <= 10 ms). README.md. Paths are relative to
# CMAKE_CURRENT_LIST_DIR so the file also works include()d.
pliant_add_library(pliant_dlo_latency_match
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/latency_match.cpp
  DEPS fmt::fmt)

add_executable(dlo_latency ${CMAKE_CURRENT_LIST_DIR}/dlo_latency.cpp)
target_compile_options(dlo_latency PRIVATE ${PLIANT_WARNINGS})
target_compile_definitions(dlo_latency PRIVATE "PLIANT_DLO_LATENCY_SOURCE_DIR=\"${CMAKE_SOURCE_DIR}\"")
target_link_libraries(dlo_latency PRIVATE pliant_deployment_process pliant_dlo_latency_match pliant_runtime pliant_idl fmt::fmt)
set_target_properties(dlo_latency PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

pliant_add_gtest(dlo_latency_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/latency_match_test.cpp
  DEPS pliant_dlo_latency_match
  LABELS unit dlo)
