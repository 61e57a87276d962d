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
    topic/qos_check.cpp  # the DDS request/offered rules, shared with `pliant topic info`
  DEPS pliant_parameters tinyxml2::tinyxml2 nlohmann_json::nlohmann_json fmt::fmt)

# The CLI: one executable, one <name>_command.cpp or library per subcommand.
add_subdirectory(launch)   # pliant_launch: run_launch
add_subdirectory(topic)    # pliant_topic: run_topic, run_ps
add_subdirectory(control)  # pliant_control: run_stop, run_lifecycle, run_param
add_subdirectory(bag)      # pliant_mcap (MCAP files), pliant_bag: run_record, run_play, run_bag
add_subdirectory(plot)     # pliant_plot_command: run_plot (figures of recorded or live fields)

add_executable(pliant main.cpp check_command.cpp)
target_compile_options(pliant PRIVATE ${PLIANT_WARNINGS})
target_compile_definitions(pliant PRIVATE PLIANT_HAVE_LAUNCH PLIANT_HAVE_TOPIC PLIANT_HAVE_PS PLIANT_HAVE_CONTROL PLIANT_HAVE_BAG)
target_link_libraries(pliant PRIVATE pliant_deployment pliant_launch pliant_topic pliant_control pliant_bag)
target_compile_definitions(pliant PRIVATE PLIANT_HAVE_PLOT)
target_link_libraries(pliant PRIVATE pliant_plot_command)
install(TARGETS pliant RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
