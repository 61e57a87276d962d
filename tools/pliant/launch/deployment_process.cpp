#include "tools/pliant/launch/deployment_process.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace pliant::launch {

namespace {

using Clock = std::chrono::steady_clock;

int exit_code_of(int status) { return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status); }

}  // namespace

namespace {
// The running executable's directory ("." if /proc/self/exe cannot be read).
std::string executable_dir() {
  char self[4096];
  const ssize_t n = ::readlink("/proc/self/exe", self, sizeof(self) - 1);
  const std::string path = n > 0 ? std::string(self, static_cast<std::size_t>(n)) : std::string("./x");
  return path.substr(0, path.rfind('/'));
}
}  // namespace

std::vector<std::string> launcher_beside_executable() { return {executable_dir() + "/pliant", "launch"}; }

std::vector<std::string> launcher_command(const std::string& launcher) {
  if (launcher.empty()) return launcher_beside_executable();
  if (launcher.size() > 7 && launcher.compare(launcher.size() - 7, 7, "/pliant") == 0) return {launcher, "launch"};
  return {launcher};
}

std::string find_deployments_dir(const std::string& given, const std::string& marker) {
  if (!given.empty()) return given;
  if (const char* s = std::getenv("PLIANT_SOURCE_DIR")) return std::string(s) + "/deployments";
  std::string d = executable_dir();
  for (int i = 0; i < 6 && !d.empty(); ++i) {
    if (std::filesystem::exists(d + "/deployments/" + marker)) return d + "/deployments";
    d = d.substr(0, d.rfind('/'));
  }
  return "deployments";
}

void clean_shared_memory() { (void)std::system("fastdds shm clean > /dev/null 2>&1"); }

DeploymentProcess::DeploymentProcess(const std::vector<std::string>& argv, const std::string& log_path,
                                     DeploymentProcessOptions options)
    : argv_(argv), log_path_(log_path) {
  if (argv_.empty()) throw std::runtime_error("DeploymentProcess: empty command");
  const int fd = ::open(log_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error("DeploymentProcess: cannot write log '" + log_path_ + "': " + std::strerror(errno));
  // Everything the child touches is prepared here: between fork and exec only
  // async-signal-safe calls.
  std::vector<char*> cargv;
  for (auto& a : argv_) cargv.push_back(a.data());
  cargv.push_back(nullptr);
  const std::string exec_failed = "cannot execute '" + argv_[0] + "'\n";
  started_ = Clock::now();
  const pid_t pid = ::fork();
  if (pid < 0) {
    const int e = errno;
    ::close(fd);
    throw std::runtime_error("DeploymentProcess: fork for '" + command_line() + "' failed: " + std::strerror(e));
  }
  if (pid == 0) {
    if (options.own_process_group) ::setpgid(0, 0);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    ::execv(cargv[0], cargv.data());
    const ssize_t ignored = ::write(2, exec_failed.data(), exec_failed.size());
    (void)ignored;
    ::_exit(127);
  }
  if (options.own_process_group) ::setpgid(pid, pid);  // also here: no race with an early stop()
  ::close(fd);
  pid_ = pid;
}

DeploymentProcess::~DeploymentProcess() {
  if (pid_ > 0 && !poll()) stop();
}

std::string DeploymentProcess::command_line() const {
  std::string s;
  for (const auto& a : argv_) s += (s.empty() ? "" : " ") + a;
  return s;
}

std::optional<int> DeploymentProcess::poll() {
  if (exit_code_ || pid_ <= 0) return exit_code_;
  int status = 0;
  if (::waitpid(pid_, &status, WNOHANG) == pid_) exit_code_ = exit_code_of(status);
  return exit_code_;
}

bool DeploymentProcess::ended_within(double seconds) {
  const auto deadline = Clock::now() + std::chrono::duration<double>(seconds);
  while (!poll()) {
    if (Clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return true;
}

int DeploymentProcess::wait(double timeout_s, double grace_s) {
  return ended_within(timeout_s) ? *exit_code_ : stop(grace_s);
}

int DeploymentProcess::stop(double grace_s) {
  if (poll()) return *exit_code_;
  ::kill(pid_, SIGINT);
  if (ended_within(grace_s)) return *exit_code_;
  std::fprintf(stderr, "'%s' (pid %d) still running %.1f s after SIGINT: SIGKILL\n", command_line().c_str(),
               static_cast<int>(pid_), grace_s);
  ::kill(pid_, SIGKILL);
  int status = 0;
  ::waitpid(pid_, &status, 0);
  exit_code_ = exit_code_of(status);
  return *exit_code_;
}

double DeploymentProcess::elapsed_s() const { return std::chrono::duration<double>(Clock::now() - started_).count(); }

std::string DeploymentProcess::log() const {
  std::ifstream f(log_path_);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

ResultLine DeploymentProcess::result() const { return parse_result_file(log_path_); }

}  // namespace pliant::launch
