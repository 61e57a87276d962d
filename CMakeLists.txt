cmake_minimum_required(VERSION 3.22)
project(pliant VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  # Release-with-asserts: fast simulated runs, but contracts stay checked.
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O2 -g1")
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

option(PLIANT_BUILD_TESTS "Build unit and integration tests" ON)
option(PLIANT_BUILD_BENCHMARKS "Build benchmarks" ON)

find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc highgui videoio imgcodecs)
find_package(ompl REQUIRED)
find_package(Ceres REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
find_program(FASTDDSGEN fastddsgen REQUIRED)

include(cmake/pliant.cmake)
if(PLIANT_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
endif()
if(PLIANT_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

# Data contracts: every idl/*.idl into one library, pliant_idl.
file(GLOB PLIANT_IDL_FILES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/idl/*.idl)
pliant_add_idl_library(pliant_idl IDL_DIR ${CMAKE_SOURCE_DIR}/idl FILES ${PLIANT_IDL_FILES})

add_subdirectory(components/runtime)

# Every algorithm library / component / bench folder with a CMakeLists.txt joins the build.
file(GLOB PLIANT_SUBPROJECTS CONFIGURE_DEPENDS
  ${CMAKE_SOURCE_DIR}/components/*/*/CMakeLists.txt
  ${CMAKE_SOURCE_DIR}/hwsim/*/CMakeLists.txt)
list(SORT PLIANT_SUBPROJECTS)
foreach(sub ${PLIANT_SUBPROJECTS})
  get_filename_component(dir ${sub} DIRECTORY)
  if(NOT dir STREQUAL "${CMAKE_SOURCE_DIR}/components/runtime")
    add_subdirectory(${dir})
  endif()
endforeach()

if(EXISTS ${CMAKE_SOURCE_DIR}/tools/CMakeLists.txt)
  add_subdirectory(tools)
endif()
if(PLIANT_BUILD_TESTS AND EXISTS ${CMAKE_SOURCE_DIR}/tests/CMakeLists.txt)
  add_subdirectory(tests)
endif()
