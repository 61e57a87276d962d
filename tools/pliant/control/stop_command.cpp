// `pliant stop`: shut a running deployment down over pliant/stop, or hold/release the
// actuators of its actuation components.
//
// A shutdown stop is Stop{shutdown=true, engaged=true}: the addressed components finalise
// and exit and their launcher ends the run. engaged=true because it is the safe reading for
// the moments in between: an actuation component that gets the sample commands zero/hold
// while it finalises instead of carrying on with its last command, and one that does not
// finalise (hung, or started after the stop) is left holding, not moving. The hold ends with
// its process.

#include <unistd.h>

#include <chrono>
#include <map>
#include <thread>

#include <fmt/format.h>

#include "pliant/idl/system_traits.hpp"
#include "pliant/runtime/lifecycle.hpp"
#include "pliant/runtime/system_topics.hpp"
#include "tools/pliant/commands.hpp"
#include "tools/pliant/control/control_util.hpp"

namespace pliant::control {
namespace {

namespace dds = eprosima::fastdds::dds;
using pliant::system::LifecycleState;

constexpr const char* kUsage = R"(usage: pliant stop [deployment] [options]
       pliant stop --hold | --release [deployment] [options]

Shuts down every component of the deployment (all deployments on the domain if none is
named): publishes a latched Stop{shutdown, engaged} on pliant/stop and waits until each
component that was running reports FINALIZED or its process is gone; its launcher then
ends the run. The stop also engages the actuator hold, so actuation components command
zero/hold while they finalise. Prints one line per component stopped.

--hold / --release engage / release the actuator hold of the deployment's actuation
components (they zero or hold their commands) without shutting anything down, and return
once every component's stop reader has acknowledged the sample. The hold stays engaged in
running components after this command exits, until a --release.

options:
  --run-id R     only the components of that run (see 'pliant ps --json', the launcher's log)
  --reason TEXT  logged by every component (default "requested by pliant stop")
  --timeout S    how long the components may take to finalise (default 10)
  --hold         engage the actuator hold only
  --release      release the actuator hold only
  --domain N     DDS domain (default: $PLIANT_DOMAIN, else 0)
  --wait S       discovery time in seconds (default 1.5)
  --qos-file F   Fast DDS XML profiles (default: deployments/profiles/pliant_qos.xml)

exit codes: 0 every addressed component stopped (or acknowledged the hold/release);
1 no running component of that deployment/run on the domain; 3 some component was still
running at --timeout (named on stderr); 64 usage
)";

std::int64_t wall_now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

bool addressed(const topic::StatusInstance& i, const std::string& deployment, const std::string& run_id) {
  return (deployment.empty() || i.status.deployment() == deployment) &&
         (run_id.empty() || i.status.run_id() == run_id);
}

bool running(const topic::StatusInstance& i) {
  return i.alive && i.status.state() != LifecycleState::FINALIZED;
}

int run(const ParsedArgs& args) {
  if (args.positionals().size() > 1) throw UsageError("at most one deployment name");
  const bool hold = args.has("--hold"), release = args.has("--release");
  if (hold && release) throw UsageError("--hold and --release exclude each other");
  const std::string deployment = args.positionals().empty() ? "" : args.positionals().front();
  const std::string run_id = args.get("--run-id").value_or("");
  const std::string reason = args.get("--reason").value_or("requested by pliant stop");
  const double timeout_s = args.get_double("--timeout", 10.0, 0.0, 1e6);
  const bool shutdown = !hold && !release;
  const char* cmd = "stop";

  Session session(cmd, topic::common_options(args));
  session.collect();
  std::map<std::string, topic::StatusInstance> targets;
  for (const auto& [name, inst] : session.status().instances()) {
    if (running(inst) && addressed(inst, deployment, run_id)) targets[name] = inst;
  }
  const std::string what = deployment.empty() ? std::string("any deployment") : fmt::format("deployment '{}'", deployment);
  if (targets.empty()) {
    std::map<std::string, int> seen;
    for (const auto& [name, inst] : session.status().instances()) {
      if (running(inst)) ++seen[fmt::format("'{}'{}", inst.status.deployment(),
                                          inst.status.run_id().empty() ? "" : " run " + inst.status.run_id())];
    }
    std::string running_list;
    for (const auto& [d, n] : seen) running_list += fmt::format("{}{} ({} component(s))", running_list.empty() ? "" : ", ", d, n);
    return fail(cmd, cli::kExitNotFound,
                fmt::format("no running component of {}{} on domain {} within {} s (running: {})", what,
                            run_id.empty() ? "" : fmt::format(" run '{}'", run_id), session.common().domain,
                            session.common().wait_s, running_list.empty() ? "nothing" : running_list));
  }

  pliant::system::Stop stop;
  stop.header().stamp_ns(wall_now_ns());
  stop.header().frame_id("");
  stop.engaged(!release);
  stop.shutdown(shutdown);
  stop.source(source_text(cmd));
  stop.reason(reason);
  stop.deployment(deployment);
  stop.run_id(run_id);
  runtime::DdsContext& d = session.dds();
  dds::DataWriter* writer = d.create_writer(d.topic<pliant::system::Stop>(runtime::topics::kStop), "latched", nullptr,
                                            dds::StatusMask::none());
  struct WriterGuard {
    runtime::DdsContext& d;
    dds::DataWriter* w;
    ~WriterGuard() { d.delete_writer(w); }
  } guard{d, writer};
  if (!writer->write(&stop)) {
    return fail(cmd, cli::kExitNotFound, fmt::format("DDS refused to write the stop on {}", runtime::topics::kStop));
  }
  std::fprintf(stderr, "pliant stop: %s %s (%zu component(s)) on domain %d\n",
               shutdown ? "stopping" : (hold ? "engaging the hold of" : "releasing the hold of"), what.c_str(),
               targets.size(), session.common().domain);

  if (!shutdown) {
    // No state change to watch: delivery is the acknowledgment of every matched stop reader
    // (latched, reliable), once the writer has met the readers the graph shows.
    wait_writer_matched(session.graph(), writer, seconds(session.common().wait_s));
    if (writer->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(timeout_s)) != ReturnCode_t::RETCODE_OK) {
      return fail(cmd, cli::kExitIncomplete,
                  fmt::format("not every component acknowledged the {} within {} s", hold ? "hold" : "release",
                              timeout_s));
    }
    for (const auto& [name, inst] : targets) {
      std::printf("%s %s (%s)\n", hold ? "held" : "released", name.c_str(), inst.status.deployment().c_str());
    }
    return cli::kExitOk;
  }

