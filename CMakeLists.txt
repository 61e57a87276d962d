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
pliant_define_precompiled_headers()

# Data contracts: every idl/*.idl into one library, pliant_idl (pliant::idl). A new .idl file
# re-runs cmake (the glob); a new struct in a file does not need to (cmake/pliant.cmake).
file(GLOB PLIANT_IDL_FILES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/idl/*.idl)
pliant_add_idl_library(pliant_idl IDL_DIR ${CMAKE_SOURCE_DIR}/idl FILES ${PLIANT_IDL_FILES})
target_include_directories(pliant_idl PUBLIC
  $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/components/runtime/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/pliant/generated>)
set_target_properties(pliant_idl PROPERTIES EXPORT_NAME idl)
add_library(pliant::idl ALIAS pliant_idl)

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

# Installed tree (cmake --install build --prefix P): the runtime's headers and libraries, the
# generated IDL headers, idl/*.idl, the CMake package (find_package(pliant) gives pliant::runtime,
# pliant::idl, pliant::parameters, pliant::runtime_testing and pliant_add_component /
# pliant_add_idl_library), the `pliant` tool and every shipped component in P/bin, the QoS
# profiles and the deployment schema in P/share/pliant. README.md, "Using pliant out of tree".
include(CMakePackageConfigHelpers)
set(PLIANT_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/pliant)
install(TARGETS pliant_idl pliant_parameters pliant_runtime pliant_runtime_testing
  EXPORT pliantTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${CMAKE_BINARY_DIR}/idl/pliant_idl/
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/pliant/generated
  FILES_MATCHING PATTERN "*.h" PATTERN "*.hpp")
install(FILES ${PLIANT_IDL_FILES} DESTINATION ${CMAKE_INSTALL_DATADIR}/pliant/idl)
install(FILES deployments/profiles/pliant_qos.xml DESTINATION ${CMAKE_INSTALL_DATADIR}/pliant/profiles)
install(FILES deployments/deployment.xsd DESTINATION ${CMAKE_INSTALL_DATADIR}/pliant)
install(EXPORT pliantTargets NAMESPACE pliant:: DESTINATION ${PLIANT_INSTALL_CMAKEDIR})
configure_package_config_file(cmake/pliantConfig.cmake.in ${CMAKE_BINARY_DIR}/pliantConfig.cmake
  INSTALL_DESTINATION ${PLIANT_INSTALL_CMAKEDIR}
  PATH_VARS CMAKE_INSTALL_DATADIR CMAKE_INSTALL_BINDIR)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/pliantConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/pliantConfig.cmake ${CMAKE_BINARY_DIR}/pliantConfigVersion.cmake
  cmake/pliant.cmake cmake/pliant_idl_generate.cmake cmake/strip_constructor_type_registration.cmake
  DESTINATION ${PLIANT_INSTALL_CMAKEDIR})

# The installed tree in use: installs this build into build/external_component_test/prefix,
# builds examples/external_component against it and launches it (domain 35).
if(PLIANT_BUILD_TESTS)
  add_test(NAME external_component_test
    COMMAND bash ${CMAKE_SOURCE_DIR}/tests/integration/external_component_test.sh
            ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR} 35)
  set_tests_properties(external_component_test PROPERTIES LABELS integration TIMEOUT 300)
endif()
