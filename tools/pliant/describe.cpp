#include "tools/pliant/describe.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <thread>

#include "tools/pliant/text_util.hpp"

namespace pliant::deployment {

namespace fs = std::filesystem;

const PortDescription* ComponentDescription::find_port(const std::string& name) const {
  for (const auto& p : ports)
    if (p.name == name) return &p;
  return nullptr;
}

const pliant::runtime::ParameterSpec* ComponentDescription::find_parameter(const std::string& name) const {
  for (const auto& p : parameters)
    if (p.name == name) return &p;
  return nullptr;
}

std::optional<ComponentDescription> parse_description(const std::string& json_text, std::string* error) {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return std::nullopt;
  };
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(json_text);
  } catch (const nlohmann::json::parse_error& e) {
    return fail(std::string("not JSON: ") + e.what());
  }
  if (!j.is_object()) return fail("not a JSON object");
  auto optional_string = [](const nlohmann::json& o, const char* key) {
    return o.contains(key) && o[key].is_string() ? o[key].get<std::string>() : std::string();
  };
  ComponentDescription d;
  if (!j.contains("type") || !j["type"].is_string()) return fail("no string 'type'");
  d.type = j["type"].get<std::string>();
  d.description = optional_string(j, "description");
  if (j.contains("role")) {
    if (!j["role"].is_string()) return fail("'role' is not a string");
    d.role = j["role"].get<std::string>();
    if (d.role != "none" && d.role != "scorer" && d.role != "bench") {
      return fail("'role' is '" + d.role + "': expected none, scorer or bench");
    }
  }
  if (j.contains("ports")) {
    if (!j["ports"].is_array()) return fail("'ports' is not an array");
    for (size_t i = 0; i < j["ports"].size(); ++i) {
      const auto& p = j["ports"][i];
      const std::string where = "ports[" + std::to_string(i) + "]";
      if (!p.is_object()) return fail(where + " is not an object");
      for (const char* key : {"name", "direction", "type"}) {
        if (!p.contains(key) || !p[key].is_string()) return fail(where + ": no string '" + key + "'");
      }
      PortDescription port;
      port.name = p["name"].get<std::string>();
      const std::string direction = p["direction"].get<std::string>();
      if (direction != "input" && direction != "output") {
        return fail(where + " ('" + port.name + "'): direction '" + direction + "' is neither input nor output");
      }
      port.input = direction == "input";
      port.type = p["type"].get<std::string>();
      port.topic = optional_string(p, "topic");
      port.qos = optional_string(p, "qos");
      port.description = optional_string(p, "description");
      d.ports.push_back(std::move(port));
    }
  }
  if (j.contains("parameters")) {
    if (!j["parameters"].is_array()) return fail("'parameters' is not an array");
    for (size_t i = 0; i < j["parameters"].size(); ++i) {
      try {
        d.parameters.push_back(pliant::runtime::ParameterSpec::from_json(j["parameters"][i]));
      } catch (const std::exception& e) {
        return fail("parameters[" + std::to_string(i) + "]: " + e.what());
      }
    }
  }
  return d;
}

ExecutableDescribeProvider::ExecutableDescribeProvider(std::vector<std::string> search_dirs, double timeout_s)
    : dirs_(std::move(search_dirs)), timeout_s_(timeout_s) {}

std::vector<std::string> ExecutableDescribeProvider::default_search_dirs() {
  std::vector<std::string> dirs;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) dirs.push_back(exe.parent_path().string());
  if (const char* path = std::getenv("PLIANT_COMPONENT_PATH")) {
    for (auto& d : split_any(path, ":")) dirs.push_back(d);
  }
  return dirs;
}

namespace {

bool is_executable_file(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec) && ::access(p.c_str(), X_OK) == 0;
}

struct RunOutput {
  std::string out, err;
  int status = 0;
  bool timed_out = false;
  std::string failure;  ///< could not start at all
};

/// Runs `exe --describe` with stdin from /dev/null, collecting stdout and stderr.
RunOutput run_describe(const std::string& exe, double timeout_s) {
  RunOutput r;
  int out_pipe[2], err_pipe[2];
  if (::pipe2(out_pipe, O_CLOEXEC) != 0) {
    r.failure = std::string("pipe: ") + std::strerror(errno);
    return r;
  }
  if (::pipe2(err_pipe, O_CLOEXEC) != 0) {
    r.failure = std::string("pipe: ") + std::strerror(errno);
    ::close(out_pipe[0]);
    ::close(out_pipe[1]);
    return r;
  }
  const pid_t pid = ::fork();
  if (pid < 0) {
    r.failure = std::string("fork: ") + std::strerror(errno);
    for (int fd : {out_pipe[0], out_pipe[1], err_pipe[0], err_pipe[1]}) ::close(fd);
    return r;
  }
  if (pid == 0) {
    // Child: only async-signal-safe calls until exec.
    const int devnull = ::open("/dev/null", O_RDONLY);
    if (devnull >= 0) ::dup2(devnull, STDIN_FILENO);
    ::dup2(out_pipe[1], STDOUT_FILENO);
    ::dup2(err_pipe[1], STDERR_FILENO);
    const char* argv[] = {exe.c_str(), "--describe", nullptr};
    ::execv(exe.c_str(), const_cast<char* const*>(argv));
    const char msg[] = "exec failed\n";
    (void)!::write(STDERR_FILENO, msg, sizeof msg - 1);
    ::_exit(127);
  }
  ::close(out_pipe[1]);
  ::close(err_pipe[1]);

  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  pollfd fds[2] = {{out_pipe[0], POLLIN, 0}, {err_pipe[0], POLLIN, 0}};
  std::string* sinks[2] = {&r.out, &r.err};
  int open_fds = 2;
  char buf[65536];
  while (open_fds > 0) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      r.timed_out = true;
      ::kill(pid, SIGKILL);
      break;
    }
    const int n = ::poll(fds, 2, static_cast<int>(left.count()));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) break;
    for (int i = 0; i < 2; ++i) {
      if (fds[i].fd < 0 || !(fds[i].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      const ssize_t got = ::read(fds[i].fd, buf, sizeof buf);
      if (got > 0) {
        sinks[i]->append(buf, static_cast<size_t>(got));
      } else if (got == 0 || errno != EINTR) {
        ::close(fds[i].fd);
        fds[i].fd = -1;
        --open_fds;
      }
    }
  }
  for (auto& f : fds)
    if (f.fd >= 0) ::close(f.fd);
  while (::waitpid(pid, &r.status, 0) < 0 && errno == EINTR) {
  }
  return r;
}

