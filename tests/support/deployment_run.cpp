#include "tests/support/deployment_run.hpp"

#include "tools/pliant/launch/result_line.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace pliant::testing {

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
  l.process = std::make_shared<launch::DeploymentProcess>(argv, l.log_path);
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
  o.exit_code = l.process->wait(std::max(0.0, timeout_s - l.process->elapsed_s()));
  o.wall_s = l.process->elapsed_s();
  o.log = l.process->log();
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

std::string read_text_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::optional<pid_t> started_pid(const std::string& launcher_log, const std::string& instance, int nth) {
  const auto pids = pliant::launch::started_pids(launcher_log, instance);
  if (nth < 0 || static_cast<std::size_t>(nth) >= pids.size()) return std::nullopt;
  return static_cast<pid_t>(pids[static_cast<std::size_t>(nth)]);
}

}  // namespace pliant::testing
