#pragma once
// Integration-test support: run `pliant launch <deployment> args... --duration D` as a child
// process, with its output in a log file, and read the task result from the launcher's last
// `result: success|failure name=value ...` line. Shared by every bundle's integration test.
//
// Paths come from the environment ctest sets (pliant_add_gtest): PLIANT_SOURCE_DIR (the
// deployments) and PLIANT_BUILD_DIR (bin/pliant). PLIANT_LAUNCHER, if set, replaces the
// launcher command (words split on spaces, e.g. "build/bin/pliant launch").
#include <sys/types.h>

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "tools/pliant/launch/deployment_process.hpp"

namespace pliant::testing {

/// $PLIANT_SOURCE_DIR, or the source tree this file was compiled from.
std::string source_dir();
/// The launcher command words: $PLIANT_LAUNCHER, else $PLIANT_BUILD_DIR/bin/pliant launch.
std::vector<std::string> launcher_command();

struct LaunchedDeployment {
  std::shared_ptr<launch::DeploymentProcess> process;  // shared: a LaunchedDeployment is a value
  std::string log_path;
};

struct DeploymentOutcome {
  int exit_code = -1;      ///< launcher exit code; 128 + signal if it was killed
  std::string log;         ///< everything the launcher printed
  bool have_result = false;
  bool success = false;
  std::map<std::string, double> figures;
  double wall_s = 0.0;

  /// A figure of the result line; NaN if absent.
  double at(const std::string& name) const;
  /// The last 4000 characters of the log, for failure messages.
  std::string tail() const;
};

/// Starts the launcher on deployments/<deployment> (relative to source_dir()) with args and
/// `--duration duration_s`; stdout and stderr go to a log file named after tag.
LaunchedDeployment start_deployment(const std::string& deployment, const std::vector<std::string>& args,
                                    double duration_s, const std::string& tag);

/// Waits for it; after timeout_s wall seconds from its start it gets SIGINT, then SIGKILL
/// 10 s later (launch::DeploymentProcess::wait). Reads the log and the result line.
DeploymentOutcome wait_deployment(const LaunchedDeployment& l, double timeout_s);

/// start + wait (timeout duration_s + 30 s), prints the figures, removes the log when a
/// result was read (kept for diagnosis otherwise).
DeploymentOutcome run_deployment(const std::string& deployment, const std::vector<std::string>& args,
                                 const std::string& tag, double duration_s);

/// Parses the last `result: ...` line of a launcher log into *o.
void parse_result(const std::string& log, DeploymentOutcome* o);

/// The whole file (a launcher log, a record); "" if it cannot be read.
std::string read_text_file(const std::string& path);

/// The pid of the nth (0-based) process the launcher started for instance, from its
/// `started <instance> (pid N` lines (the launcher's interface, not a log wording); nullopt
/// if it has not started that many yet.
std::optional<pid_t> started_pid(const std::string& launcher_log, const std::string& instance, int nth);

}  // namespace pliant::testing
