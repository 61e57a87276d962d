// `pliant launch <deployment.xml> [name:=value ...] [--duration S] [--host H] [--ready-timeout S]`

#include <cstdio>
#include <optional>
#include <string>

#include "tools/pliant/commands.hpp"
#include "tools/pliant/deployment.hpp"
#include "tools/pliant/launch/launcher.hpp"
#include "tools/pliant/text_util.hpp"

namespace pliant::cli {

namespace {

constexpr const char* kUsage =
    "usage: pliant launch <deployment.xml> [name:=value ...] [--duration S] [--host H]\n"
    "                     [--ready-timeout S]\n"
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
    "\n"
    "The last line is 'result: success|failure name=value ...' when a component publishes a\n"
    "task result, 'result: timeout after S s' when --duration expires, or an 'error: ...'.\n"
    "Exit status: 0 task succeeded, 1 invalid deployment or a component failed, 2 task failed,\n"
    "3 --duration expired, 130/143/129 stopped by SIGINT/SIGTERM/SIGHUP, 64 usage error.\n";

// 2 already means "task failed" for launch, so a usage error gets its own code.
constexpr int kExitUsage = 64;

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
    } else if (arg == "--host") {
      const auto text = value();
      if (!text) return kExitUsage;
      options.host = *text;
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
  return pliant::launch::Launcher(options).run();
}

}  // namespace pliant::cli
