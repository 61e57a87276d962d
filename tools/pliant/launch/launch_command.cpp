// `pliant launch <deployment.xml> [name:=value ...] [--duration S] [--host H] [--ready-timeout S]
//                [--allow-concurrent] [--run-id R] [--json-result] [--discovery-server[=IP:PORT]]`

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <cctype>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>

#include "pliant/runtime/dds.hpp"
#include "tools/pliant/commands.hpp"
#include "tools/pliant/deployment.hpp"
#include "tools/pliant/launch/launcher.hpp"
#include "tools/pliant/text_util.hpp"

extern char** environ;

namespace pliant::cli {

namespace {

constexpr const char* kUsage =
    "usage: pliant launch <deployment.xml> [name:=value ...] [--duration S] [--host H]\n"
    "                     [--ready-timeout S] [--allow-concurrent] [--run-id R] [--json-result]\n"
    "                     [--clock-mode lockstep|free|ticks] [--record FILE.mcap]\n"
    "                     [--discovery-server[=IP:PORT]]\n"
    "\n"
    "Checks the deployment (as 'pliant check' does), starts one process per component,\n"
    "configures and activates them (respecting after= gates; the sim clock master last),\n"
    "prefixes their output with the instance name, restarts them per their respawn policy\n"
    "and stops everything (SIGINT, then SIGTERM, then SIGKILL) when the task ends.\n"
    "\n"
    "  name:=value        set a deployment arg\n"
    "  --duration S       stop after S wall seconds without a task result (exit 3)\n"
    "  --host H           start only the components of host H (and those without a host);\n"
    "                     default: all components\n"
    "  --ready-timeout S  wall seconds until every component must be active (default 20)\n"
    "  --allow-concurrent start even if this deployment already runs on the domain; the\n"
    "                     runs are isolated by run id (each gets its own components' result)\n"
    "  --run-id R         use run id R (default: <host>-<pid>-<wall ns>); give every host's\n"
    "                     launcher of one multi-host run the same R\n"
    "  --clock-mode M     sim clock: lockstep, free or ticks instead of the deployment's\n"
    "                     clock_mode (default free; ticks: legacy, for benchmarks)\n"
    "  --record FILE      record the run into FILE.mcap (pliant record --all on the domain,\n"
    "                     from before the first component to after the task result; nothing\n"
    "                     is activated, nor sim time started, before every output matched\n"
    "                     the recorder, at most 2 s after all are configured)\n"
    "  --discovery-server[=IP:PORT]\n"
    "                     host a Fast DDS discovery server in this launcher (default\n"
    "                     127.0.0.1:11811) and make every component and container its client\n"
    "                     (ROS_DISCOVERY_SERVER=IP:PORT in their environment): start-up CPU\n"
    "                     per process no longer grows with the number of processes, but only\n"
    "                     the server's clients see the deployment: point tools at it with\n"
    "                     ROS_DISCOVERY_SERVER=IP:PORT pliant topic list (Cyclone DDS and\n"
    "                     simple-discovery tools see nothing); default: simple discovery\n"
    "  --json-result      after the last line, print the outcome as one JSON object:\n"
    "                     {\"outcome\", \"success\", \"exit_code\", \"figures\": {\"name\":\n"
    "                     {\"value\", \"unit\"}}, \"message\", \"source\", \"run_id\", \"line\"}\n"
    "\n"
    "The last line is 'result: success|failure name=value ...' when a component publishes a\n"
    "task result, 'result: timeout after S s' when --duration expires, 'stopped by pliant\n"
    "stop' after a shutdown Stop for this run, or an 'error: ...'.\n"
    "Exit status: 0 task succeeded, 1 invalid deployment or a component failed (or lost its\n"
    "result), 2 task failed, 3 --duration expired, 4 stopped by 'pliant stop', 5 refused:\n"
    "the deployment already runs on the domain, 130/143/129 stopped by SIGINT/SIGTERM/SIGHUP,\n"
    "64 usage error.\n";


std::optional<double> seconds_value(const std::string& flag, const std::string& text) {
  const auto v = pliant::deployment::parse_real(text);
  if (!v) std::fprintf(stderr, "pliant launch: %s '%s': not a number of seconds\n", flag.c_str(), text.c_str());
  return v;
}

}  // namespace

int run_launch(int argc, char** argv) {
  // First, before anything can start a thread: the launcher receives these through a signalfd.
  pliant::launch::block_launcher_signals();

  const auto split = pliant::deployment::parse_arg_overrides(argc - 1, argv + 1);
  for (const auto& e : split.errors) std::fprintf(stderr, "pliant launch: %s\n", e.c_str());
  if (!split.errors.empty()) return kExitUsage;

  pliant::launch::LaunchOptions options;
  options.args = split.args;
  std::string record_file;
  const auto& rest = split.rest;
  for (std::size_t i = 0; i < rest.size(); ++i) {
    std::string arg = rest[i];
    std::optional<std::string> inline_value;
    if (arg.rfind("--", 0) == 0 && arg.find('=') != std::string::npos) {
      inline_value = arg.substr(arg.find('=') + 1);
      arg = arg.substr(0, arg.find('='));
    }
    auto value = [&]() -> std::optional<std::string> {
      if (inline_value) return inline_value;
      if (i + 1 >= rest.size()) {
        std::fprintf(stderr, "pliant launch: %s needs a value\n", arg.c_str());
        return std::nullopt;
      }
      return rest[++i];
    };
    if (arg == "-h" || arg == "--help") {
      std::fputs(kUsage, stdout);
      return 0;
    } else if (arg == "--duration" || arg == "--ready-timeout") {
      const auto text = value();
      if (!text) return kExitUsage;
      const auto v = seconds_value(arg, *text);
      if (!v) return kExitUsage;
      (arg == "--duration" ? options.duration_s : options.ready_timeout_s) = *v;
    } else if (arg == "--clock-mode") {
      const auto text = value();
      if (!text) return kExitUsage;
      if (*text != "lockstep" && *text != "free" && *text != "ticks") {
        std::fprintf(stderr, "pliant launch: --clock-mode '%s': expected lockstep, free or ticks\n", text->c_str());
        return kExitUsage;
      }
      options.clock_mode = *text;
    } else if (arg == "--host" || arg == "--run-id") {
      const auto text = value();
      if (!text) return kExitUsage;
      if (text->empty()) {
        std::fprintf(stderr, "pliant launch: %s needs a non-empty value\n", arg.c_str());
        return kExitUsage;
      }
      (arg == "--host" ? options.host : options.run_id) = *text;
    } else if (arg == "--record") {  // issue 18: the run into an MCAP file (pliant record --all)
      const auto text = value();
      if (!text || text->empty()) return kExitUsage;
      record_file = *text;
    } else if (arg == "--discovery-server") {
      // The address is optional: taken from "=IP:PORT", or from the next word when it starts
      // with a digit (a deployment file would not).
      if (inline_value) options.discovery_server = *inline_value;
      else if (i + 1 < rest.size() && !rest[i + 1].empty() && std::isdigit(static_cast<unsigned char>(rest[i + 1][0])))
        options.discovery_server = rest[++i];
      else
        options.discovery_server = fmt::format("127.0.0.1:{}", pliant::runtime::kDefaultDiscoveryServerPort);
      if (options.discovery_server.empty()) {
        std::fprintf(stderr, "pliant launch: --discovery-server= needs IP:PORT\n");
        return kExitUsage;
      }
    } else if (arg == "--allow-concurrent" && !inline_value) {
      options.allow_concurrent = true;
    } else if (arg == "--json-result" && !inline_value) {
      options.json_result = true;
    } else if (!arg.empty() && arg[0] == '-') {
      std::fprintf(stderr, "pliant launch: unknown option '%s'\n\n%s", arg.c_str(), kUsage);
      return kExitUsage;
    } else if (options.file.empty()) {
      options.file = arg;
    } else {
      std::fprintf(stderr, "pliant launch: more than one deployment file ('%s', '%s')\n\n%s", options.file.c_str(),
                   arg.c_str(), kUsage);
      return kExitUsage;
    }
  }
  if (options.file.empty()) {
    std::fputs(kUsage, stderr);
    return kExitUsage;
  }
  std::string why;
  if (!options.IsValid(&why)) {
    std::fprintf(stderr, "pliant launch: %s\n", why.c_str());
    return kExitUsage;
  }
  if (!options.discovery_server.empty() && std::getenv(pliant::runtime::kDiscoveryServerEnv)) {
    // The launcher's server is nobody's client (Fast DDS would add the variable's servers to
    // a SERVER's list); its children get this server in the variable. No thread exists yet.
    std::fprintf(stderr, "pliant launch: --discovery-server: ignoring %s=%s in this environment\n",
                 pliant::runtime::kDiscoveryServerEnv, std::getenv(pliant::runtime::kDiscoveryServerEnv));
    ::unsetenv(pliant::runtime::kDiscoveryServerEnv);
  }
  if (record_file.empty()) return pliant::launch::Launcher(options).run();
  // --record: `pliant record --all` on the deployment's domain, started before the launcher
  // so it discovers every writer as it appears, stopped (SIGINT: a complete file) after the
  // run ended, task result included.
  const auto dep = pliant::deployment::load_deployment(options.file, options.args);
  if (!dep.ok()) return pliant::launch::Launcher(options).run();  // the launcher reports the errors
  std::vector<std::string> rec{"/proc/self/exe", "record", "--all", "--quiet", "-o", record_file, "--domain",
                               std::to_string(dep.deployment.domain)};
  if (!dep.deployment.qos_file.empty()) rec.insert(rec.end(), {"--qos-file", dep.deployment.qos_file});
  std::vector<char*> rec_argv;
  for (auto& a : rec) rec_argv.push_back(a.data());
  rec_argv.push_back(nullptr);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t none;
  sigemptyset(&none);
  posix_spawnattr_setsigmask(&attr, &none);  // this process blocks the stop signals
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK);
  // Under the launcher's discovery server the recorder is one of its (super) clients.
  std::vector<std::string> rec_env;
  for (char** e = environ; e && *e; ++e) rec_env.emplace_back(*e);
  if (!options.discovery_server.empty()) {
    const auto server =
        pliant::runtime::parse_discovery_server_listen_address(options.discovery_server, "--discovery-server");
    rec_env.push_back(std::string(pliant::runtime::kDiscoveryServerEnv) + "=" + server.str());
  }
  std::vector<char*> rec_envp;
  for (auto& e : rec_env) rec_envp.push_back(e.data());
  rec_envp.push_back(nullptr);
  pid_t recorder = -1;
  if (posix_spawn(&recorder, rec_argv[0], nullptr, &attr, rec_argv.data(), rec_envp.data()) != 0) {
    std::fprintf(stderr, "pliant launch: --record: cannot start the recorder\n");
    return kExitUsage;
  }
  posix_spawnattr_destroy(&attr);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // its participant joins the domain
  // Sim time starts, and a wall-clock deployment's components are activated (they write as
  // soon as they are active), once every output has matched the recorder too: the file then
  // holds each writer's first sample.
  options.extra_readers = 1;
  const int rc = pliant::launch::Launcher(options).run();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the last samples reach it
  ::kill(recorder, SIGINT);
  int status = 0;
  ::waitpid(recorder, &status, 0);
  std::fprintf(stderr, "pliant launch: recorded the run into %s (recorder exit %d)\n", record_file.c_str(),
               WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status));
  return rc;
}

}  // namespace pliant::cli
