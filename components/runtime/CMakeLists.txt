# Parameter declaration/validation: no DDS, shared with `pliant check`.
pliant_add_library(pliant_parameters
  SOURCES src/parameters.cpp
  DEPS fmt::fmt nlohmann_json::nlohmann_json)
target_include_directories(pliant_parameters PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                                    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
set_target_properties(pliant_parameters PROPERTIES EXPORT_NAME parameters)
add_library(pliant::parameters ALIAS pliant_parameters)

# pliant/runtime/build_id.hpp (build_id.cmake): the id container modules must share with
# pliant_container. Regenerated at every build, rewritten only when the runtime changed.
set(PLIANT_RUNTIME_GENERATED_INCLUDE ${CMAKE_CURRENT_BINARY_DIR}/generated/include)
add_custom_target(pliant_runtime_build_id
  COMMAND ${CMAKE_COMMAND} -DRUNTIME_DIR=${CMAKE_CURRENT_SOURCE_DIR} -DIDL_DIR=${PROJECT_SOURCE_DIR}/idl
          -DOUTPUT=${PLIANT_RUNTIME_GENERATED_INCLUDE}/pliant/runtime/build_id.hpp
          -P ${CMAKE_CURRENT_SOURCE_DIR}/build_id.cmake
  BYPRODUCTS ${PLIANT_RUNTIME_GENERATED_INCLUDE}/pliant/runtime/build_id.hpp
  COMMENT "runtime build id"
  VERBATIM)

pliant_add_library(pliant_runtime
  SOURCES src/dds.cpp src/logger.cpp src/component.cpp src/execution.cpp src/runner.cpp src/ports.cpp
  DEPS pliant_parameters pliant_idl fastrtps fastcdr fmt::fmt nlohmann_json::nlohmann_json Threads::Threads)
target_include_directories(pliant_runtime PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                                 $<BUILD_INTERFACE:${PLIANT_RUNTIME_GENERATED_INCLUDE}>
                                                 $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
add_dependencies(pliant_runtime pliant_runtime_build_id)
set_target_properties(pliant_runtime PROPERTIES EXPORT_NAME runtime)
add_library(pliant::runtime ALIAS pliant_runtime)

# pliant_container: several components in one process and one participant
# (include/pliant/runtime/container.hpp); loads the components' <type>.component.so modules.
# Its clock hub (src/clock_hub.hpp) follows the sim clock once for all members; their runners
# find it through a symbol this executable exports; the process-wide DDS locks (dds.cpp) are
# taken from its copy the same way.
add_executable(pliant_container src/container_main.cpp src/container_clock_hub.cpp)
target_compile_options(pliant_container PRIVATE ${PLIANT_WARNINGS})
target_link_libraries(pliant_container PRIVATE pliant_runtime ${CMAKE_DL_LIBS})
target_link_options(pliant_container PRIVATE "LINKER:--export-dynamic-symbol=pliant_container_clock_hub_v1"
                    "LINKER:--export-dynamic-symbol=pliant_process_locks_v1")
install(TARGETS pliant_container RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# In-process component test harness (include/pliant/runtime/testing.hpp): for unit tests only.
pliant_add_library(pliant_runtime_testing
  SOURCES src/testing.cpp
  DEPS pliant_runtime)
set_target_properties(pliant_runtime_testing PROPERTIES EXPORT_NAME runtime_testing)
add_library(pliant::runtime_testing ALIAS pliant_runtime_testing)

# The public headers (pliant/runtime/*.hpp, pliant/idl/type_traits.hpp, registry.hpp); the
# libraries and the package are installed by the top CMakeLists.txt.
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${PLIANT_RUNTIME_GENERATED_INCLUDE}/pliant/runtime/build_id.hpp
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/pliant/runtime)
