// `pliant topic list | info | echo | hz | bw | pub` over the live DDS graph.
//
// Output contract (scripts rely on it): data on stdout, diagnostics on stderr; exit codes in
// tools/pliant/commands.hpp: 0 ok, 1 topic not found / nothing discovered, received or
// matched in time, 64 usage, 65 (pub) a JSON sample that does not fit the type.

#include <fastdds/dds/core/condition/StatusCondition.hpp>
#include <fastdds/dds/core/condition/WaitSet.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <thread>
#include <tuple>

#include <fmt/format.h>

#include "pliant/idl/registry.hpp"
#include "tools/pliant/commands.hpp"
#include "tools/pliant/topic/sample_json.hpp"
#include "tools/pliant/topic/graph.hpp"
#include "tools/pliant/topic/options.hpp"
#include "tools/pliant/topic/rate_meter.hpp"
#include "tools/pliant/topic/raw_type.hpp"
#include "tools/pliant/topic/signals.hpp"

namespace pliant::topic {
namespace {

namespace dds = eprosima::fastdds::dds;
namespace types = eprosima::fastrtps::types;
using json = nlohmann::ordered_json;
using Clock = std::chrono::steady_clock;

constexpr const char* kUsage = R"(usage: pliant topic <subcommand> [args] [options]

subcommands:
  list                  topics with their type names and writer/reader counts
  info <topic>          every writer and reader with its QoS; WARN lines for incompatible pairs
  echo <topic>          samples as JSON, one object per line, decoded from the IDL type
      --count N           stop after N samples
      --once              same as --count 1
      --timeout S         give up after S seconds (exit 1 if --count samples did not arrive)
      --yaml              YAML documents ("---") instead of JSON lines
      --timestamp         each line {"source_timestamp_ns": t, "sample": {...}}
  hz <topic>            publication rate (writer stamps) and period min/max/std, one report per second
      --window N          samples in the sliding window (default 10000)
      --duration S        stop after S seconds (default: at Ctrl-C)
  bw <topic>            bandwidth of the serialized payloads (CDR, 4-byte header included)
      --window N          samples in the sliding window (default 100)
      --duration S        stop after S seconds (default: at Ctrl-C)
  pub <topic> '<json>'  publish a sample written as `echo` prints it; members left out are
                        zero (0, false, "", [], first enumerator)
      --type T            IDL type (default: the type of the topic's endpoints on the graph)
      --count N           samples to publish (default 1; with --rate: until Ctrl-C)
      --rate HZ           publish every 1/HZ s (default 1 Hz when --count > 1)
      --qos P             writer QoS profile from the profiles file (default: a QoS that
                          every discovered reader of the topic accepts)
                        waits up to --wait for a reader to match; prints each sample sent

options:
  --domain N     DDS domain (default: $PLIANT_DOMAIN, else 0)
  --wait S       discovery time in seconds (default 1.5)
  --qos-file F   Fast DDS XML profiles (default: deployments/profiles/pliant_qos.xml)
  --json         list/info/hz/bw: JSON (one document per line) instead of text

Data goes to stdout, diagnostics to stderr.
exit codes: 0 ok; 1 topic not found, nothing discovered, received or matched in time;
64 usage; 65 pub: the JSON is malformed or does not fit the type (the message names the member)
)";

std::chrono::nanoseconds seconds(double s) {
  return std::chrono::nanoseconds(static_cast<std::int64_t>(s * 1e9));
}

void print_line(const std::string& line) {
  std::fwrite(line.data(), 1, line.size(), stdout);
  std::fputc('\n', stdout);
  // Samples must reach a pipe as they arrive, not when the buffer fills.
  std::fflush(stdout);
}

std::string participant_name(const std::string& sub) { return fmt::format("pliant topic {} ({})", sub, ::getpid()); }

std::string topic_names(const std::vector<Endpoint>& endpoints) {
  std::string out;
  for (const auto& t : summarize(endpoints)) out += (out.empty() ? "" : ", ") + t.name;
  return out.empty() ? "none" : out;
}

/// Sleeps up to `d`, returning early (false) on SIGINT/SIGTERM.
bool sleep_for(std::chrono::nanoseconds d) {
  const auto end = Clock::now() + d;
  while (!stop_requested()) {
    const auto now = Clock::now();
    if (now >= end) return true;
    std::this_thread::sleep_for(std::min<std::chrono::nanoseconds>(end - now, std::chrono::milliseconds(20)));
  }
  return false;
}

class Subcommand {
 public:
  Subcommand(std::string name, const ParsedArgs& args) : name_(std::move(name)), common_(common_options(args)) {}

