#pragma once
// Child processes of `pliant launch`: spawning with piped output, and the small pieces of
// process bookkeeping the supervisor needs (wait-status text, line splitting).

#include <sys/types.h>

#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "tools/pliant/deployment.hpp"

namespace pliant::launch {

struct SpawnRequest {
  std::string executable;         ///< path of the program; not searched in $PATH
  std::vector<std::string> args;  ///< argv[1..]; argv[0] is `executable`
  /// Set (or replace) on top of the launcher's own environment, in order.
  std::vector<std::pair<std::string, std::string>> env;
  /// Applied in the child before exec, so every thread of the program inherits it (no
  /// SCHED_RESET_ON_FORK: that flag also resets the threads, which clone). When the system
  /// refuses it (no CAP_SYS_NICE / RLIMIT_RTPRIO), the program still runs, with the
  /// launcher's policy, and the refusal is the first line of its stderr.
  deployment::SchedulingPolicy scheduling;
  /// true: spawn_process() returns only once the child's exec has happened (or failed). false:
  /// it returns right after the fork, with SpawnedProcess::exec_fd to learn the exec's outcome
  /// later (exec_outcome()), so that a launcher starting many processes does not wait, one
  /// process after the other, for each child to be scheduled and exec (on a loaded 2-core
  /// machine that wait was 0.1-0.6 s per child: tests/bench/launch_bench.cpp).
  bool wait_for_exec = true;
};

struct SpawnedProcess {
  pid_t pid = -1;      ///< also the id of the child's own process group
  int stdout_fd = -1;  ///< read ends of the child's stdout/stderr: non-blocking, close-on-exec
  int stderr_fd = -1;
  /// With SpawnRequest::wait_for_exec false: the read end (non-blocking, close-on-exec) of a
  /// pipe the child's exec closes; pass it to exec_outcome(). -1 otherwise.
  int exec_fd = -1;
};

/// Forks and execs `request`. The child
///  - is killed with SIGKILL when the thread that spawned it ends (PR_SET_PDEATHSIG), and
///    exits at once if the launcher was already gone before that took effect, so no child
///    outlives the launcher even when the launcher itself is killed with SIGKILL;
///  - leads its own process group: a terminal's Ctrl-C reaches only the launcher, which then
///    stops the components in order, and the launcher can signal a component together with
///    any helper processes it started;
///  - runs with `request.scheduling`, or says on its stderr why it could not;
///  - starts with stdin from /dev/null, stdout and stderr into pipes, an empty signal mask,
///    default signal dispositions and no file descriptors other than 0, 1 and 2.
/// Returns nullopt and sets `error` (e.g. "cannot execute '/x/y': No such file or directory")
/// when the pipes, the fork or the exec fail; no child is left behind in that case.
///
/// Because of PR_SET_PDEATHSIG, call this from a thread that lives as long as the child should.
std::optional<SpawnedProcess> spawn_process(const SpawnRequest& request, std::string* error);

/// The outcome of a child's exec on `exec_fd` (SpawnedProcess::exec_fd): nullopt while it is
/// not known yet (only when !block), "" when the exec happened, else the error ("cannot execute
/// '<executable>': <errno text>"). Closes `exec_fd` and sets it to -1 once the outcome is known;
/// with `block`, waits for it (after the child has exited, it is known at once).
std::optional<std::string> exec_outcome(int& exec_fd, const std::string& executable, bool block);

/// A waitpid() status as text: "exited with status 1", "exited with signal 9".
std::string describe_wait_status(int wait_status);

/// Splits a byte stream into lines. A final line without '\n' is held until more data or
/// flush(); a line longer than `max_line` bytes is emitted in pieces rather than buffered
/// without bound (a component printing binary junk must not exhaust the launcher's memory).
class LineSplitter {
 public:
  using Sink = std::function<void(std::string_view line)>;
  explicit LineSplitter(std::size_t max_line = 64 * 1024) : max_line_(max_line) {}

  /// Emits every complete line of `data` (without the '\n' and a trailing '\r').
  void feed(std::string_view data, const Sink& sink);
  /// Emits the held partial line, if any.
  void flush(const Sink& sink);

 private:
  std::string pending_;
  std::size_t max_line_;
};

/// Reads everything currently available from the non-blocking `fd` into `splitter`.
/// Returns false once the write end is closed (EOF) or the read fails; true while it is open.
bool drain_fd(int fd, LineSplitter& splitter, const LineSplitter::Sink& sink);

}  // namespace pliant::launch
