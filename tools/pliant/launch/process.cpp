#include "tools/pliant/launch/process.hpp"

#include <fcntl.h>
#include <sched.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <set>

extern char** environ;

namespace pliant::launch {

namespace {

/// Moves `fd` to a number >= 3 (close-on-exec), so that the child's dup2 onto 0/1/2 cannot
/// clobber another of its descriptors, even when the launcher runs with 0..2 closed.
int above_stdio(int fd) {
  if (fd < 0 || fd >= 3) return fd;
  const int moved = ::fcntl(fd, F_DUPFD_CLOEXEC, 3);
  ::close(fd);
  return moved;
}

void close_quietly(int& fd) {
  if (fd >= 0) ::close(fd);
  fd = -1;
}

/// Closes [first, last]; close_range where the kernel has it, else one by one (bounded by the
/// descriptor limit). Async-signal-safe.
void close_fds(unsigned first, unsigned last, unsigned limit) {
  if (first > last) return;
#ifdef SYS_close_range
  if (::syscall(SYS_close_range, first, last, 0) == 0) return;
#endif
  for (unsigned fd = first; fd <= last && fd < limit; ++fd) ::close(static_cast<int>(fd));
}

/// Writes "<prefix><errno text>)\n" to `fd`. Async-signal-safe: no allocation, no strerror.
void write_errno_line(int fd, const std::string& prefix, int err) {
  (void)!::write(fd, prefix.data(), prefix.size());
  const char* known = err == EPERM ? "not permitted: needs CAP_SYS_NICE or an RLIMIT_RTPRIO/RLIMIT_NICE allowance"
                      : err == EINVAL ? "invalid for this system"
                                      : nullptr;
  if (known) {
    (void)!::write(fd, known, std::strlen(known));
  } else {
    char digits[16];
    int n = 0;
    for (unsigned v = static_cast<unsigned>(err); n == 0 || v > 0; v /= 10) digits[n++] = static_cast<char>('0' + v % 10);
    (void)!::write(fd, "errno ", 6);
    while (n > 0) (void)!::write(fd, &digits[--n], 1);
  }
  (void)!::write(fd, ")\n", 2);
}

/// Applies `policy` to the calling process; on refusal writes why to `fd`. Async-signal-safe.
void apply_scheduling(const deployment::SchedulingPolicy& policy, const std::string& refusal_prefix, int fd) {
  using Kind = deployment::SchedulingPolicy::Kind;
  int rc = 0;
  switch (policy.kind) {
    case Kind::kInherit: return;
    case Kind::kFifo:
    case Kind::kRoundRobin: {
      sched_param param{};
      param.sched_priority = policy.value;
      rc = ::sched_setscheduler(0, policy.kind == Kind::kFifo ? SCHED_FIFO : SCHED_RR, &param);
      break;
    }
    case Kind::kNice: rc = ::setpriority(PRIO_PROCESS, 0, policy.value); break;
  }
  if (rc != 0) write_errno_line(fd, refusal_prefix, errno);
}

std::vector<std::string> child_environment(const SpawnRequest& request) {
  std::set<std::string> replaced;
  for (const auto& [name, value] : request.env) replaced.insert(name);
  std::vector<std::string> env;
  for (char** e = environ; e && *e; ++e) {
    const std::string entry = *e;
    const auto eq = entry.find('=');
    if (eq != std::string::npos && replaced.count(entry.substr(0, eq))) continue;
    env.push_back(entry);
  }
  // A later duplicate in the request wins, as it would with repeated setenv().
  for (auto it = request.env.begin(); it != request.env.end(); ++it) {
    bool overridden = false;
    for (auto later = std::next(it); later != request.env.end(); ++later) overridden |= later->first == it->first;
    if (!overridden) env.push_back(it->first + "=" + it->second);
  }
  return env;
}

}  // namespace

std::optional<SpawnedProcess> spawn_process(const SpawnRequest& request, std::string* error) {
  auto fail = [&](const std::string& what) -> std::optional<SpawnedProcess> {
    if (error) *error = what;
    return std::nullopt;
  };

  // Everything the child needs is prepared before fork: between fork and exec of a
  // multi-threaded process only async-signal-safe calls are allowed (no allocation).
  std::vector<std::string> env_strings = child_environment(request);
  std::vector<char*> envp;
  for (auto& s : env_strings) envp.push_back(s.data());
  envp.push_back(nullptr);
  std::string exe = request.executable;
  const std::string scheduling_refusal =
      "pliant launch: scheduling=\"" + request.scheduling.to_string() + "\" refused, running with the default policy (";
  std::vector<std::string> arg_strings;
  arg_strings.push_back(exe);
  arg_strings.insert(arg_strings.end(), request.args.begin(), request.args.end());
  std::vector<char*> argv;
  for (auto& s : arg_strings) argv.push_back(s.data());
  argv.push_back(nullptr);

  int out_pipe[2] = {-1, -1}, err_pipe[2] = {-1, -1}, exec_pipe[2] = {-1, -1};
  int devnull = -1;
  auto close_all = [&] {
    for (int* fd : {&out_pipe[0], &out_pipe[1], &err_pipe[0], &err_pipe[1], &exec_pipe[0], &exec_pipe[1], &devnull}) {
      close_quietly(*fd);
    }
  };
  if (::pipe2(out_pipe, O_CLOEXEC) != 0 || ::pipe2(err_pipe, O_CLOEXEC) != 0 || ::pipe2(exec_pipe, O_CLOEXEC) != 0) {
    const int e = errno;
    close_all();
    return fail(std::string("cannot create pipes: ") + std::strerror(e));
  }
  devnull = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  for (int* fd : {&out_pipe[0], &out_pipe[1], &err_pipe[0], &err_pipe[1], &exec_pipe[0], &exec_pipe[1], &devnull}) {
    *fd = above_stdio(*fd);
  }
  if (devnull < 0 || out_pipe[0] < 0 || out_pipe[1] < 0 || err_pipe[0] < 0 || err_pipe[1] < 0 || exec_pipe[0] < 0 ||
      exec_pipe[1] < 0) {
    const int e = errno;
    close_all();
    return fail(std::string("cannot set up the child's descriptors: ") + std::strerror(e));
  }
  rlimit nofile{};
  const unsigned fd_limit =
      ::getrlimit(RLIMIT_NOFILE, &nofile) == 0 && nofile.rlim_cur != RLIM_INFINITY && nofile.rlim_cur < 65536
          ? static_cast<unsigned>(nofile.rlim_cur)
          : 65536u;
  const pid_t parent = ::getpid();

  const pid_t pid = ::fork();
  if (pid < 0) {
    const int e = errno;
    close_all();
    return fail(std::string("fork failed: ") + std::strerror(e));
  }
  if (pid == 0) {
    // Child. Async-signal-safe calls only.
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, nullptr);
    struct sigaction dfl {};
    dfl.sa_handler = SIG_DFL;
    for (int sig = 1; sig < NSIG; ++sig) {
      if (sig != SIGKILL && sig != SIGSTOP) sigaction(sig, &dfl, nullptr);  // ignored signals survive exec
    }
    ::setpgid(0, 0);
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    // The launcher may have died between fork and prctl: then no death signal will come.
    if (::getppid() != parent) ::_exit(127);
    ::dup2(devnull, STDIN_FILENO);
    ::dup2(out_pipe[1], STDOUT_FILENO);
    ::dup2(err_pipe[1], STDERR_FILENO);
    apply_scheduling(request.scheduling, scheduling_refusal, STDERR_FILENO);
    const unsigned keep = static_cast<unsigned>(exec_pipe[1]);  // closed by exec (O_CLOEXEC)
    close_fds(3, keep - 1, fd_limit);
    close_fds(keep + 1, ~0u, fd_limit);
    ::execve(exe.c_str(), argv.data(), envp.data());
    const int e = errno;
    (void)!::write(exec_pipe[1], &e, sizeof e);
    ::_exit(127);
  }

