# An out-of-tree pliant project: its own IDL module and two components, built against an
# installed pliant (cmake -DCMAKE_PREFIX_PATH=<pliant prefix>). README.md beside this file.
cmake_minimum_required(VERSION 3.22)
project(pliant_external_component LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# pliant::runtime, pliant::idl, pliant_add_idl_library, pliant_add_component, PLIANT_DATA_DIR.
find_package(pliant 0.1 REQUIRED)

# idl/contour_smoothing.idl includes pliant's common.idl (searched in PLIANT_IDL_DIR).
pliant_add_idl_library(example_idl IDL_DIR ${CMAKE_CURRENT_SOURCE_DIR}/idl
  FILES ${CMAKE_CURRENT_SOURCE_DIR}/idl/contour_smoothing.idl)

pliant_add_component(contour_smoother SOURCES contour_smoother_component.cpp DEPS example_idl)
target_include_directories(contour_smoother_objects PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
pliant_add_component(smoothing_report SOURCES smoothing_report_component.cpp DEPS example_idl)

# The deployment, with the installed QoS profiles and this project's contour file filled in.
set(EXAMPLE_DATA_DIR ${CMAKE_CURRENT_SOURCE_DIR}/data)
configure_file(deployments/smoothing.xml.in ${CMAKE_BINARY_DIR}/smoothing.xml @ONLY)
