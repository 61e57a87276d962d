# pliant_deployment: the deployment format (parse, resolve) and `pliant check`'s validation.
# Deliberately free of DDS so it builds and tests anywhere.
find_package(tinyxml2 CONFIG QUIET)
if(NOT TARGET tinyxml2::tinyxml2)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(TINYXML2 REQUIRED IMPORTED_TARGET tinyxml2)
  add_library(tinyxml2::tinyxml2 ALIAS PkgConfig::TINYXML2)
endif()

# Parameter values are validated by the runtime's own ParameterSpec (pliant_parameters, no
# DDS) so that `pliant check` and the components accept exactly the same text.
pliant_add_library(pliant_deployment
  SOURCES
    deployment.cpp
    text_util.cpp
    describe.cpp
    qos_profiles.cpp
    check.cpp
  DEPS pliant_parameters tinyxml2::tinyxml2 nlohmann_json::nlohmann_json fmt::fmt)

# The CLI. Each subcommand lives in its own <name>_command.cpp; a command joins the build
# (and main.cpp's dispatch table, via PLIANT_HAVE_<NAME>) as soon as its file exists.
# CONFIGURE_DEPENDS makes the build re-run configure when a command file appears.
file(GLOB PLIANT_CLI_COMMAND_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_command.cpp)
set(PLIANT_CLI_SOURCES main.cpp check_command.cpp)
set(PLIANT_CLI_DEFINITIONS "")
foreach(cmd launch topic ps)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${cmd}_command.cpp)
    list(APPEND PLIANT_CLI_SOURCES ${cmd}_command.cpp)
    string(TOUPPER ${cmd} CMD)
    list(APPEND PLIANT_CLI_DEFINITIONS PLIANT_HAVE_${CMD})
  endif()
endforeach()

add_executable(pliant ${PLIANT_CLI_SOURCES})
target_compile_options(pliant PRIVATE ${PLIANT_WARNINGS})
target_compile_definitions(pliant PRIVATE ${PLIANT_CLI_DEFINITIONS})
target_link_libraries(pliant PRIVATE pliant_deployment)