  int error(int code, const std::string& message) const {
    std::fprintf(stderr, "pliant topic %s: %s\n", name_.c_str(), message.c_str());
    return code;
  }
  void warn(const std::string& message) const {
    std::fprintf(stderr, "pliant topic %s: WARN: %s\n", name_.c_str(), message.c_str());
  }
  GraphMonitor& graph() {
    if (!graph_) graph_ = std::make_unique<GraphMonitor>(common_.domain, participant_name(name_), common_.qos_file);
    return *graph_;
  }

  /// The writers of `topic`, after waiting up to --wait for the first one (plus a short
  /// grace for the rest of a discovery burst). Empty (with an error printed) if none.
  std::vector<Endpoint> find_writers(const std::string& topic) {
    auto has_writer = [&](const std::vector<Endpoint>& eps) {
      return std::any_of(eps.begin(), eps.end(),
                         [&](const Endpoint& e) { return e.topic == topic && e.kind == EndpointKind::kWriter; });
    };
    if (graph().wait_until(has_writer, seconds(common_.wait_s))) {
      sleep_for(std::chrono::milliseconds(200));
    }
    auto eps = graph().endpoints(topic);
    std::vector<Endpoint> writers;
    for (const auto& e : eps) {
      if (e.kind == EndpointKind::kWriter) writers.push_back(e);
    }
    if (writers.empty()) {
      if (!eps.empty()) {
        error(kExitNotFound, fmt::format("topic '{}' has {} reader(s) but no writer on domain {}", topic, eps.size(),
                                         common_.domain));
      } else {
        error(kExitNotFound, fmt::format("topic '{}' not found on domain {} within {} s (topics seen: {})", topic,
                                         common_.domain, common_.wait_s, topic_names(graph().endpoints())));
      }
    }
    return writers;
  }

  /// The writers sharing the first writer's type; warns on stderr about the others (DDS
  /// matches a reader only with writers of its own type).
  std::vector<Endpoint> same_type(const std::vector<Endpoint>& writers) const {
    std::vector<Endpoint> out;
    for (const auto& w : writers) {
      if (w.type == writers.front().type) {
        out.push_back(w);
      } else {
        warn(fmt::format("writer {} has type {}, not {}; it is ignored", w.guid, w.type, writers.front().type));
      }
    }
    return out;
  }

  const CommonOptions& common() const { return common_; }

