// `pliant ps`: the component instances of a domain, from their pliant/status samples
// (latched and keyed by instance name, so a late reader gets every instance's last status).

#include "pliant/runtime/lifecycle.hpp"
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <set>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "pliant/idl/system_traits.hpp"
#include "pliant/runtime/dds.hpp"
#include "pliant/runtime/system_topics.hpp"
#include "tools/pliant/commands.hpp"
#include "tools/pliant/topic/sample_json.hpp"
#include "tools/pliant/topic/graph.hpp"
#include "tools/pliant/topic/options.hpp"
#include "tools/pliant/topic/signals.hpp"
#include "tools/pliant/topic/status_watch.hpp"

namespace pliant::topic {
namespace {

namespace dds = eprosima::fastdds::dds;
using json = nlohmann::ordered_json;
using pliant::system::ComponentStatus;
using pliant::system::LifecycleState;

constexpr const char* kUsage = R"(usage: pliant ps [--domain N] [--wait S] [--json] [--all]

Lists the component instances publishing on pliant/status: name, type, host, pid,
lifecycle state, heartbeat age (wall clock now - the sample's wall_ns), unmatched inputs,
faults (timer overruns; per port: incompatible QoS, samples lost/rejected, deadlines missed,
failed writes) and the last message. --json adds the run id and each port fault's last text.

options:
  --domain N     DDS domain (default: $PLIANT_DOMAIN, else 0)
  --wait S       how long to collect status samples, in seconds (default 1.5; heartbeats
                 come every 0.5 s); up to twice that while a discovered component is unheard
  --qos-file F   Fast DDS XML profiles (default: deployments/profiles/pliant_qos.xml)
  --json         one JSON array instead of the table
  --all          also list instances whose process is gone (their writer disappeared)

exit codes: 0 ok; 1 no component status received within --wait; 64 usage
)";


using Instance = StatusInstance;

std::int64_t wall_now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

std::string cell(const std::string& s) { return s.empty() ? "-" : s; }

// "overruns=3 in(chatter):qos=1,lost=2": what the component counted, "-" when nothing.
std::string faults_text(const ComponentStatus& s) {
  std::string out;
  if (s.timer_overruns() > 0) out = fmt::format("overruns={}", s.timer_overruns());
  for (const auto& f : s.port_faults()) {
    std::string kinds;
    auto add = [&](const char* what, std::uint32_t n) {
      if (n > 0) kinds += fmt::format("{}{}={}", kinds.empty() ? "" : ",", what, n);
    };
    add("qos", f.incompatible_qos());
    add("lost", f.samples_lost());
    add("rejected", f.samples_rejected());
    add("deadline", f.deadlines_missed());
    add("write", f.write_failures());
    out += fmt::format("{}{}({}):{}", out.empty() ? "" : " ", f.port(), f.topic(), kinds);
  }
  return cell(out);
}

json port_faults_json(const ComponentStatus& s) {
  json out = json::array();
  for (const auto& f : s.port_faults()) {
    out.push_back({{"port", f.port()},
                   {"topic", f.topic()},
                   {"incompatible_qos", f.incompatible_qos()},
                   {"samples_lost", f.samples_lost()},
                   {"samples_rejected", f.samples_rejected()},
                   {"deadlines_missed", f.deadlines_missed()},
                   {"write_failures", f.write_failures()},
                   {"last_fault", f.last_fault()}});
  }
  return out;
}

int run(const ParsedArgs& args) {
  if (!args.positionals().empty()) throw UsageError("'ps' takes no arguments");
  const CommonOptions common = common_options(args);
  const bool show_all = args.has("--all");

  // GraphMonitor rather than a bare DdsContext: it prepares the type factory before joining
  // the domain (see GraphMonitor), without which Fast DDS 2.9 can crash during discovery.
  GraphMonitor graph(common.domain, fmt::format("pliant ps ({})", ::getpid()), common.qos_file);
  StatusWatch watch(graph);
  watch.collect(std::chrono::nanoseconds(static_cast<std::int64_t>(common.wait_s * 1e9)));
  const auto& instances = watch.instances();

  std::vector<const Instance*> shown;
  for (const auto& [name, inst] : instances) {
    if (inst.alive || show_all) shown.push_back(&inst);
  }
  if (shown.empty()) {
    std::fprintf(stderr, "pliant ps: no component status on domain %d within %g s\n", common.domain, common.wait_s);
    if (args.has("--json")) std::puts("[]");
    return kExitNotFound;
  }
  const std::int64_t now = wall_now_ns();
  auto age_s = [&](const ComponentStatus& s) { return static_cast<double>(now - s.wall_ns()) * 1e-9; };

  if (args.has("--json")) {
    json out = json::array();
    for (const Instance* i : shown) {
      const ComponentStatus& s = i->status;
      out.push_back({{"name", s.name()},
                     {"type", s.type()},
                     {"deployment", s.deployment()},
                     {"host", s.host()},
                     {"pid", s.pid()},
                     {"state", pliant::runtime::to_string(s.state())},
                     {"alive", i->alive},
                     {"heartbeat", s.heartbeat()},
                     {"heartbeat_age_s", age_s(s)},
                     {"stamp_ns", s.stamp_ns()},
                     {"wall_ns", s.wall_ns()},
                     {"unmatched_inputs", s.unmatched_inputs()},
                     {"run_id", s.run_id()},
                     {"timer_overruns", s.timer_overruns()},
                     {"port_faults", port_faults_json(s)},
                     {"message", s.message()}});
    }
    std::printf("%s\n", to_json_line(out).c_str());
    return kExitOk;
  }

  struct Row {
    std::vector<std::string> cells;
  };
  std::vector<Row> rows{{{"NAME", "TYPE", "HOST", "PID", "STATE", "HEARTBEAT", "UNMATCHED", "FAULTS", "MESSAGE"}}};
  for (const Instance* i : shown) {
    const ComponentStatus& s = i->status;
    std::string unmatched;
    for (const auto& u : s.unmatched_inputs()) unmatched += (unmatched.empty() ? "" : ",") + u;
    rows.push_back({{s.name(), cell(s.type()), cell(s.host()), std::to_string(s.pid()),
                     std::string(pliant::runtime::to_string(s.state())) + (i->alive ? "" : " (gone)"),
                     fmt::format("{:.1f}s ago", age_s(s)), cell(unmatched), faults_text(s), cell(s.message())}});
  }
  std::vector<std::size_t> width(rows.front().cells.size(), 0);
  for (const auto& r : rows) {
    for (std::size_t c = 0; c < r.cells.size(); ++c) width[c] = std::max(width[c], r.cells[c].size());
  }
  for (const auto& r : rows) {
    std::string line;
    for (std::size_t c = 0; c < r.cells.size(); ++c) {
      // The last column (free text) is not padded.
      line += c + 1 < r.cells.size() ? fmt::format("{:<{}}  ", r.cells[c], width[c]) : r.cells[c];
    }
    std::printf("%s\n", line.c_str());
  }
  return kExitOk;
}

}  // namespace
}  // namespace pliant::topic

namespace pliant::cli {

int run_ps(int argc, char** argv) {
  using namespace pliant::topic;
  try {
    auto spec = common_option_specs();
    for (const char* flag : {"--json", "--all", "--help", "-h"}) spec.push_back({flag, false});
    const ParsedArgs args = ParsedArgs::parse(std::vector<std::string>(argv + 1, argv + argc), spec);
    if (args.has("--help") || args.has("-h")) {
      std::fputs(kUsage, stdout);
      return kExitOk;
    }
    install_stop_handlers();
    return run(args);
  } catch (const UsageError& e) {
    std::fprintf(stderr, "pliant ps: %s\n\n%s", e.what(), kUsage);
    return kExitUsage;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "pliant ps: %s\n", e.what());
    return kExitNotFound;
  }
}

}  // namespace pliant::cli
