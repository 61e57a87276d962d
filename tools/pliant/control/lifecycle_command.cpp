// `pliant lifecycle <component> get|configure|activate|deactivate|shutdown`: reads a
// component's state from pliant/status, or drives it with a LifecycleCommand on
// pliant/lifecycle, the topic the launcher drives it with.

#include <chrono>
#include <cstdint>

#include <fmt/format.h>

#include "pliant/idl/system_traits.hpp"
#include "pliant/runtime/lifecycle.hpp"
#include "pliant/runtime/system_topics.hpp"
#include "tools/pliant/commands.hpp"
#include "tools/pliant/control/control_util.hpp"
#include "tools/pliant/topic/signals.hpp"

namespace pliant::control {
namespace {

namespace dds = eprosima::fastdds::dds;
using pliant::system::LifecycleState;
using pliant::system::LifecycleTransition;

constexpr const char* kUsage = R"(usage: pliant lifecycle <component> get|configure|activate|deactivate|shutdown [options]

get         prints the component's state (unconfigured, inactive, active, finalized, failed)
configure   unconfigured -> inactive
activate    inactive (or unconfigured: configured first) -> active
deactivate  active -> inactive: its activities stop and its outputs fall silent
shutdown    any -> finalized; the process exits
The command is sent on pliant/lifecycle (source "pliant lifecycle") and resent every
0.5 s until the state changes (the topic is volatile: a command sent before the component's
reader matched is lost); then it waits for the state the transition leads to and prints it.
A component already in that state is left alone.

options:
  --deployment D  the component's deployment (default: the one its status names)
  --timeout S     how long the transition may take (default 10)
  --domain N      DDS domain (default: $PLIANT_DOMAIN, else 0)
  --wait S        discovery time in seconds (default 1.5)
  --qos-file F    Fast DDS XML profiles (default: deployments/profiles/pliant_qos.xml)

exit codes: 0 done (get: state printed); 1 no such component on the domain; 3 the
transition is not possible from the current state, the component failed, or it did not
reach the state within --timeout (the state reached is named); 64 usage
)";

struct Verb {
  const char* name;
  LifecycleTransition transition;
  LifecycleState target;
};
const Verb kVerbs[] = {
    {"configure", LifecycleTransition::CONFIGURE, LifecycleState::INACTIVE},
    {"activate", LifecycleTransition::ACTIVATE, LifecycleState::ACTIVE},
    {"deactivate", LifecycleTransition::DEACTIVATE, LifecycleState::INACTIVE},
    {"shutdown", LifecycleTransition::SHUTDOWN, LifecycleState::FINALIZED},
};

// The states each transition starts from (the runner ignores it from any other).
bool allowed_from(const Verb& v, LifecycleState s) {
  switch (v.transition) {
    case LifecycleTransition::CONFIGURE: return s == LifecycleState::UNCONFIGURED;
    case LifecycleTransition::ACTIVATE: return s == LifecycleState::UNCONFIGURED || s == LifecycleState::INACTIVE;
    case LifecycleTransition::DEACTIVATE: return s == LifecycleState::ACTIVE;
    case LifecycleTransition::SHUTDOWN: return s != LifecycleState::FAILED;
  }
  return false;
}

int run(const ParsedArgs& args) {
  const auto& pos = args.positionals();
  if (pos.size() != 2) throw UsageError("expected <component> and one of get, configure, activate, deactivate, shutdown");
  const std::string name = pos[0];
  const std::string verb_name = pos[1];
  const Verb* verb = nullptr;
  for (const auto& v : kVerbs) {
    if (verb_name == v.name) verb = &v;
  }
  if (!verb && verb_name != "get") {
    throw UsageError(fmt::format("unknown transition '{}' (get, configure, activate, deactivate, shutdown)", verb_name));
  }
  const double timeout_s = args.get_double("--timeout", 10.0, 0.0, 1e6);
  const auto deployment_opt = args.get("--deployment");
  const char* cmd = "lifecycle";

  Session session(cmd, topic::common_options(args));
  const auto found = session.find_component(name, deployment_opt);
  if (!found) return cli::kExitNotFound;
  const pliant::system::ComponentStatus before = *found;
  const LifecycleState from = before.state();
  if (!verb) {
    std::printf("%s\n", runtime::to_string(from));
    return cli::kExitOk;
  }
  if (from == verb->target) {
    std::printf("%s: already %s\n", name.c_str(), runtime::to_string(from));
    return cli::kExitOk;
  }
  if (!allowed_from(*verb, from)) {
    return fail(cmd, cli::kExitIncomplete,
                fmt::format("cannot {} '{}': it is {}{}", verb->name, name, runtime::to_string(from),
                            before.message().empty() ? "" : fmt::format(" ({})", before.message())));
  }

  runtime::DdsContext& d = session.dds();
  dds::DataWriter* writer = d.create_writer(d.topic<pliant::system::LifecycleCommand>(runtime::topics::kLifecycle),
                                            "reliable", nullptr, dds::StatusMask::none());
  struct WriterGuard {
    runtime::DdsContext& d;
    dds::DataWriter* w;
    ~WriterGuard() { d.delete_writer(w); }
  } guard{d, writer};
  pliant::system::LifecycleCommand command;
  command.deployment(deployment_opt.value_or(before.deployment()));
  command.target(name);
  command.transition(verb->transition);
  command.run_id(before.run_id());
  command.source("pliant lifecycle");
  // The launcher numbers its commands from 0; a distinct range keeps logs readable.
  command.seq(static_cast<std::uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count()));
  wait_writer_matched(session.graph(), writer, seconds(session.common().wait_s));

