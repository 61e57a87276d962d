#include "tools/pliant/control/control_util.hpp"

#include <unistd.h>

#include <thread>

#include <fmt/format.h>

#include "tools/pliant/commands.hpp"
#include "tools/pliant/topic/signals.hpp"

namespace pliant::control {

namespace dds = eprosima::fastdds::dds;

std::chrono::nanoseconds seconds(double s) { return std::chrono::nanoseconds(static_cast<std::int64_t>(s * 1e9)); }

int fail(const char* command, int code, const std::string& message) {
  std::fprintf(stderr, "pliant %s: %s\n", command, message.c_str());
  return code;
}

int run_command(const char* command, const char* usage, int argc, char** argv, std::vector<topic::OptionSpec> spec,
                const std::function<int(const ParsedArgs&)>& body) {
  try {
    for (auto& s : topic::common_option_specs()) spec.push_back(s);
    spec.push_back({"--help", false});
    spec.push_back({"-h", false});
    const ParsedArgs args = ParsedArgs::parse(std::vector<std::string>(argv + 1, argv + argc), spec);
    if (args.has("--help") || args.has("-h")) {
      std::fputs(usage, stdout);
      return cli::kExitOk;
    }
    topic::install_stop_handlers();
    return body(args);
  } catch (const UsageError& e) {
    std::fprintf(stderr, "pliant %s: %s\n\n%s", command, e.what(), usage);
    return cli::kExitUsage;
  } catch (const std::exception& e) {
    return fail(command, cli::kExitNotFound, e.what());
  }
}

std::string source_text(const char* command) {
  char host[256] = {};
  if (::gethostname(host, sizeof host - 1) != 0) host[0] = '\0';
  return fmt::format("pliant {} (pid {} on {})", command, ::getpid(), host[0] ? host : "?");
}

Session::Session(const char* command, const CommonOptions& common)
    : command_(command),
      common_(common),
      graph_(common.domain, fmt::format("pliant {} ({})", command, ::getpid()), common.qos_file),
      status_(graph_) {}

std::string Session::live_names() const {
  std::string out;
  for (const auto& [name, inst] : status_.instances()) {
    if (inst.alive) out += (out.empty() ? "" : ", ") + name;
  }
  return out.empty() ? "none" : out;
}

std::optional<pliant::system::ComponentStatus> Session::find_component(const std::string& name,
                                                                        const std::optional<std::string>& deployment) {
  // Latched and keyed: the component's last status arrives on its own; no need to hear all.
  auto seen = [&](const std::map<std::string, topic::StatusInstance>&) {
    const auto* i = status_.find(name);
    return i && (!deployment || i->status.deployment() == *deployment);
  };
  if (!status_.wait_until(seen, seconds(common_.wait_s))) {
    collect();
    if (!seen(status_.instances())) {
      fail(command_, cli::kExitNotFound,
           fmt::format("no component '{}'{} on domain {} within {} s (components: {})", name,
                       deployment ? fmt::format(" in deployment '{}'", *deployment) : "", common_.domain,
                       common_.wait_s, live_names()));
      return std::nullopt;
    }
  }
  return status_.find(name)->status;
}

namespace {

int wait_matched(topic::GraphMonitor& graph, const std::string& topic_name, topic::EndpointKind peer_kind,
                 const std::function<int()>& matched, std::chrono::nanoseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    int peers = 0;
    for (const auto& e : graph.endpoints(topic_name)) peers += e.kind == peer_kind ? 1 : 0;
    const int m = matched();
    if ((m >= 1 && m >= peers) || topic::stop_requested() || std::chrono::steady_clock::now() >= end) return m;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

}  // namespace

int wait_writer_matched(topic::GraphMonitor& graph, dds::DataWriter* writer, std::chrono::nanoseconds timeout) {
  return wait_matched(graph, writer->get_topic()->get_name(), topic::EndpointKind::kReader, [writer] {
    dds::PublicationMatchedStatus s;
    return writer->get_publication_matched_status(s) == ReturnCode_t::RETCODE_OK ? s.current_count : 0;
  }, timeout);
}

int wait_reader_matched(topic::GraphMonitor& graph, dds::DataReader* reader, std::chrono::nanoseconds timeout) {
  return wait_matched(graph, reader->get_topicdescription()->get_name(), topic::EndpointKind::kWriter, [reader] {
    dds::SubscriptionMatchedStatus s;
    return reader->get_subscription_matched_status(s) == ReturnCode_t::RETCODE_OK ? s.current_count : 0;
  }, timeout);
}

}  // namespace pliant::control
