#pragma once
// Entry points of the `pliant` subcommands, one .cpp each (check_command.cpp, ...).
// main.cpp dispatches `pliant <command> args...` to run_<command>(argc, argv) with argv[0]
// being the command name, so each command parses its own options like a small program.
// Return value: the process exit code.
//
// A command is compiled in only when its source file exists (tools/pliant/CMakeLists.txt
// defines PLIANT_HAVE_<COMMAND>); these declarations are what each file must provide.

namespace pliant::cli {

int run_check(int argc, char** argv);      ///< check_command.cpp
int run_launch(int argc, char** argv);     ///< launch_command.cpp
int run_topic(int argc, char** argv);      ///< topic/topic_command.cpp (list, info, echo, hz, bw, pub)
int run_ps(int argc, char** argv);         ///< topic/ps_command.cpp
int run_stop(int argc, char** argv);       ///< control/stop_command.cpp
int run_lifecycle(int argc, char** argv);  ///< control/lifecycle_command.cpp
int run_param(int argc, char** argv);      ///< control/param_command.cpp
int run_plot(int argc, char** argv);       ///< plot/plot_command.cpp (file and --live)
int run_record(int argc, char** argv);     ///< bag/record_command.cpp
int run_play(int argc, char** argv);       ///< bag/play_command.cpp
int run_bag(int argc, char** argv);        ///< bag/bag_command.cpp (info, check)

/// Exit codes shared by the commands (README "Exit codes"; scripts rely on them). A command
/// may add its own above 2 and below 64 (pliant launch, pliant check document theirs).
inline constexpr int kExitOk = 0;
/// Nothing to act on: topic, component or deployment not found on the domain within the
/// wait, no sample or reply received in time.
inline constexpr int kExitNotFound = 1;
/// The target was found but the operation did not complete: a component refused a parameter
/// or a transition, a stop or transition timed out with components not in the wanted state.
inline constexpr int kExitIncomplete = 3;
/// Bad command line (BSD sysexits EX_USAGE), in every command.
inline constexpr int kExitUsage = 64;
/// Input data that does not fit: a `topic pub` JSON that is malformed or does not fit the
/// topic's type (EX_DATAERR).
inline constexpr int kExitDataError = 65;

}  // namespace pliant::cli
