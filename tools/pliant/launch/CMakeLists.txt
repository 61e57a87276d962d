# pliant_launch: `pliant launch` (the supervisor, its process handling and the command line).
# The `pliant` executable links it and gets run_launch() from launch_command.cpp.
# pliant_result_line: the `result:` line's format and parser (for the launcher and its readers).
pliant_add_library(pliant_result_line
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/result_line.cpp
  DEPS fmt::fmt)

# pliant_deployment_process: a deployment run as a child process by the programs that drive
# one (evaluators, latency probe, integration tests).
pliant_add_library(pliant_deployment_process
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/deployment_process.cpp
  DEPS pliant_result_line)

pliant_add_library(pliant_launch
  SOURCES
    ${CMAKE_CURRENT_LIST_DIR}/process.cpp
    ${CMAKE_CURRENT_LIST_DIR}/launcher.cpp
    ${CMAKE_CURRENT_LIST_DIR}/shm_cleanup.cpp
    ${CMAKE_CURRENT_LIST_DIR}/host_launch_lock.cpp
    ${CMAKE_CURRENT_LIST_DIR}/launch_command.cpp
  DEPS pliant_runtime pliant_deployment pliant_result_line)


