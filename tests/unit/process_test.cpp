// spawn_process (tools/pliant/launch/process.hpp): the scheduling a deployment asks for is the
// one the program runs with, or the program says on its stderr why not.
#include <gtest/gtest.h>
#include <poll.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <sstream>
#include <string>
#include <vector>

#include "tools/pliant/launch/process.hpp"

namespace {

using pliant::deployment::SchedulingPolicy;
using pliant::launch::SpawnRequest;

struct Ran {
  std::string out, err;
  int status = -1;
};

// Runs `sh -c 'cat /proc/self/stat'` with `policy`: the stat is that of a process the spawned
// program forked, so it also pins that the policy is inherited (threads are created the same
// way, with clone, and a component's DDS and timer threads must run with its policy).
Ran run_stat(const std::string& policy_text) {
  SpawnRequest req;
  req.executable = "/bin/sh";
  req.args = {"-c", "cat /proc/self/stat"};
  std::string why;
  const auto policy = SchedulingPolicy::parse(policy_text, &why);
  EXPECT_TRUE(policy) << why;
  if (policy) req.scheduling = *policy;
  std::string error;
  const auto p = pliant::launch::spawn_process(req, &error);
  EXPECT_TRUE(p) << error;
  Ran r;
  if (!p) return r;
  std::vector<pollfd> fds = {{p->stdout_fd, POLLIN, 0}, {p->stderr_fd, POLLIN, 0}};
  std::string* sinks[] = {&r.out, &r.err};
  int open_fds = 2;
  while (open_fds > 0 && ::poll(fds.data(), fds.size(), 5000) > 0) {
    for (size_t i = 0; i < fds.size(); ++i) {
      if (fds[i].fd < 0 || !(fds[i].revents & (POLLIN | POLLHUP))) continue;
      char buf[4096];
      const ssize_t n = ::read(fds[i].fd, buf, sizeof buf);
      if (n > 0) {
        sinks[i]->append(buf, static_cast<size_t>(n));
      } else if (n == 0) {
        ::close(fds[i].fd);
        fds[i].fd = -1;
        --open_fds;
      }
    }
  }
  ::waitpid(p->pid, &r.status, 0);
  return r;
}

// Fields of /proc/<pid>/stat after the command name: index 0 is field 3 (state).
std::vector<long long> stat_fields(const std::string& stat) {
  std::istringstream in(stat.substr(stat.rfind(')') + 2));
  std::vector<long long> f;
  std::string w;
  while (in >> w) {
    try {
      f.push_back(std::stoll(w));
    } catch (...) {
      f.push_back(0);  // the state letter
    }
  }
  return f;
}
long long field(const std::vector<long long>& f, int n) { return f.at(static_cast<size_t>(n - 3)); }

int own_nice() { return ::getpriority(PRIO_PROCESS, 0); }

}  // namespace

TEST(SpawnProcess, NiceValueIsAppliedToTheProgram) {
  const int target = std::min(own_nice() + 7, 19);  // raising nice is always allowed
  const Ran r = run_stat("nice:" + std::to_string(target));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.err, "");
  EXPECT_EQ(field(stat_fields(r.out), 19), target) << r.out;
}

TEST(SpawnProcess, InheritLeavesTheLaunchersPolicy) {
  const Ran r = run_stat("inherit");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto f = stat_fields(r.out);
  EXPECT_EQ(field(f, 19), own_nice());
  EXPECT_EQ(field(f, 41), sched_getscheduler(0));
}

TEST(SpawnProcess, RealTimePolicyIsAppliedOrRefusedOnStderr) {
  const Ran r = run_stat("fifo:7");
  ASSERT_EQ(r.status, 0) << r.err;  // the program runs either way
  const auto f = stat_fields(r.out);
  sched_param probe{};
  probe.sched_priority = 1;
  // Whether this host grants real-time scheduling: try it on a throwaway child.
  const pid_t c = ::fork();
  if (c == 0) ::_exit(::sched_setscheduler(0, SCHED_FIFO, &probe) == 0 ? 0 : 1);
  int st = 0;
  ::waitpid(c, &st, 0);
  if (WIFEXITED(st) && WEXITSTATUS(st) == 0) {
    EXPECT_EQ(r.err, "");
    EXPECT_EQ(field(f, 41), SCHED_FIFO) << r.out;
    EXPECT_EQ(field(f, 40), 7) << r.out;
  } else {
    EXPECT_NE(r.err.find("pliant launch: scheduling=\"fifo:7\" refused, running with the default policy (not "
                         "permitted: needs CAP_SYS_NICE"),
              std::string::npos)
        << r.err;
    EXPECT_EQ(field(f, 41), sched_getscheduler(0));
  }
}
