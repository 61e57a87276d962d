// `pliant param list|get|set <component> [name] [value]`: request/reply with the component's
// runtime over pliant/parameter_request and pliant/parameter_reply, correlated by request id.

#include <fastdds/dds/core/condition/StatusCondition.hpp>
#include <fastdds/dds/core/condition/WaitSet.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <optional>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "pliant/idl/system_traits.hpp"
#include "pliant/runtime/system_topics.hpp"
#include "tools/pliant/commands.hpp"
#include "tools/pliant/control/control_util.hpp"
#include "tools/pliant/topic/signals.hpp"

namespace pliant::control {
namespace {

namespace dds = eprosima::fastdds::dds;
using pliant::system::ParameterDescription;
using pliant::system::ParameterOperation;
using pliant::system::ParameterReply;
using pliant::system::ParameterRequest;

constexpr const char* kUsage = R"(usage: pliant param list <component> [options]
       pliant param get <component> <name> [options]
       pliant param set <component> <name> <value> [options]

list  every parameter: name, kind, value, unit, range, dynamic (--json: one JSON array)
get   the parameter's current value, in deployment text form ("0.5", "1 2 3")
set   changes a parameter declared dynamic while the component runs, range-checked as at
      start; prints the new value, or the component's refusal (static parameter, out of
      range, not configured yet)
The request goes to the component's runtime on pliant/parameter_request and is resent with
the same request id every second until its reply arrives on pliant/parameter_reply.

options:
  --deployment D  the component's deployment (default: the one its status names)
  --timeout S     how long to wait for the reply (default 5)
  --json          list/get: JSON instead of text
  --domain N      DDS domain (default: $PLIANT_DOMAIN, else 0)
  --wait S        discovery time in seconds (default 1.5)
  --qos-file F    Fast DDS XML profiles (default: deployments/profiles/pliant_qos.xml)

exit codes: 0 ok; 1 no such component on the domain, or no reply within --timeout;
3 the component refused (no such parameter, static parameter, bad value); 64 usage
)";

std::string cell(const std::string& s) { return s.empty() ? "-" : s; }

void print_table(const std::vector<ParameterDescription>& params) {
  std::vector<std::vector<std::string>> rows{{"NAME", "KIND", "VALUE", "UNIT", "RANGE", "DYNAMIC"}};
  for (const auto& p : params) {
    rows.push_back({p.parameter(), p.kind(), fmt::format("'{}'", p.value()), cell(p.unit()), cell(p.range()),
                    p.dynamic() ? "yes" : "no"});
  }
  std::vector<std::size_t> width(rows.front().size(), 0);
  for (const auto& r : rows) {
    for (std::size_t c = 0; c < r.size(); ++c) width[c] = std::max(width[c], r[c].size());
  }
  for (const auto& r : rows) {
    std::string line;
    for (std::size_t c = 0; c < r.size(); ++c) line += c + 1 < r.size() ? fmt::format("{:<{}}  ", r[c], width[c]) : r[c];
    std::printf("%s\n", line.c_str());
  }
}

nlohmann::ordered_json to_json(const ParameterDescription& p) {
  return {{"name", p.parameter()}, {"kind", p.kind()},   {"value", p.value()},     {"default", p.default_value()},
          {"unit", p.unit()},      {"range", p.range()}, {"dynamic", p.dynamic()}, {"description", p.description()}};
}

