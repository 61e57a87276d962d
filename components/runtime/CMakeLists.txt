# Parameter declaration/validation: no DDS, shared with `pliant check`.
pliant_add_library(pliant_parameters
  SOURCES src/parameters.cpp
  DEPS fmt::fmt nlohmann_json::nlohmann_json)
target_include_directories(pliant_parameters PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)

pliant_add_library(pliant_runtime
  SOURCES src/dds.cpp src/logger.cpp src/component.cpp src/execution.cpp src/runner.cpp src/ports.cpp
  DEPS pliant_parameters pliant_idl fastrtps fastcdr fmt::fmt nlohmann_json::nlohmann_json Threads::Threads)
target_include_directories(pliant_runtime PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)

# In-process component test harness (include/pliant/runtime/testing.hpp): for unit tests only.
pliant_add_library(pliant_runtime_testing
  SOURCES src/testing.cpp
  DEPS pliant_runtime)
