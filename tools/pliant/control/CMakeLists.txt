# pliant_control: `pliant stop`, `pliant lifecycle`, `pliant param` (tools/pliant/commands.hpp:
# run_stop, run_lifecycle, run_param). Commands over the framework topics of idl/system.idl,
# on the live graph and status watch of pliant_topic.
pliant_add_library(pliant_control
  SOURCES
    control_util.cpp
    stop_command.cpp
    lifecycle_command.cpp
    param_command.cpp
  DEPS pliant_topic pliant_runtime pliant_idl fastrtps fmt::fmt nlohmann_json::nlohmann_json)
