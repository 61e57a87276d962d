// launch::DeploymentProcess, the child-process runner of the evaluators, the latency probe
// and the integration tests: exit codes, the log, the result line, the SIGINT-then-SIGKILL
// ladder on a deadline, and its errors. Driven with /bin/sh stand-ins for a launcher.
#include <gtest/gtest.h>

#include <signal.h>
#include <unistd.h>

#include <cstdio>
#include <stdexcept>
#include <string>

#include "tools/pliant/launch/deployment_process.hpp"

namespace {

using pliant::launch::DeploymentProcess;
using pliant::launch::DeploymentProcessOptions;

std::string log_path(const std::string& tag) {
  return "/tmp/pliant_deployment_process_test_" + tag + "_" + std::to_string(::getpid()) + ".log";
}

DeploymentProcess shell(const std::string& script, const std::string& tag, DeploymentProcessOptions o = {}) {
  return DeploymentProcess({"/bin/sh", "-c", script}, log_path(tag), o);
}

}  // namespace

TEST(DeploymentProcess, ExitCodeLogAndResultLine) {
  auto p = shell("echo starting; echo 'bench | result: success x=9' ; echo 'result: failure a=1.5 b=nan'; exit 2", "result");
  EXPECT_EQ(p.wait(10.0), 2);
  EXPECT_EQ(p.poll(), 2);
  EXPECT_NE(p.log().find("starting"), std::string::npos);
  const auto r = p.result();
  ASSERT_TRUE(r.found);
  EXPECT_FALSE(r.success);
  EXPECT_DOUBLE_EQ(r.figures.at("a"), 1.5);
  EXPECT_EQ(r.figures.count("x"), 0u);  // a component's quoted line is not the launcher's
  EXPECT_NE(p.command_line().find("/bin/sh -c"), std::string::npos);
  std::remove(p.log_path().c_str());
}

TEST(DeploymentProcess, StderrGoesToTheLogToo) {
  auto p = shell("echo oops >&2", "stderr");
  EXPECT_EQ(p.wait(10.0), 0);
  EXPECT_NE(p.log().find("oops"), std::string::npos);
  EXPECT_FALSE(p.result().found);
  std::remove(p.log_path().c_str());
}

TEST(DeploymentProcess, DeadlineSendsSigintFirst) {
  // A launcher that handles SIGINT (stops its components) and exits with its own code.
  auto p = shell("trap 'echo stopping; exit 7' INT; echo ready; while :; do sleep 0.02; done", "sigint");
  EXPECT_EQ(p.wait(0.3, 5.0), 7);
  EXPECT_NE(p.log().find("stopping"), std::string::npos);
  std::remove(p.log_path().c_str());
}

TEST(DeploymentProcess, SigkillAfterTheGracePeriod) {
  auto p = shell("trap '' INT; while :; do sleep 0.02; done", "sigkill");
  EXPECT_EQ(p.wait(0.2, 0.3), 128 + SIGKILL);
  std::remove(p.log_path().c_str());
}

TEST(DeploymentProcess, ExecFailureIsExit127WithTheReasonInTheLog) {
  DeploymentProcess p({"/nonexistent/pliant", "launch"}, log_path("exec"));
  EXPECT_EQ(p.wait(10.0), 127);
  EXPECT_NE(p.log().find("cannot execute '/nonexistent/pliant'"), std::string::npos);
  std::remove(p.log_path().c_str());
}

TEST(DeploymentProcess, UnwritableLogAndEmptyCommandThrow) {
  try {
    DeploymentProcess p({"/bin/true"}, "/nonexistent_dir/x.log");
    FAIL() << "no throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent_dir/x.log"), std::string::npos) << e.what();
  }
  EXPECT_THROW(DeploymentProcess({}, log_path("empty")), std::runtime_error);
}

TEST(DeploymentProcess, DestructorStopsARunningChild) {
  pid_t pid = -1;
  {
    DeploymentProcess p({"/bin/sleep", "30"}, log_path("dtor"));
    pid = p.pid();
    EXPECT_FALSE(p.poll().has_value());
  }
  EXPECT_EQ(::kill(pid, 0), -1);  // gone and reaped
  std::remove(log_path("dtor").c_str());
}

TEST(DeploymentProcess, OwnProcessGroup) {
  auto p = shell("exec sleep 5", "pgid", DeploymentProcessOptions{true});
  EXPECT_EQ(::getpgid(p.pid()), p.pid());
  p.stop(5.0);
  auto q = shell("exec sleep 5", "pgid2");
  EXPECT_EQ(::getpgid(q.pid()), ::getpgrp());
  q.stop(5.0);
  std::remove(p.log_path().c_str());
  std::remove(q.log_path().c_str());
}

// The launcher's start lines, as the tests and benches that kill a process by name read them.
TEST(LauncherOutput, StartedLinesInOrderWithRespawnsAndContainers) {
  const std::string log =
      "launch x.xml: deployment 'x', domain 3, wall clock, 3 components on this host; run r\n"
      "started talker (pid 101)\n"
      "talker   | 12:00:00.000 INFO  started talker (pid 999)\n"  // a component's line is not the launcher's
      "started container box (pid 102)\n"
      "started listener (pid 102, in container box)\n"
      "started talker (pid 103, respawn 1/3) 0.20 s after it exited\n"
      "started broken (pid x)\n";
  const auto all = pliant::launch::parse_started_lines(log);
  ASSERT_EQ(all.size(), 4u);
  EXPECT_EQ(all[1].instance, "container box");
  EXPECT_EQ(all[2].instance, "listener");
  EXPECT_EQ(all[2].pid, 102);
  EXPECT_EQ(pliant::launch::started_pids(log, "talker"), (std::vector<long>{101, 103}));
  EXPECT_TRUE(pliant::launch::started_pids(log, "talk").empty());
  EXPECT_TRUE(pliant::launch::started_pids("", "talker").empty());
}