std::string first_line(const std::string& text) {
  const size_t b = text.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return {};
  return text.substr(b, text.find('\n', b) - b);
}

}  // namespace

void ExecutableDescribeProvider::prefetch(const std::vector<std::string>& types) {
  std::vector<std::string> to_run;  // distinct, not described yet
  for (const auto& t : types)
    if (!prefetched_.count(t) && std::find(to_run.begin(), to_run.end(), t) == to_run.end()) to_run.push_back(t);
  std::vector<DescribeResult> results(to_run.size());
  for (std::size_t first = 0; first < to_run.size(); first += kParallelDescribes) {
    std::vector<std::thread> threads;
    for (std::size_t i = first; i < std::min(to_run.size(), first + kParallelDescribes); ++i)
      threads.emplace_back([this, &to_run, &results, i] { results[i] = run(to_run[i]); });
    for (auto& t : threads) t.join();
  }
  for (std::size_t i = 0; i < to_run.size(); ++i) prefetched_.emplace(to_run[i], std::move(results[i]));
}

DescribeResult ExecutableDescribeProvider::describe(const std::string& type) {
  if (auto it = prefetched_.find(type); it != prefetched_.end()) return it->second;
  return run(type);
}

// Called from several threads at once by prefetch(): touches nothing but its arguments and the
// provider's constant members; run_describe's child makes only async-signal-safe calls.
DescribeResult ExecutableDescribeProvider::run(const std::string& type) const {
  DescribeResult result;
  std::string exe;
  for (const auto& dir : dirs_) {
    const fs::path candidate = fs::path(dir) / type;
    if (is_executable_file(candidate)) {
      exe = candidate.string();
      break;
    }
  }
  if (exe.empty()) {
    result.unknown_type = true;
    result.error = "no executable '" + type + "' in " + (dirs_.empty() ? std::string("(no search directories)") : join(dirs_)) +
                   " (searched: the pliant binary's directory, then $PLIANT_COMPONENT_PATH)";
    return result;
  }
  const RunOutput run = run_describe(exe, timeout_s_);
  const std::string command = "'" + exe + " --describe'";
  if (!run.failure.empty()) {
    result.error = command + " could not run: " + run.failure;
  } else if (run.timed_out) {
    std::ostringstream limit;
    limit << timeout_s_;
    result.error = command + " did not finish within " + limit.str() + " s (killed)";
  } else if (WIFSIGNALED(run.status)) {
    result.error = command + " died from signal " + std::to_string(WTERMSIG(run.status)) +
                   (run.err.empty() ? "" : ": " + first_line(run.err));
  } else if (WEXITSTATUS(run.status) != 0) {
    result.error = command + " exited with " + std::to_string(WEXITSTATUS(run.status)) +
                   (run.err.empty() ? "" : ": " + first_line(run.err));
  } else {
    std::string why;
    result.description = parse_description(run.out, &why);
    if (!result.description) result.error = command + " printed an invalid description: " + why;
  }
  return result;
}

std::vector<std::string> ExecutableDescribeProvider::known_types() const {
  std::vector<std::string> types;
  for (const auto& dir : dirs_) {
    std::error_code ec;
    for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
      if (is_executable_file(it->path())) types.push_back(it->path().filename().string());
    }
  }
  return types;
}

DescribeResult MapDescribeProvider::describe(const std::string& type) {
  DescribeResult result;
  const auto it = json_.find(type);
  if (it == json_.end()) {
    result.unknown_type = true;
    result.error = "no description of type '" + type + "'";
    return result;
  }
  std::string why;
  result.description = parse_description(it->second, &why);
  if (!result.description) result.error = "invalid description of '" + type + "': " + why;
  return result;
}

std::vector<std::string> MapDescribeProvider::known_types() const {
  std::vector<std::string> types;
  for (const auto& [k, v] : json_) types.push_back(k);
  return types;
}

}  // namespace pliant::deployment