 private:
  std::string name_;
  CommonOptions common_;
  std::unique_ptr<GraphMonitor> graph_;
};

std::string one_topic(const ParsedArgs& args, const std::string& sub) {
  if (args.positionals().size() != 2) throw UsageError(fmt::format("'{}' takes exactly one topic name", sub));
  return args.positionals()[1];
}

// ---------------------------------------------------------------------------------------- list
int run_list(const ParsedArgs& args) {
  if (args.positionals().size() != 1) throw UsageError("'list' takes no arguments");
  Subcommand cmd("list", args);
  // Discovery has no "done" event: collect for the whole --wait.
  cmd.graph();
  sleep_for(seconds(cmd.common().wait_s));
  const auto topics = summarize(cmd.graph().endpoints());
  if (topics.empty()) {
    return cmd.error(kExitNotFound, fmt::format("nothing discovered on domain {} within {} s", cmd.common().domain,
                                                cmd.common().wait_s));
  }
  if (args.has("--json")) {
    json out = json::array();
    for (const auto& t : topics) {
      out.push_back({{"name", t.name}, {"types", t.types}, {"writers", t.writers}, {"readers", t.readers}});
    }
    print_line(to_json_line(out));
    return kExitOk;
  }
  std::size_t wn = 5, wt = 4;
  std::vector<std::string> type_cells;
  for (const auto& t : topics) {
    std::string types;
    for (const auto& ty : t.types) types += (types.empty() ? "" : ",") + ty;
    type_cells.push_back(types);
    wn = std::max(wn, t.name.size());
    wt = std::max(wt, types.size());
  }
  print_line(fmt::format("{:<{}}  {:<{}}  {:>7}  {:>7}", "TOPIC", wn, "TYPE", wt, "WRITERS", "READERS"));
  for (std::size_t i = 0; i < topics.size(); ++i) {
    print_line(fmt::format("{:<{}}  {:<{}}  {:>7}  {:>7}", topics[i].name, wn, type_cells[i], wt, topics[i].writers,
                           topics[i].readers));
  }
  return kExitOk;
}

// ---------------------------------------------------------------------------------------- info
json endpoint_json(const Endpoint& e) {
  json j = {{"participant", e.participant},
            {"guid", e.guid},
            {"type", e.type},
            {"keyed", e.keyed},
            {"reliability", to_string(e.qos.reliability)},
            {"durability", to_string(e.qos.durability)},
            {"deadline", duration_text(e.qos.deadline_ns)},
            {"ownership", to_string(e.qos.ownership)}};
  if (e.kind == EndpointKind::kWriter) j["ownership_strength"] = e.qos.ownership_strength;
  j["liveliness"] = to_string(e.qos.liveliness);
  j["liveliness_lease"] = duration_text(e.qos.liveliness_lease_ns);
  j["partitions"] = e.qos.partitions;
  if (e.kind == EndpointKind::kWriter && e.type_max_serialized > 0) j["max_serialized_bytes"] = e.type_max_serialized;
  return j;
}

int run_info(const ParsedArgs& args) {
  const std::string topic = one_topic(args, "info");
  Subcommand cmd("info", args);
  cmd.graph();
  // Every endpoint matters here, not just the first: wait the whole --wait.
  sleep_for(seconds(cmd.common().wait_s));
  auto eps = cmd.graph().endpoints(topic);
  if (eps.empty()) {
    return cmd.error(kExitNotFound, fmt::format("topic '{}' not found on domain {} within {} s (topics seen: {})",
                                                topic, cmd.common().domain, cmd.common().wait_s,
                                                topic_names(cmd.graph().endpoints())));
  }
  std::sort(eps.begin(), eps.end(), [](const Endpoint& a, const Endpoint& b) {
    return std::tie(a.participant, a.guid) < std::tie(b.participant, b.guid);
  });
  std::vector<const Endpoint*> writers, readers;
  for (const auto& e : eps) (e.kind == EndpointKind::kWriter ? writers : readers).push_back(&e);

  struct Warning {
    const Endpoint* writer;
    const Endpoint* reader;
    std::string reason;
  };
  std::vector<Warning> warnings;
  for (const Endpoint* w : writers) {
    for (const Endpoint* r : readers) {
      for (auto& reason : incompatibilities(*w, *r)) warnings.push_back({w, r, std::move(reason)});
    }
  }
  const auto summary = summarize(eps).front();
  const char* history_note =
      "history kind/depth are not part of DDS discovery data (SEDP announces no History QoS); "
      "see the port's QoS profile in its deployment";

  if (args.has("--json")) {
    json out = {{"topic", topic}, {"types", summary.types}};
    out["writers"] = json::array();
    for (const Endpoint* w : writers) out["writers"].push_back(endpoint_json(*w));
    out["readers"] = json::array();
    for (const Endpoint* r : readers) out["readers"].push_back(endpoint_json(*r));
    out["warnings"] = json::array();
    for (const auto& w : warnings) {
      out["warnings"].push_back({{"writer", w.writer->guid}, {"reader", w.reader->guid}, {"reason", w.reason}});
    }
    out["note"] = history_note;
    print_line(to_json_line(out));
    return kExitOk;
  }

  std::string types;
  for (const auto& t : summary.types) types += (types.empty() ? "" : ", ") + t;
  print_line("topic: " + topic);
  print_line("type: " + types);
  auto print_endpoints = [](const char* title, const std::vector<const Endpoint*>& list) {
    print_line(fmt::format("{}: {}", title, list.size()));
    for (const Endpoint* e : list) {
      print_line(fmt::format("  - participant: {}", e->participant.empty() ? "(unknown)" : e->participant));
      print_line(fmt::format("    guid: {}", e->guid));
      print_line(fmt::format("    type: {}{}", e->type, e->keyed ? " (keyed)" : ""));
      print_line(fmt::format("    reliability: {}", to_string(e->qos.reliability)));
      print_line(fmt::format("    durability: {}", to_string(e->qos.durability)));
      print_line(fmt::format("    deadline: {}", duration_text(e->qos.deadline_ns)));
      if (e->kind == EndpointKind::kWriter) {
        print_line(fmt::format("    ownership: {} (strength {})", to_string(e->qos.ownership),
                               e->qos.ownership_strength));
      } else {
        print_line(fmt::format("    ownership: {}", to_string(e->qos.ownership)));
      }
      print_line(fmt::format("    liveliness: {} (lease {})", to_string(e->qos.liveliness),
                             duration_text(e->qos.liveliness_lease_ns)));
      std::string parts;
      for (const auto& p : e->qos.partitions) parts += (parts.empty() ? "" : ",") + p;
      print_line(fmt::format("    partitions: {}", parts.empty() ? "(default)" : parts));
      if (e->kind == EndpointKind::kWriter && e->type_max_serialized > 0) {
        print_line(fmt::format("    max_serialized_bytes: {}", e->type_max_serialized));
      }
    }
  };
  print_endpoints("writers", writers);
  print_endpoints("readers", readers);
  for (const auto& w : warnings) {
    print_line(fmt::format("WARN: writer {} [{}] -> reader {} [{}]: {}", w.writer->participant, w.writer->guid,
                           w.reader->participant, w.reader->guid, w.reason));
  }
  print_line(std::string("note: ") + history_note);
  return kExitOk;
}

// ---------------------------------------------------------------------------------------- echo
int run_echo(const ParsedArgs& args) {
  const std::string topic = one_topic(args, "echo");
  Subcommand cmd("echo", args);
  if (args.has("--once") && args.has("--count")) throw UsageError("--once and --count exclude each other");
  const long long count = args.has("--once") ? 1 : args.get_int("--count", 0, 1, 1'000'000'000);
  const double timeout_s = args.get_double("--timeout", 0, 0.001, 1e6);
  const bool yaml = args.has("--yaml");
  const bool stamp = args.has("--timestamp");

  const auto found = cmd.find_writers(topic);
  if (found.empty()) return kExitNotFound;
  const auto writers = cmd.same_type(found);
  const std::string type_name = writers.front().type;
  std::string why;
  types::DynamicType_ptr type = dynamic_type_for(type_name, &why);
  if (!type) {
    return cmd.error(kExitNotFound, fmt::format("cannot decode topic '{}': unknown type {} ({})", topic, type_name, why));
  }
  std::unique_ptr<SampleCodec> decoder;
  try {
    decoder = std::make_unique<SampleCodec>(type);
  } catch (const DecodeError& e) {
    return cmd.error(kExitNotFound, fmt::format("cannot decode topic '{}' ({}): {}", topic, type_name, e.what()));
  }

  // The payload is received raw and decoded here: matching by type name only, and no Fast
  // DDS DynamicData (see sample_json.hpp).
  const bool keyed = writers.front().keyed;
  ToolReader reader(
      cmd.graph().dds(), topic, writers,
      [&] {
        return dds::TypeSupport(new RawPayloadType(type_name, keyed, 4096, /*keep_bytes=*/true,
                                                   pliant::idl::TypeRegistry::instance().create(type_name)));
      },
      /*history_depth=*/100, nullptr, dds::StatusMask::none());
  dds::WaitSet waitset;
  dds::StatusCondition& condition = reader.reader()->get_statuscondition();
  condition.set_enabled_statuses(dds::StatusMask::data_available());
  waitset.attach_condition(condition);

  const auto deadline = Clock::now() + seconds(timeout_s);
  long long printed = 0, failed = 0;
  RawSample raw;
  dds::SampleInfo info;
  while (!stop_requested() && (count == 0 || printed < count)) {
    if (timeout_s > 0 && Clock::now() >= deadline) break;
    dds::ConditionSeq active;
    waitset.wait(active, eprosima::fastrtps::Duration_t(0, 100'000'000));
    while ((count == 0 || printed < count) &&
           reader.reader()->take_next_sample(&raw, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      try {
        json sample = decoder->decode(raw.bytes.data(), raw.bytes.size());
        if (stamp) sample = json{{"source_timestamp_ns", info.source_timestamp.to_ns()}, {"sample", std::move(sample)}};
        if (yaml) {
          std::string doc = "---\n" + to_yaml(sample);
          doc.pop_back();  // print_line adds the newline
          print_line(doc);
        } else {
          print_line(to_json_line(sample));
        }
        ++printed;
      } catch (const DecodeError& e) {
        ++failed;
        cmd.warn(fmt::format("dropped a sample that cannot be decoded as {}: {}", type_name, e.what()));
      }
    }
  }
  waitset.detach_condition(condition);
  if (failed > 0) std::fprintf(stderr, "pliant topic echo: %lld sample(s) could not be decoded\n", failed);
  if (count != 0 && printed < count) {
    return cmd.error(kExitNotFound, fmt::format("received {} of {} sample(s) on '{}'{}", printed, count, topic,
                                                timeout_s > 0 ? fmt::format(" within {} s", timeout_s) : ""));
  }
  return printed > 0 || count == 0 ? kExitOk : kExitNotFound;
}

// ---------------------------------------------------------------------------------------- hz / bw
class MeterListener : public dds::DataReaderListener {
 public:
  explicit MeterListener(RateMeter& meter) : meter_(meter) {}
  void on_data_available(dds::DataReader* reader) override {
    RawSample sample;
    dds::SampleInfo info;
    while (reader->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      // The writer's source stamp: the rate the topic is published at. Reception stamps see
      // delivery bursts instead (a reliable writer catching a new reader up, a loaded
      // receiver draining its queue: periods of 12 us between 50 Hz samples, measured), which
      // inflated the rate by 15 % on a loaded machine. Reception time only if the writer
      // sent no stamp.
      std::int64_t ns = info.source_timestamp.to_ns();
      if (ns <= 0) ns = info.reception_timestamp.to_ns();
      if (ns <= 0) {
        ns = std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
                 .count();
      }
      meter_.add(ns, sample.payload_bytes);
    }
  }

 private:
  RateMeter& meter_;
};

std::string transports_text(dds::DomainParticipant* participant) {
  const auto& t = participant->get_qos().transport();
  std::string out;
  for (const auto& d : t.user_transports) {
    std::string item;
    if (auto shm = std::dynamic_pointer_cast<eprosima::fastdds::rtps::SharedMemTransportDescriptor>(d)) {
      item = fmt::format("SHM (segment {:.1f} MiB)", shm->segment_size() / 1048576.0);
    } else if (std::dynamic_pointer_cast<eprosima::fastdds::rtps::UDPv4TransportDescriptor>(d)) {
      item = "UDPv4";
    } else {
      item = "other";
    }
    out += (out.empty() ? "" : ", ") + item;
  }
  if (t.use_builtin_transports) out += std::string(out.empty() ? "" : ", ") + "builtin (UDPv4 + SHM 512 KiB segment)";
  return out.empty() ? "none" : out;
}

std::string bytes_text(double b) {
  if (b >= 1e9) return fmt::format("{:.2f}GB", b / 1e9);
  if (b >= 1e6) return fmt::format("{:.2f}MB", b / 1e6);
  if (b >= 1e3) return fmt::format("{:.2f}KB", b / 1e3);
  return fmt::format("{:.0f}B", b);
}

int run_meter(const ParsedArgs& args, bool bandwidth) {
  const char* sub = bandwidth ? "bw" : "hz";
  const std::string topic = one_topic(args, sub);
  Subcommand cmd(sub, args);
  const auto window = static_cast<std::size_t>(args.get_int("--window", bandwidth ? 100 : 10000, 2, 10'000'000));
  const double duration_s = args.get_double("--duration", 0, 0.001, 1e7);
  const bool as_json = args.has("--json");

  const auto found = cmd.find_writers(topic);
  if (found.empty()) return kExitNotFound;
  const auto writers = cmd.same_type(found);
  const std::string type_name = writers.front().type;
  // Writers rarely announce their maximum size (0); the reader's buffers grow as needed.
  std::uint32_t size_hint = 4096;
  for (const auto& w : writers) size_hint = std::max(size_hint, w.type_max_serialized);

  RateMeter meter(window);
  MeterListener listener(meter);
  const bool keyed = writers.front().keyed;
  ToolReader reader(
      cmd.graph().dds(), topic, writers,
      [&] {
        return dds::TypeSupport(
            new RawPayloadType(type_name, keyed, std::min<std::uint32_t>(size_hint, 1u << 20), /*keep_bytes=*/false));
      },
      /*history_depth=*/bandwidth ? 4 : 16, &listener, dds::StatusMask::data_available());
  std::fprintf(stderr, "pliant topic %s: subscribed to '%s' (%s, %zu writer(s), reader %s/%s); transports: %s\n", sub,
               topic.c_str(), type_name.c_str(), writers.size(), to_string(reader.qos().reliability),
               to_string(reader.qos().durability), transports_text(cmd.graph().dds().participant()).c_str());

  const auto start = Clock::now();
  auto next_report = start + std::chrono::seconds(1);
  std::uint64_t last_total = 0;
  for (;;) {
    const auto end = duration_s > 0 ? start + seconds(duration_s) : Clock::time_point::max();
    const bool finished = !sleep_for(std::min(next_report, end) - Clock::now()) || Clock::now() >= end;
    if (Clock::now() >= next_report || finished) {
      next_report += std::chrono::seconds(1);
      const RateStats s = meter.stats();
      const bool fresh = s.total != last_total;
      last_total = s.total;
      if (as_json) {
        json j = {{"topic", topic}, {"samples", s.total}, {"window", s.window}, {"new_samples", fresh}};
        if (s.valid) {
          j["rate_hz"] = s.rate_hz;
          if (bandwidth) {
            j["bytes_per_s"] = s.bytes_per_s;
            j["size_mean_bytes"] = s.size_mean_bytes;
            j["size_min_bytes"] = s.size_min_bytes;
            j["size_max_bytes"] = s.size_max_bytes;
          } else {
            j["period_mean_s"] = s.period_mean_s;
            j["period_min_s"] = s.period_min_s;
            j["period_max_s"] = s.period_max_s;
            j["period_std_s"] = s.period_std_s;
          }
        }
        print_line(to_json_line(j));
      } else if (!fresh) {
        print_line(fmt::format("no new samples (total {})", s.total));
      } else if (!s.valid) {
        print_line(fmt::format("waiting for a second sample (total {})", s.total));
      } else if (bandwidth) {
        print_line(fmt::format("bandwidth={}/s mean_size={} min_size={} max_size={} rate_hz={:.3f} window={} samples={}",
                               bytes_text(s.bytes_per_s), bytes_text(s.size_mean_bytes),
                               bytes_text(static_cast<double>(s.size_min_bytes)),
                               bytes_text(static_cast<double>(s.size_max_bytes)), s.rate_hz, s.window, s.total));
      } else {
        print_line(fmt::format("rate_hz={:.3f} period_min_s={:.6f} period_max_s={:.6f} period_std_s={:.6f} window={} "
                               "samples={}",
                               s.rate_hz, s.period_min_s, s.period_max_s, s.period_std_s, s.window, s.total));
      }
    }
    if (finished) break;
  }
  if (meter.total() == 0) {
    return cmd.error(kExitNotFound, fmt::format("no sample received on '{}' ({} writer(s) matched)", topic,
                                                reader.matched_writers()));
  }
  return kExitOk;
}

// ---------------------------------------------------------------------------------------- pub
int run_pub(const ParsedArgs& args) {
  if (args.positionals().size() != 3) throw UsageError("'pub' takes a topic name and one JSON sample");
  const std::string topic = args.positionals()[1];
  const std::string text = args.positionals()[2];
  const bool has_rate = args.has("--rate");
  const double rate_hz = args.get_double("--rate", 1.0, 1e-3, 1e5);
  const long long count = args.get_int("--count", has_rate ? 0 : 1, 1, 1'000'000'000);
  Subcommand cmd("pub", args);

  json value;
  try {
    value = json::parse(text);
  } catch (const json::parse_error& e) {
    return cmd.error(kExitDataError, fmt::format("the sample is not valid JSON: {}", e.what()));
  }

  // The type: given, or the one every endpoint of the topic carries.
  std::vector<Endpoint> readers;
  auto on_topic = [&](const std::vector<Endpoint>& eps) {
    return std::any_of(eps.begin(), eps.end(), [&](const Endpoint& e) { return e.topic == topic; });
  };
  if (cmd.graph().wait_until(on_topic, seconds(cmd.common().wait_s))) sleep_for(std::chrono::milliseconds(200));
  const auto endpoints = cmd.graph().endpoints(topic);
  std::string type_name = args.get("--type").value_or("");
  const auto found_types = summarize(endpoints);
  if (type_name.empty()) {
    if (found_types.empty()) {
      return cmd.error(kExitNotFound, fmt::format("topic '{}' not found on domain {} within {} s (topics seen: {}); "
                                                  "give its type with --type",
                                                  topic, cmd.common().domain, cmd.common().wait_s,
                                                  topic_names(cmd.graph().endpoints())));
    }
    if (found_types.front().types.size() != 1) {
      std::string list;
      for (const auto& t : found_types.front().types) list += (list.empty() ? "" : ", ") + t;
      return cmd.error(kExitNotFound,
                       fmt::format("topic '{}' carries several types ({}); choose one with --type", topic, list));
    }
    type_name = found_types.front().types.front();
  }
  for (const auto& e : endpoints) {
    if (e.type != type_name) {
      cmd.warn(fmt::format("{} {} has type {}, not {}; it will not match", to_string(e.kind), e.guid, e.type, type_name));
    } else if (e.kind == EndpointKind::kReader) {
      readers.push_back(e);
    }
  }

  std::string why;
  types::DynamicType_ptr type = dynamic_type_for(type_name, &why);
  if (!type) return cmd.error(kExitNotFound, fmt::format("cannot publish on '{}': {}", topic, why));
  std::vector<std::uint8_t> payload;
  try {
    const SampleCodec codec(type);
    payload = codec.encode(value);
    value = codec.decode(payload.data(), payload.size());  // what is sent, zeros filled in
  } catch (const EncodeError& e) {
    return cmd.error(kExitDataError, fmt::format("the sample does not fit {}: {}", type_name, e.what()));
  } catch (const DecodeError& e) {
    return cmd.error(kExitNotFound, fmt::format("cannot encode {}: {}", type_name, e.what()));
  }

  // The generated type support computes the instance key of a keyed type from the bytes.
  dds::TypeSupport key_type = pliant::idl::TypeRegistry::instance().create(type_name);
  const bool keyed = key_type->m_isGetKeyDefined;
  const std::string profile = args.get("--qos").value_or("");
  std::unique_ptr<ToolWriter> tool_writer;
  try {
    tool_writer = std::make_unique<ToolWriter>(
        cmd.graph().dds(), topic, type_name,
        [&] {
          return dds::TypeSupport(new RawPayloadType(type_name, keyed, static_cast<std::uint32_t>(payload.size()),
                                                     /*keep_bytes=*/true, key_type));
        },
        readers, profile);
  } catch (const runtime::DdsError& e) {
    if (!profile.empty()) throw UsageError(fmt::format("--qos {}: {}", profile, e.what()));
    throw;
  }
  ToolWriter& writer = *tool_writer;

  // A sample written before a volatile reader has matched never reaches it.
  const auto all_matched = [&] {
    return writer.matched_readers() >= static_cast<int>(std::max<std::size_t>(readers.size(), 1));
  };
  const auto wait_end = Clock::now() + seconds(cmd.common().wait_s);
  while (!all_matched() && Clock::now() < wait_end && sleep_for(std::chrono::milliseconds(20))) {
  }
  if (stop_requested()) return kExitOk;
  if (writer.matched_readers() == 0) {
    if (count != 0) {
      return cmd.error(kExitNotFound,
                       fmt::format("no reader of '{}' matched within {} s ({} discovered{}); nothing published", topic,
                                   cmd.common().wait_s, readers.size(),
                                   readers.empty() ? "" : fmt::format(": see 'pliant topic info {}'", topic)));
    }
    cmd.warn(fmt::format("no reader of '{}' matched yet; publishing anyway", topic));
  } else if (writer.matched_readers() < static_cast<int>(readers.size())) {
    cmd.warn(fmt::format("{} of the {} discovered reader(s) matched (see 'pliant topic info {}')",
                         writer.matched_readers(), readers.size(), topic));
  }

  RawSample sample;
  sample.bytes = payload;
  sample.payload_bytes = payload.size();
  const std::string shown = to_json_line(value);
  const auto period = seconds(1.0 / rate_hz);
  auto next = Clock::now();
  long long sent = 0;
  while (!stop_requested() && (count == 0 || sent < count)) {
    if (sent > 0) {
      next += period;
      if (!sleep_for(next - Clock::now())) break;
    }
    if (!writer.writer()->write(&sample)) {
      return cmd.error(kExitNotFound, fmt::format("DDS refused to write sample #{} on '{}'", sent + 1, topic));
    }
    ++sent;
    print_line(fmt::format("publishing #{}: {}", sent, shown));
  }
  // Reliable delivery takes acknowledgments; deleting the writer first could drop the tail.
  // A reader that left meanwhile (an `echo --count` that got its samples) never acknowledges:
  // only the readers still matched count.
  if (writer.writer()->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(2, 0)) != ReturnCode_t::RETCODE_OK &&
      writer.matched_readers() > 0) {
    cmd.warn(fmt::format("{} matched reader(s) did not acknowledge every sample within 2 s", writer.matched_readers()));
  }
  return kExitOk;
}

std::vector<OptionSpec> topic_option_specs() {
  auto spec = common_option_specs();
  for (const char* flag : {"--json", "--once", "--yaml", "--timestamp", "--help", "-h"}) spec.push_back({flag, false});
  for (const char* opt : {"--count", "--timeout", "--window", "--duration", "--type", "--rate", "--qos"}) {
    spec.push_back({opt, true});
  }
  return spec;
}

// Options that only some subcommands take are rejected by the others.
void check_applicable(const ParsedArgs& args, const std::string& sub) {
  const std::map<std::string, std::vector<std::string>> only_for = {
      {"--json", {"list", "info", "hz", "bw"}}, {"--once", {"echo"}},   {"--yaml", {"echo"}},
      {"--timestamp", {"echo"}},               {"--count", {"echo", "pub"}},  {"--timeout", {"echo"}},
      {"--window", {"hz", "bw"}},              {"--duration", {"hz", "bw"}},  {"--type", {"pub"}},
      {"--rate", {"pub"}},                     {"--qos", {"pub"}}};
  for (const auto& [opt, subs] : only_for) {
    if (args.has(opt) && std::find(subs.begin(), subs.end(), sub) == subs.end()) {
      throw UsageError(fmt::format("option '{}' does not apply to '{}'", opt, sub));
    }
  }
}

}  // namespace
}  // namespace pliant::topic

namespace pliant::cli {

int run_topic(int argc, char** argv) {
  using namespace pliant::topic;
  try {
    const ParsedArgs args = ParsedArgs::parse(std::vector<std::string>(argv + 1, argv + argc), topic_option_specs());
    if (args.has("--help") || args.has("-h")) {
      std::fputs(kUsage, stdout);
      return kExitOk;
    }
    if (args.positionals().empty()) throw UsageError("missing subcommand");
    const std::string sub = args.positionals().front();
    check_applicable(args, sub);
    install_stop_handlers();
    if (sub == "list") return run_list(args);
    if (sub == "info") return run_info(args);
    if (sub == "echo") return run_echo(args);
    if (sub == "hz") return run_meter(args, false);
    if (sub == "bw") return run_meter(args, true);
    if (sub == "pub") return run_pub(args);
    throw UsageError(fmt::format("unknown subcommand '{}'", sub));
  } catch (const UsageError& e) {
    std::fprintf(stderr, "pliant topic: %s\n\n%s", e.what(), kUsage);
    return kExitUsage;
  } catch (const std::exception& e) {
    // DDS refusals (bad domain, profile file) are environment problems, not usage ones.
    std::fprintf(stderr, "pliant topic: %s\n", e.what());
    return kExitNotFound;
  }
}

}  // namespace pliant::cli