  // Parent. Set the group here too: whichever of parent and child runs first, the group
  // exists before the launcher ever signals it.
  ::setpgid(pid, pid);
  close_quietly(out_pipe[1]);
  close_quietly(err_pipe[1]);
  close_quietly(exec_pipe[1]);
  close_quietly(devnull);
  if (!request.wait_for_exec) {
    ::fcntl(exec_pipe[0], F_SETFL, ::fcntl(exec_pipe[0], F_GETFL) | O_NONBLOCK);
    for (int fd : {out_pipe[0], err_pipe[0]}) ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) | O_NONBLOCK);
    SpawnedProcess p;
    p.pid = pid;
    p.stdout_fd = out_pipe[0];
    p.stderr_fd = err_pipe[0];
    p.exec_fd = exec_pipe[0];
    return p;
  }
  int exec_errno = 0;
  ssize_t got;
  do {
    got = ::read(exec_pipe[0], &exec_errno, sizeof exec_errno);
  } while (got < 0 && errno == EINTR);
  close_quietly(exec_pipe[0]);
  if (got == static_cast<ssize_t>(sizeof exec_errno)) {
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    close_all();
    return fail("cannot execute '" + exe + "': " + std::strerror(exec_errno));
  }
  for (int fd : {out_pipe[0], err_pipe[0]}) ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) | O_NONBLOCK);
  SpawnedProcess p;
  p.pid = pid;
  p.stdout_fd = out_pipe[0];
  p.stderr_fd = err_pipe[0];
  return p;
}

