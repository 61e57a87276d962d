#pragma once
// The supervisor behind `pliant launch`: checks a deployment, starts its components as
// processes, drives their lifecycle from pliant/status, supervises them (respawn, hang
// detection), ends the run on a task result, a failure, --duration or a signal, and stops
// everything with a SIGINT -> SIGTERM -> SIGKILL ladder.
//
// Output contract (what scripts and tests may rely on; see also launch_command.cpp):
//  - every line a component prints (stdout or stderr) is printed to `out` as
//    "<name padded> | <line>";
//  - the launcher's own progress lines are unprefixed, among them
//      "launch <file>: deployment '<d>', domain <n>, ... run <run id>",
//      "discovery server <ip:port> (this launcher; ...)" (LaunchOptions::discovery_server),
//      "started <name> (pid <pid>)", "started <name> (pid <pid>, respawn <n>/<max>) <s> s after it exited",
//      "configured <name>", "active <name>",
//      "all <n> components active <t> s after launch",
//      "respawn <name> (<n>/<max>): <exited with status s | exited with signal s>; next start in <d> s",
//      "ignored task result from <name> of run <id>" (a result of another run),
//      "<name> needed SIGTERM|SIGKILL to stop";
//  - a <container> is one process, `pliant_container`, whose output lines are prefixed with
//    the container's name (each line names its component: "[talker] ..."); it adds
//      "started container <c> (pid <pid>): <name>, <name>, ..." followed by
//      "started <name> (pid <pid>, in container <c>)" for each member (respawn: "started
//      container <c> (pid <pid>, respawn <n>/<max>) <s> s after it exited: ..."),
//      "respawn container <c> (<n>/<max>): <exited with ...>; next start in <d> s",
//      "error: container '<c>' failed: ..."; the members' lifecycles are driven one by one
//    as for processes, the container's respawn policy restarts all of them;
//  - the run's last line is one of
//      "result: success|failure name=value ..."   (a TaskResult of this run arrived; out)
//      "result: timeout after <S> s"              (--duration expired; out)
//      "error: ..."                               (a failure, naming the component; err), e.g.
//      "error: result lost: component '<name>' ..." (it could not publish its task result)
//      "error: deployment '<d>' is already running on domain <n>: ..." (refused; err)
//      "stopped by pliant stop ..."               (a Stop{shutdown} for this run; out)
//      "stopped by SIG..."                        (the launcher was signalled; out)
//      "all components exited"                    (nothing left to supervise; out)
//    and with json_result one more line on `out` follows it: the outcome as one JSON object
//    (result_json() below).
//
// Run isolation: every launch has a run id, passes it to its components (--run-id) and
// accepts only their status and task results; it announces itself latched on pliant/launch
// while it runs and, unless allow_concurrent, refuses to start when another launch of the
// same deployment name runs on the domain (waiting up to kAnnouncementWait for announcements).

#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "tools/pliant/launch/result_line.hpp"

namespace pliant::launch {

/// Exit status of a launch.
enum ExitCode : int {
  kExitSuccess = 0,      ///< task result success (or every component exited by itself with status 0)
  kExitError = 1,        ///< invalid deployment, a component failed, or not ready in time
  kExitTaskFailure = 2,  ///< task result failure
  kExitTimeout = 3,      ///< --duration expired without a task result
  kExitStopped = 4,      ///< ended by a Stop{shutdown=true} for this run (`pliant stop`)
  kExitConcurrent = 5,   ///< refused: another launch of this deployment runs on the domain
  // 64: bad command line (pliant::cli::kExitUsage, as in every subcommand).
  // 128 + signal number when the launcher was stopped by SIGINT (130), SIGTERM (143), SIGHUP (129).
};

struct LaunchOptions {
  std::string file;                           ///< deployment XML
  std::map<std::string, std::string> args;    ///< name:=value overrides of the file's <arg>s
  /// Host this launcher serves: components whose host is this, empty or "localhost" are
  /// started here, the others are expected to be started elsewhere. Empty: start all.
  std::string host;
  double duration_s = 0;          ///< wall s bounding the whole run; 0: unbounded
  double ready_timeout_s = 20;    ///< wall s from the first start until every local component is active
  // The heartbeat timeout is the deployment's (ComponentSpec::heartbeat_timeout_s).
  double resend_period_s = 0.2;    ///< lifecycle commands are volatile: resend while the state is unchanged
  /// Start even if another launch of the same deployment runs on the domain (the runs are
  /// isolated by run id: each accepts only its own components' results).
  bool allow_concurrent = false;
  /// Run id to use instead of a fresh "<host>-<pid>-<wall ns>": the launchers of one
  /// multi-host run (--host) share it, so each accepts the others' results and announcements.
  std::string run_id;
  /// After the last line, print the outcome as one JSON object on its own line (--json-result).
  bool json_result = false;
  /// Sim clock mode instead of the deployment's clock_mode (--clock-mode): "lockstep", "free",
  /// "ticks"; empty: the deployment's.
  std::string clock_mode;
  /// Readers outside the deployment that every output waits for (with the deployment's own)
  /// before sim time starts, and on a wall clock before any component is activated (at most
  /// kOutputMatchWait, then a warning names the outputs still short of readers): 1 with
  /// --record (the recorder reads every topic), so that the recording starts at each writer's
  /// first sample.
  int extra_readers = 0;
  /// Discovery server hosted by this launcher (--discovery-server), "ip:port"; empty: none,
  /// the components discover each other as the environment says (simple discovery, or the
  /// clients of an outside server when $ROS_DISCOVERY_SERVER is set). With a server the
  /// launcher's participant is the SERVER (the GUID prefix of `fastdds discovery -i 0`) and
  /// every process it starts, components and containers, gets ROS_DISCOVERY_SERVER=<ip:port>
  /// and joins as a CLIENT (runtime::DdsOptions::discovery): discovery costs each process per
  /// server instead of per peer (docs/performance.md, "Launch"). The price: only clients of the
  /// server see the deployment (tools: ROS_DISCOVERY_SERVER=<ip:port> pliant topic list, which
  /// makes them super clients); Cyclone DDS and simple-discovery tools see nothing.
  std::string discovery_server;
  double sigint_grace_s = 3;       ///< stop ladder: SIGINT, then SIGTERM after this
  double sigterm_grace_s = 2;      ///< then SIGKILL after this
  /// Where component executables are looked up, in order. Empty: the directory of the running
  /// executable, then $PLIANT_COMPONENT_PATH (the same places `pliant check` looks).
  std::vector<std::string> component_dirs;

