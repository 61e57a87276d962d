#pragma once
// Entry points of the `pliant` subcommands, one .cpp each (check_command.cpp, ...).
// main.cpp dispatches `pliant <command> args...` to run_<command>(argc, argv) with argv[0]
// being the command name, so each command parses its own options like a small program.
// Return value: the process exit code.
//
// A command is compiled in only when its source file exists (tools/pliant/CMakeLists.txt
// defines PLIANT_HAVE_<COMMAND>); these declarations are what each file must provide.

namespace pliant::cli {

int run_check(int argc, char** argv);   ///< check_command.cpp
int run_launch(int argc, char** argv);  ///< launch_command.cpp
int run_topic(int argc, char** argv);   ///< topic_command.cpp
int run_ps(int argc, char** argv);      ///< ps_command.cpp

}  // namespace pliant::cli