int run(const ParsedArgs& args) {
  const auto& pos = args.positionals();
  if (pos.empty()) throw UsageError("missing operation: list, get or set");
  const std::string op = pos[0];
  ParameterRequest request;
  if (op == "list") {
    if (pos.size() != 2) throw UsageError("'list' takes a component name");
    request.operation(ParameterOperation::PARAMETER_LIST);
  } else if (op == "get") {
    if (pos.size() != 3) throw UsageError("'get' takes a component name and a parameter name");
    request.operation(ParameterOperation::PARAMETER_GET);
    request.parameter(pos[2]);
  } else if (op == "set") {
    if (pos.size() != 4) throw UsageError("'set' takes a component name, a parameter name and a value");
    if (args.has("--json")) throw UsageError("--json applies to list and get");
    request.operation(ParameterOperation::PARAMETER_SET);
    request.parameter(pos[2]);
    request.value(pos[3]);
  } else {
    throw UsageError(fmt::format("unknown operation '{}' (list, get, set)", op));
  }
  const std::string name = pos[1];
  const double timeout_s = args.get_double("--timeout", 5.0, 0.0, 1e6);
  const auto deployment_opt = args.get("--deployment");
  const bool as_json = args.has("--json");
  const char* cmd = "param";

  Session session(cmd, topic::common_options(args));
  runtime::DdsContext& d = session.dds();
  // Reader first: the reply must have somewhere to go by the time the request arrives.
  dds::DataReader* reader = d.create_reader(d.topic<ParameterReply>(runtime::topics::kParameterReply), "reliable",
                                            nullptr, dds::StatusMask::none());
  dds::DataWriter* writer = d.create_writer(d.topic<ParameterRequest>(runtime::topics::kParameterRequest), "reliable",
                                            nullptr, dds::StatusMask::none());
  struct Guard {
    runtime::DdsContext& d;
    dds::DataReader* r;
    dds::DataWriter* w;
    ~Guard() {
      d.delete_writer(w);
      d.delete_reader(r);
    }
  } guard{d, reader, writer};

  const auto found = session.find_component(name, deployment_opt);
  if (!found) return cli::kExitNotFound;
  const pliant::system::ComponentStatus status = *found;
  request.request_id(fmt::format("{}-{}", source_text(cmd), std::chrono::steady_clock::now().time_since_epoch().count()));
  request.deployment(deployment_opt.value_or(status.deployment()));
  request.target(name);
  wait_writer_matched(session.graph(), writer, seconds(session.common().wait_s));
  wait_reader_matched(session.graph(), reader, seconds(session.common().wait_s));

  const auto end = std::chrono::steady_clock::now() + seconds(timeout_s);
  auto next_send = std::chrono::steady_clock::now();
  int sent = 0;
  std::optional<ParameterReply> reply;
  while (!reply && !topic::stop_requested()) {
    const auto now = std::chrono::steady_clock::now();
    if (now >= end) break;
    if (now >= next_send) {
      if (!writer->write(&request)) {
        return fail(cmd, cli::kExitNotFound, fmt::format("DDS refused to write on {}", runtime::topics::kParameterRequest));
      }
      ++sent;
      next_send = now + std::chrono::seconds(1);
    }
    dds::ConditionSeq active;
    dds::WaitSet waitset;
    dds::StatusCondition& condition = reader->get_statuscondition();
    condition.set_enabled_statuses(dds::StatusMask::data_available());
    waitset.attach_condition(condition);
    waitset.wait(active, eprosima::fastrtps::Duration_t(0, 50'000'000));
    waitset.detach_condition(condition);
    ParameterReply r;
    dds::SampleInfo info;
    while (reader->take_next_sample(&r, &info) == ReturnCode_t::RETCODE_OK) {
      if (info.valid_data && r.request_id() == request.request_id()) reply = r;
    }
  }
  if (!reply) {
    return fail(cmd, cli::kExitNotFound,
                fmt::format("no reply from '{}' within {} s ({} request(s) sent on {}; is its runtime recent enough "
                            "to serve parameters?)",
                            name, timeout_s, sent, runtime::topics::kParameterRequest));
  }
  if (!reply->ok()) return fail(cmd, cli::kExitIncomplete, reply->error());
  const auto& params = reply->parameters();
  if (op == "list") {
    if (as_json) {
      nlohmann::ordered_json out = nlohmann::ordered_json::array();
      for (const auto& p : params) out.push_back(to_json(p));
      std::printf("%s\n", out.dump().c_str());
    } else {
      print_table(params);
    }
    return cli::kExitOk;
  }
  if (params.size() != 1) {
    return fail(cmd, cli::kExitIncomplete, fmt::format("'{}' answered with {} parameters instead of 1", name, params.size()));
  }
  if (as_json) {
    std::printf("%s\n", to_json(params.front()).dump().c_str());
  } else {
    std::printf("%s\n", params.front().value().c_str());
  }
  return cli::kExitOk;
}

}  // namespace
}  // namespace pliant::control

namespace pliant::cli {

int run_param(int argc, char** argv) {
  return control::run_command("param", control::kUsage, argc, argv,
                              {{"--deployment", true}, {"--timeout", true}, {"--json", false}}, control::run);
}

}  // namespace pliant::cli