  /// Checks ranges (timeouts > 0, duration >= 0, ...); names the first bad field in `why`.
  bool IsValid(std::string* why = nullptr) const;
};

class Launcher {
 public:
  /// `out` receives progress and component output, `err` diagnostics; both must outlive run().
  explicit Launcher(LaunchOptions options, std::FILE* out = stdout, std::FILE* err = stderr);
  ~Launcher();
  Launcher(const Launcher&) = delete;
  Launcher& operator=(const Launcher&) = delete;

  /// Runs the deployment to its end and returns the exit status (ExitCode or 128 + signal).
  /// Every child is reaped before it returns. Run it once per Launcher, from a thread that
  /// lives until it returns (children get SIGKILL when the spawning thread ends).
  ///
  /// The process becomes a child subreaper (PR_SET_CHILD_SUBREAPER), so that helpers a
  /// component started are re-parented to it, and reaped by it, when the component dies.
  ///
  /// Signals: SIGINT, SIGTERM, SIGHUP and SIGCHLD are received through a signalfd, so they
  /// must be blocked in every thread of the process; call block_launcher_signals() first
  /// thing in main(), before any thread exists (run() blocks them in its own thread too,
  /// which covers the DDS threads it creates).
  int run();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// How long a launch waits for the announcements of other launches on its domain before it
/// decides it is alone: at least kDiscoveryWindow after joining the domain (the time discovery
/// takes to show it the other launchers' participants), then until each launcher of the same
/// deployment it discovered has announced itself, at most kAnnouncementWait after joining.
inline constexpr double kDiscoveryWindow = 0.25;
inline constexpr double kAnnouncementWait = 1.0;
/// How long the clock master's activation waits for the deployment's outputs to match their
/// readers once everything else is active (sim deployments), and a wall-clock deployment's
/// activation for the extra readers (--record) once everything is configured (see
/// outputs_matched_or_waited).
inline constexpr double kOutputMatchWait = 2.0;
/// After a Stop{shutdown}, how long the components get to finalise and exit by themselves
/// before the SIGINT -> SIGTERM -> SIGKILL ladder starts on those left.
inline constexpr double kShutdownGrace = 3.0;

/// One figure of a task result.
struct ResultFigure {
  std::string name;
  double value = 0;
  std::string unit;
};

/// The --json-result line: {"outcome": "success|failure|timeout|error|stopped|signal|exited|refused",
/// "success": bool, "exit_code": n, "figures": {"<name>": {"value": v, "unit": "u"}},
/// "message": "...", "source": "<instance>", "run_id": "...", "line": "<the last text line>"}.
/// Non-finite values become null (JSON has no NaN).
std::string result_json(const std::string& outcome, int exit_code, bool success, const std::vector<ResultFigure>& figures,
                        const std::string& message, const std::string& source, const std::string& run_id,
                        const std::string& line);

/// Blocks SIGINT, SIGTERM, SIGHUP and SIGCHLD in the calling thread (threads created
/// afterwards inherit the mask), resets SIGINT, SIGTERM and SIGCHLD to their default
/// disposition (an inherited "ignore" would discard them before the signalfd sees them) and
/// ignores SIGPIPE (a closed output pipe must not kill the supervisor before it has stopped
/// its children).
void block_launcher_signals();

}  // namespace pliant::launch