  std::map<std::string, bool> reported;
  auto report = [&](const std::map<std::string, topic::StatusInstance>& now) {
    bool all = true;
    for (const auto& [name, before] : targets) {
      auto it = now.find(name);
      // A newer process of the same name (a respawn) is not the one that was stopped.
      const bool replaced = it != now.end() && it->second.status.pid() != before.status.pid();
      const bool done = it == now.end() || replaced || !running(it->second);
      if (done && !reported[name]) {
        reported[name] = true;
        const bool finalized = it != now.end() && !replaced && it->second.status.state() == LifecycleState::FINALIZED;
        std::printf("stopped %s (%s, pid %d): %s\n", name.c_str(), before.status.deployment().c_str(),
                    before.status.pid(), finalized ? "finalized" : "process gone");
        std::fflush(stdout);
      }
      all = all && done;
    }
    return all;
  };
  // The launchers read the stop too (to end their runs as stopped): the sample must reach
  // every stop reader before this writer goes, not only the components, which may finalise
  // and exit before a launcher has even matched the writer.
  auto delivered = [&] {
    wait_writer_matched(session.graph(), writer, seconds(session.common().wait_s));
    if (writer->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(2, 0)) != ReturnCode_t::RETCODE_OK) {
      std::fprintf(stderr, "pliant stop: WARN: not every reader of %s acknowledged the stop within 2 s\n",
                   runtime::topics::kStop);
    }
  };
  if (session.status().wait_until(report, seconds(timeout_s))) {
    delivered();
    return cli::kExitOk;
  }
  std::string left;
  for (const auto& [name, inst] : session.status().instances()) {
    if (targets.count(name) && !reported[name]) {
      left += fmt::format("{}{} ({})", left.empty() ? "" : ", ", name, runtime::to_string(inst.status.state()));
    }
  }
  return fail(cmd, cli::kExitIncomplete, fmt::format("still running after {} s: {}", timeout_s, left));
}

}  // namespace
}  // namespace pliant::control

namespace pliant::cli {

int run_stop(int argc, char** argv) {
  return control::run_command("stop", control::kUsage, argc, argv,
                              {{"--run-id", true}, {"--reason", true}, {"--timeout", true}, {"--hold", false},
                               {"--release", false}},
                              control::run);
}

}  // namespace pliant::cli