std::optional<std::string> exec_outcome(int& exec_fd, const std::string& executable, bool block) {
  if (exec_fd < 0) return std::string();
  if (block) ::fcntl(exec_fd, F_SETFL, ::fcntl(exec_fd, F_GETFL) & ~O_NONBLOCK);
  int exec_errno = 0;
  ssize_t got;
  do {
    got = ::read(exec_fd, &exec_errno, sizeof exec_errno);
  } while (got < 0 && errno == EINTR);
  if (got < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return std::nullopt;
  close_quietly(exec_fd);
  if (got == static_cast<ssize_t>(sizeof exec_errno))
    return "cannot execute '" + executable + "': " + std::strerror(exec_errno);
  return std::string();  // EOF: the exec closed the pipe
}

std::string describe_wait_status(int wait_status) {
  if (WIFEXITED(wait_status)) return "exited with status " + std::to_string(WEXITSTATUS(wait_status));
  if (WIFSIGNALED(wait_status)) return "exited with signal " + std::to_string(WTERMSIG(wait_status));
  return "changed state (wait status " + std::to_string(wait_status) + ")";
}

void LineSplitter::feed(std::string_view data, const Sink& sink) {
  while (!data.empty()) {
    const auto nl = data.find('\n');
    if (nl == std::string_view::npos) {
      pending_.append(data);
      while (pending_.size() >= max_line_) {
        sink(std::string_view(pending_).substr(0, max_line_));
        pending_.erase(0, max_line_);
      }
      return;
    }
    pending_.append(data.substr(0, nl));
    data.remove_prefix(nl + 1);
    if (!pending_.empty() && pending_.back() == '\r') pending_.pop_back();
    sink(pending_);
    pending_.clear();
  }
}

void LineSplitter::flush(const Sink& sink) {
  if (pending_.empty()) return;
  sink(pending_);
  pending_.clear();
}

bool drain_fd(int fd, LineSplitter& splitter, const LineSplitter::Sink& sink) {
  char buf[16384];
  for (;;) {
    const ssize_t got = ::read(fd, buf, sizeof buf);
    if (got > 0) {
      splitter.feed(std::string_view(buf, static_cast<std::size_t>(got)), sink);
      continue;
    }
    if (got < 0 && errno == EINTR) continue;
    if (got < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return true;
    return false;  // EOF or a real error: nothing more will come
  }
}

}  // namespace pliant::launch
