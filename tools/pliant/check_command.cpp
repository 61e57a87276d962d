// `pliant check <deployment.xml> [name:=value ...]`: parse, resolve and validate a deployment
// against the component executables' --describe output and the QoS profiles.
// Exit codes: 0 valid, 1 invalid (all errors printed), 64 usage error (as every subcommand).

#include "pliant/runtime/dds.hpp"
#include <cstdio>
#include <cstdlib>
#include <string>

#include "tools/pliant/check.hpp"
#include "tools/pliant/commands.hpp"
#include "tools/pliant/text_util.hpp"

namespace pliant::cli {

namespace {

using namespace pliant::deployment;

constexpr const char* kUsage =
    "usage: pliant check <deployment.xml> [name:=value ...] [-v|--verbose] [--json]\n"
    "       pliant check --args <deployment.xml> [--json]\n"
    "\n"
    "Validates a deployment without starting anything: the XML against the format\n"
    "(deployments/README.md), args and substitutions, every component's parameters and\n"
    "ports against its '--describe' output, QoS profile names against the profiles file,\n"
    "and the topic graph (one IDL type per topic, a writer for every input, and every\n"
    "writer/reader pair's QoS profiles compatible).\n"
    "\n"
    "  name:=value    set a deployment arg (quote values with spaces: name:=\"1 2 3\")\n"
    "  -v, --verbose  also print the resolved instances and topics\n"
    "  --json         print the verdict, the errors (file, line, element, message) and\n"
    "                 the resolved components as one JSON object on stdout\n"
    "  --args         list the args the command line can set, with defaults and docs\n"
    "                 (with --json: as JSON); nothing is checked\n"
    "\n"
    "Component executables are looked up in the directory of this pliant binary, then in\n"
    "the ':'-separated $PLIANT_COMPONENT_PATH.\n"
    "Exit status: 0 valid, 1 invalid (or, with --args, unreadable), 64 usage error.\n";


void print_resolved(const Deployment& d, const CheckReport& report) {
  std::printf("instances:\n");
  for (const auto& c : d.components) {
    std::printf("  %-28s %-24s host=%s%s%s\n", c.name.c_str(), c.type.c_str(),
                c.host.empty() ? "(local)" : c.host.c_str(),
                c.after.empty() ? "" : ("  after: " + join(c.after, " ")).c_str(),
                c.repeat.empty() ? "" : ("  repeat: " + repeat_text(c.repeat)).c_str());
  }
  std::printf("topics:\n");
  for (const auto& t : report.topics) {
    std::printf("  %s [%s]\n", t.name.c_str(), t.endpoints.empty() ? "" : t.endpoints.front().type.c_str());
    for (const auto& e : t.endpoints) {
      std::printf("    %s %s.%s%s%s\n", e.writer ? "writer" : "reader", e.instance.c_str(), e.port.c_str(),
                  e.qos.empty() ? "" : (" qos=" + e.qos).c_str(), e.external ? " (external)" : "");
    }
  }
}

}  // namespace

int run_check(int argc, char** argv) {
  const ArgOverrides parsed_args = parse_arg_overrides(argc - 1, argv + 1);
  std::string file;
  bool verbose = false, json = false, list_args = false;
  for (const auto& a : parsed_args.rest) {
    if (a == "-h" || a == "--help") {
      std::fputs(kUsage, stdout);
      return 0;
    }
    if (a == "-v" || a == "--verbose") {
      verbose = true;
    } else if (a == "--json") {
      json = true;
    } else if (a == "--args") {
      list_args = true;
    } else if (!a.empty() && a[0] == '-') {
      std::fprintf(stderr, "pliant check: unknown option '%s'\n\n%s", a.c_str(), kUsage);
      return kExitUsage;
    } else if (file.empty()) {
      file = a;
    } else {
      std::fprintf(stderr, "pliant check: more than one deployment file ('%s', '%s')\n\n%s", file.c_str(), a.c_str(),
                   kUsage);
      return kExitUsage;
    }
  }
  for (const auto& e : parsed_args.errors) std::fprintf(stderr, "pliant check: %s\n", e.c_str());
  if (!parsed_args.errors.empty()) return kExitUsage;
  if (file.empty()) {
    std::fputs(kUsage, stderr);
    return kExitUsage;
  }

  const ParseResult parsed = load_deployment(file, parsed_args.args);
  if (list_args) {
    // Listing needs the file read, not valid: a required arg left unset is what the list is for.
    const bool readable = parsed.deployment.location.line > 0;
    if (!readable) {
      for (const auto& e : parsed.errors) std::fprintf(stderr, "%s\n", e.str().c_str());
      return 1;
    }
    const std::string out = json ? args_json(file, parsed.deployment) + "\n" : args_text(parsed.deployment);
    std::fputs(out.c_str(), stdout);
    return 0;
  }
  ExecutableDescribeProvider provider(ExecutableDescribeProvider::default_search_dirs());
  CheckOptions options;
  options.module_dirs = container_module_dirs(provider.search_dirs());
  options.default_qos_file = pliant::runtime::default_profiles_file();
  const CheckReport report = check_deployment(parsed, provider, options);
  if (json) {
    std::printf("%s\n", report_json(file, parsed, report).c_str());
    return report.ok() ? 0 : 1;
  }

  if (!report.ok()) {
    for (const auto& e : report.errors) std::fprintf(stderr, "%s\n", e.str().c_str());
    std::fprintf(stderr, "pliant check: %s: %zu error%s\n", file.c_str(), report.errors.size(),
                 report.errors.size() == 1 ? "" : "s");
    return 1;
  }
  const Deployment& d = parsed.deployment;
  std::printf("%s: OK: deployment '%s', domain %d, %s clock, %zu instances, %zu topics\n", file.c_str(),
              d.name.c_str(), d.domain, d.clock.kind == ClockKind::sim ? "sim" : "wall", d.components.size(),
              report.topics.size());
  if (verbose) print_resolved(d, report);
  return 0;
}

}  // namespace pliant::cli
