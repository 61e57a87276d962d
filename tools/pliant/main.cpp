// `pliant <command> ...`: dispatches to the subcommands compiled into this build.

#include <cstdio>
#include <cstring>
#include <string>

#include "tools/pliant/commands.hpp"

namespace {

struct Command {
  const char* name;
  int (*run)(int, char**);
  const char* summary;
};

const Command kCommands[] = {
    {"check", pliant::cli::run_check, "validate a deployment without starting anything"},
#ifdef PLIANT_HAVE_LAUNCH
    {"launch", pliant::cli::run_launch, "start a deployment's components and supervise them"},
#endif
#ifdef PLIANT_HAVE_TOPIC
    {"topic", pliant::cli::run_topic, "inspect topics on the live DDS graph (list, info, echo, hz, bw)"},
#endif
#ifdef PLIANT_HAVE_PS
    {"ps", pliant::cli::run_ps, "list running component instances"},
#endif
#ifdef PLIANT_HAVE_CONTROL
    {"stop", pliant::cli::run_stop, "shut a running deployment down, or hold/release its actuators"},
    {"lifecycle", pliant::cli::run_lifecycle, "get or drive a component's lifecycle state"},
    {"param", pliant::cli::run_param, "list, get or set a running component's parameters"},
#endif
#ifdef PLIANT_HAVE_BAG
    {"record", pliant::cli::run_record, "record topics into an MCAP file"},
    {"play", pliant::cli::run_play, "replay an MCAP recording (optionally as the sim-clock master)"},
    {"bag", pliant::cli::run_bag, "inspect (info) and verify or repair (check) an MCAP file"},
#endif
#ifdef PLIANT_HAVE_PLOT
    {"plot", pliant::cli::run_plot, "figures (PNG/SVG) of recorded or live sample fields"},
#endif
};

void usage(std::FILE* out) {
  std::fprintf(out, "usage: pliant <command> [args...]\n\ncommands:\n");
  for (const auto& c : kCommands) std::fprintf(out, "  %-10s %s\n", c.name, c.summary);
  std::fprintf(out, "\n'pliant <command> --help' describes a command.\n");
  std::fprintf(out, "exit codes: 0 ok, 64 usage; each command documents the others (README, Exit codes)\n");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    usage(stderr);
    return pliant::cli::kExitUsage;
  }
  const std::string name = argv[1];
  if (name == "-h" || name == "--help" || name == "help") {
    usage(stdout);
    return 0;
  }
  for (const auto& c : kCommands) {
    if (name == c.name) return c.run(argc - 1, argv + 1);
  }
  std::fprintf(stderr, "pliant: unknown command '%s'\n\n", name.c_str());
  usage(stderr);
  return pliant::cli::kExitUsage;
}