  const auto end = std::chrono::steady_clock::now() + seconds(timeout_s);
  const auto pid = before.pid();
  bool changed = false;
  for (;;) {
    if (!changed && !writer->write(&command)) {
      return fail(cmd, cli::kExitNotFound, fmt::format("DDS refused to write on {}", runtime::topics::kLifecycle));
    }
    const auto slice = std::min(end, std::chrono::steady_clock::now() + std::chrono::milliseconds(500));
    auto reached = [&](const std::map<std::string, topic::StatusInstance>& all) {
      auto it = all.find(name);
      if (it == all.end() || it->second.status.pid() != pid) return verb->target == LifecycleState::FINALIZED;
      const auto& i = it->second;
      if (!i.alive) return true;  // gone: judged below
      changed = changed || i.status.state() != from;
      return i.status.state() == verb->target || i.status.state() == LifecycleState::FAILED;
    };
    if (session.status().wait_until(reached, slice - std::chrono::steady_clock::now())) break;
    if (topic::stop_requested()) return cli::kExitIncomplete;
    if (std::chrono::steady_clock::now() >= end) {
      const auto* now = session.status().find(name);
      return fail(cmd, cli::kExitIncomplete,
                  fmt::format("'{}' did not become {} within {} s: it is {}", name, runtime::to_string(verb->target),
                              timeout_s, now ? runtime::to_string(now->status.state()) : "gone"));
    }
  }
  const auto it = session.status().instances().find(name);
  const bool same_process = it != session.status().instances().end() && it->second.status.pid() == pid;
  if (!same_process || !it->second.alive) {
    if (verb->target == LifecycleState::FINALIZED) {
      std::printf("%s: %s\n", name.c_str(), same_process && it->second.status.state() == LifecycleState::FINALIZED
                                                ? "finalized"
                                                : "finalized (process gone)");
      return cli::kExitOk;
    }
    return fail(cmd, cli::kExitIncomplete, fmt::format("'{}' exited instead of becoming {}", name,
                                                       runtime::to_string(verb->target)));
  }
  const auto& status = it->second.status;
  if (status.state() == LifecycleState::FAILED) {
    return fail(cmd, cli::kExitIncomplete, fmt::format("'{}' failed during {}: {}", name, verb->name, status.message()));
  }
  std::printf("%s: %s\n", name.c_str(), runtime::to_string(status.state()));
  return cli::kExitOk;
}

}  // namespace
}  // namespace pliant::control

namespace pliant::cli {

int run_lifecycle(int argc, char** argv) {
  return control::run_command("lifecycle", control::kUsage, argc, argv, {{"--deployment", true}, {"--timeout", true}},
                              control::run);
}

}  // namespace pliant::cli
