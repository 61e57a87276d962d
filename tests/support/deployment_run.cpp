#include "tests/support/deployment_run.hpp"

#include "tools/pliant/launch/result_line.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <regex>
#include <sstream>
#include <thread>

namespace pliant::testing {

using Clock = std::chrono::steady_clock;

std::string source_dir() {
  const char* s = std::getenv("PLIANT_SOURCE_DIR");
  return s ? s : PLIANT_TEST_SOURCE_DIR;
}

std::vector<std::string> launcher_command() {
  std::vector<std::string> argv;
  if (const char* env = std::getenv("PLIANT_LAUNCHER")) {
    std::istringstream words(env);
    for (std::string w; words >> w;) argv.push_back(w);
    return argv;
  }
  const char* b = std::getenv("PLIANT_BUILD_DIR");
  argv.push_back(std::string(b ? b : PLIANT_TEST_BUILD_DIR) + "/bin/pliant");
  argv.emplace_back("launch");
  return argv;
}

double DeploymentOutcome::at(const std::string& name) const {
  const auto it = figures.find(name);
  return it == figures.end() ? std::nan("") : it->second;
}

std::string DeploymentOutcome::tail() const { return log.size() > 4000 ? log.substr(log.size() - 4000) : log; }

LaunchedDeployment start_deployment(const std::string& deployment, const std::vector<std::string>& args,
                                    double duration_s, const std::string& tag) {
  LaunchedDeployment l;
  l.log_path = "/tmp/pliant_test_" + tag + "_" + std::to_string(::getpid()) + ".log";
  std::vector<std::string> argv = launcher_command();
  argv.push_back(source_dir() + "/deployments/" + deployment);
  argv.insert(argv.end(), args.begin(), args.end());
  argv.emplace_back("--duration");
  argv.push_back(std::to_string(duration_s));
  l.started = Clock::now();
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int fd = ::open(l.log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      ::dup2(fd, 1);
      ::dup2(fd, 2);
      ::close(fd);
    }
    std::vector<char*> cargv;
    for (auto& a : argv) cargv.push_back(a.data());
    cargv.push_back(nullptr);
    ::execv(cargv[0], cargv.data());
    std::perror("execv");
    ::_exit(127);
  }
  l.pid = pid;
  return l;
}

void parse_result(const std::string& log, DeploymentOutcome* o) {
  const pliant::launch::ResultLine r = pliant::launch::parse_result_line(log);
  o->have_result = r.found;
  o->success = r.success;
  o->figures = r.figures;
}

DeploymentOutcome wait_deployment(const LaunchedDeployment& l, double timeout_s) {
  DeploymentOutcome o;
  int status = 0;
  const auto deadline = l.started + std::chrono::duration<double>(timeout_s);
  while (true) {
    const pid_t r = ::waitpid(l.pid, &status, WNOHANG);
    if (r == l.pid) break;
    if (Clock::now() > deadline) {
      ::kill(l.pid, SIGINT);
      std::this_thread::sleep_for(std::chrono::seconds(10));
      if (::waitpid(l.pid, &status, WNOHANG) != l.pid) {
        ::kill(l.pid, SIGKILL);
        ::waitpid(l.pid, &status, 0);
      }
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  o.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  o.wall_s = std::chrono::duration<double>(Clock::now() - l.started).count();
  std::ifstream f(l.log_path);
  std::stringstream ss;
  ss << f.rdbuf();
  o.log = ss.str();
  parse_result(o.log, &o);
  return o;
}

DeploymentOutcome run_deployment(const std::string& deployment, const std::vector<std::string>& args,
                                 const std::string& tag, double duration_s) {
  const LaunchedDeployment l = start_deployment(deployment, args, duration_s, tag);
  DeploymentOutcome o = wait_deployment(l, duration_s + 30.0);
  std::printf("[%s] %.1f s wall, exit %d: %s\n", tag.c_str(), o.wall_s, o.exit_code,
              o.have_result ? "" : "(no result line)");
  for (const auto& [k, v] : o.figures) std::printf("    %s = %g\n", k.c_str(), v);
  if (o.have_result) std::remove(l.log_path.c_str());
  return o;
}

}  // namespace pliant::testing
