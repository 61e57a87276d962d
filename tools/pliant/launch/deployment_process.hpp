#pragma once
// A deployment run as a child process by a program that drives it: the evaluators
// (tools/needle_eval, dlo_eval, internal_point_eval), the latency probe (tools/dlo_latency) and
// the integration tests (tests/support). It runs `pliant launch <deployment> ...` (or any
// command) with stdout and stderr into a log file, waits for it with a wall-clock deadline,
// stops it the way a terminal would (SIGINT: the launcher's own ladder stops the components;
// SIGKILL only after a grace period) and reads the launcher's `result:` line back from the
// log. No DDS; links only pliant_result_line.
//
// Thread-safety: a DeploymentProcess is used from one thread.

#include <sys/types.h>

#include <chrono>
#include <optional>
#include <string>
#include <vector>

#include "tools/pliant/launch/result_line.hpp"

namespace pliant::launch {

/// `<directory of the running executable>/pliant launch`: the launcher of the same build.
std::vector<std::string> launcher_beside_executable();

/// An evaluator's launcher: `launcher` as given (a path ending in `/pliant` gets `launch`
/// appended), or launcher_beside_executable() when it is empty.
std::vector<std::string> launcher_command(const std::string& launcher);

/// An evaluator's deployments directory: `given` if not empty, else $PLIANT_SOURCE_DIR/deployments,
/// else the first `deployments/` holding `marker` (a file name) in the running executable's
/// directory or up to five of its ancestors, else "deployments".
std::string find_deployments_dir(const std::string& given, const std::string& marker);

/// Removes the Fast DDS shared-memory segments no live process holds (`fastdds shm clean`,
/// quietly). Runs between deployments so that a killed run leaves nothing to the next.
void clean_shared_memory();

struct DeploymentProcessOptions {
  /// The child leads its own process group: a terminal's Ctrl-C then reaches only the
  /// driving program, which stops the launcher itself (with stop()).
  bool own_process_group = false;
};

class DeploymentProcess {
 public:
  /// Starts argv[0] (a path, not searched in $PATH) with argv[1..]; its stdout and stderr go
  /// to log_path (created or truncated). Throws std::runtime_error naming the log or the
  /// command when the log cannot be opened or the fork fails; when the exec fails the child
  /// exits with 127 and the log says why.
  DeploymentProcess(const std::vector<std::string>& argv, const std::string& log_path,
                    DeploymentProcessOptions options = {});
  /// A child still running is stopped (stop() with the default grace).
  ~DeploymentProcess();
  DeploymentProcess(const DeploymentProcess&) = delete;
  DeploymentProcess& operator=(const DeploymentProcess&) = delete;

  pid_t pid() const { return pid_; }
  const std::string& log_path() const { return log_path_; }
  /// The command line, words joined by spaces (for messages).
  std::string command_line() const;

  /// The exit code once the child has ended (128 + signal number if a signal ended it);
  /// nullopt while it runs. Does not block.
  std::optional<int> poll();
  /// Waits until the child ends or timeout_s (wall, from now) passes, then stop(grace_s).
  /// Returns the exit code.
  int wait(double timeout_s, double grace_s = 10.0);
  /// SIGINT now, SIGKILL if the child is still there grace_s later; returns the exit code.
  int stop(double grace_s = 10.0);

  /// Wall seconds since the start.
  double elapsed_s() const;
  /// Everything in the log so far.
  std::string log() const;
  /// The launcher's last `result:` line in the log (found = false if there is none yet).
  ResultLine result() const;

 private:
  /// Polls until the child has ended (true) or `seconds` have passed (false).
  bool ended_within(double seconds);

  std::vector<std::string> argv_;
  std::string log_path_;
  pid_t pid_ = -1;
  std::optional<int> exit_code_;
  std::chrono::steady_clock::time_point started_;
};

}  // namespace pliant::launch
