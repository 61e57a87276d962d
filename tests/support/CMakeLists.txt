# pliant_test_deployment: launch a deployment as a process and read its task result
# (every bundle's integration test links it).
add_library(pliant_test_deployment STATIC ${CMAKE_CURRENT_LIST_DIR}/deployment_run.cpp)
target_compile_options(pliant_test_deployment PRIVATE ${PLIANT_WARNINGS})
target_include_directories(pliant_test_deployment PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(pliant_test_deployment PUBLIC pliant_deployment_process)
target_compile_definitions(pliant_test_deployment PRIVATE
  "PLIANT_TEST_SOURCE_DIR=\"${CMAKE_SOURCE_DIR}\"" "PLIANT_TEST_BUILD_DIR=\"${CMAKE_BINARY_DIR}\"")

# pliant_test_probe: TopicProbe<T>, a reader on a running deployment's topic (topic_probe.hpp),
# for tests that act on a sample (a phase, a depth) instead of after a sleep.
add_library(pliant_test_probe INTERFACE)
target_include_directories(pliant_test_probe INTERFACE ${CMAKE_SOURCE_DIR})
target_link_libraries(pliant_test_probe INTERFACE pliant_runtime pliant_idl)

# pliant_test_child: ChildProcess (child_process.hpp), a program a test starts with its output in
# scratch files (record and replay tests).
add_library(pliant_test_child INTERFACE)
target_include_directories(pliant_test_child INTERFACE ${CMAKE_SOURCE_DIR})
