// `pliant plot`: figures of recorded or live fields (tools/pliant/plot/plot_fields.hpp for the
// field syntax, tools/plotlib for the drawing).
//
//   pliant plot FILE.mcap TOPIC.FIELD... [--x TOPIC.FIELD] -o OUT.png|.svg
//   pliant plot --live TOPIC.FIELD... [--x TOPIC.FIELD] -o OUT.png|.svg [--duration S]
//
// Samples are decoded like `pliant topic echo` does (SampleCodec over the TypeObject of the
// schema's / writer's type, linked in from idl/); units come from the IDL's member comments
// (the schema recorded in the file, or the compiled-in one live).

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <fastdds/dds/core/condition/WaitSet.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fmt/format.h>

#include "pliant/idl/registry.hpp"
#include "tools/pliant/bag/idl_schema.hpp"
#include "tools/pliant/bag/mcap_reader.hpp"
#include "tools/pliant/commands.hpp"
#include "tools/pliant/plot/plot_fields.hpp"
#include "tools/pliant/topic/graph.hpp"
#include "tools/pliant/topic/options.hpp"
#include "tools/pliant/topic/raw_type.hpp"
#include "tools/pliant/topic/sample_json.hpp"
#include "tools/pliant/topic/signals.hpp"

namespace pliant::cli {

namespace {

namespace dds = eprosima::fastdds::dds;
using pliant::plotcmd::Collected;
using pliant::plotcmd::FieldError;
using pliant::plotcmd::PlotRequest;
using pliant::topic::ParsedArgs;
using pliant::topic::UsageError;
using ReturnCode_t = eprosima::fastrtps::types::ReturnCode_t;

constexpr const char* kUsage = R"(usage: pliant plot FILE.mcap TOPIC.FIELD... [--x TOPIC.FIELD] -o OUT.png|.svg [options]
       pliant plot --live TOPIC.FIELD... [--x TOPIC.FIELD] -o OUT.png|.svg [options]

Time series (or, with --x, x-y plots) of sample fields, decoded from the IDL types.
TOPIC.FIELD: a topic name, '.', a member path as `pliant topic echo` prints it, e.g.
  needle/tip_estimate.pose.position.x   dlo/features.data[3]   pliant/clock.ns
The field must be a number (or boolean); units come from the IDL's member comments.

options:
  -o FILE          the figure, .png or .svg (required)
  --x TOPIC.FIELD  x axis: this field instead of time (a sample of another topic is paired
                   with the latest sample of the x topic at or before it)
  --time stamp|log time axis: the samples' header.stamp_ns (default, when they have one; the
                   deployment clock) or the log time (file: the recorder's receive time;
                   live: the writer's source timestamp)
  --title T        figure title (default: the file or the domain)
  --size WxH       figure size in px (default 1200x600)
  --start S / --end S  file: only samples in [S, E] s after the file's first message
live options:
  --live           subscribe on the DDS graph instead of reading a file
  --duration S     stop after S s (default: on Ctrl-C); the figure is rewritten every --refresh
  --refresh S      rewrite OUT every S s while collecting (default 1; atomic, viewers can watch it)
  --count N        stop after N samples of the first field's topic
  --domain N, --wait S, --qos-file F   as in `pliant topic`
exit codes: 0 written; 1 a topic not found or no sample of a field; 64 usage;
65 a field that is not a number, a file that is not a readable MCAP recording
)";

int fail(int code, const std::string& message) {
  std::fprintf(stderr, "pliant plot: %s\n", message.c_str());
  return code;
}

std::pair<int, int> parse_size(const std::string& s) {
  int w = 0, h = 0;
  char x = 0;
  if (std::sscanf(s.c_str(), "%d%c%d", &w, &x, &h) != 3 || x != 'x')
    throw UsageError(fmt::format("--size '{}': expected WIDTHxHEIGHT in px", s));
  return {w, h};
}

/// Decoders per type name, built once.
class Decoders {
 public:
  const pliant::topic::SampleCodec& get(const std::string& type) {
    auto it = codecs_.find(type);
    if (it != codecs_.end()) return *it->second;
    std::string why;
    auto dyn = pliant::topic::dynamic_type_for(type, &why);
    if (!dyn) throw FieldError(fmt::format("cannot decode type {}: {}", type, why));
    return *codecs_.emplace(type, std::make_unique<pliant::topic::SampleCodec>(dyn)).first->second;
  }

 private:
  std::map<std::string, std::unique_ptr<pliant::topic::SampleCodec>> codecs_;
};

/// The fields of one topic and where their samples go.
struct TopicSink {
  std::vector<Collected*> series;
  std::string type;
  long long samples = 0, dropped = 0;
  std::string first_drop;
};

struct Collection {
  std::vector<Collected> series;
  std::optional<Collected> x;
  std::map<std::string, TopicSink> topics;
  bool use_stamp = true;
  bool stamped = false, unstamped = false;  // which time each sample got

  void build(const std::vector<std::string>& fields, const std::optional<std::string>& x_field,
             const std::vector<std::string>& known_topics) {
    for (const auto& f : fields) series.push_back({pliant::plotcmd::resolve_field(f, known_topics), "", {}, {}});
    if (x_field) x = Collected{pliant::plotcmd::resolve_field(*x_field, known_topics), "", {}, {}};
    for (auto& s : series) topics[s.field.topic].series.push_back(&s);
    if (x) topics[x->field.topic].series.push_back(&*x);
  }

  /// One decoded sample of `topic` at `fallback_t` (log / source time, s).
  void add(TopicSink& sink, const nlohmann::ordered_json& sample, double fallback_t) {
    const auto stamp = pliant::plotcmd::header_stamp_s(sample);
    const double t = use_stamp && stamp ? *stamp : fallback_t;
    (use_stamp && stamp ? stamped : unstamped) = true;
    // Every field first: a sample that lacks one is dropped whole, so that series of one
    // topic stay paired.
    std::vector<double> values;
    for (auto* c : sink.series) values.push_back(pliant::plotcmd::field_value(sample, c->field.steps, c->field.text));
    for (std::size_t i = 0; i < values.size(); ++i) {
      sink.series[i]->t.push_back(t);
      sink.series[i]->y.push_back(values[i]);
    }
    ++sink.samples;
  }

  void drop(TopicSink& sink, const std::string& why) {
    if (sink.dropped++ == 0) sink.first_drop = why;
  }

  PlotRequest request(const std::string& title, std::pair<int, int> size) const {
    PlotRequest r;
    r.series = series;
    r.x = x;
    double t0 = INFINITY;
    for (const auto& s : r.series)
      if (!s.t.empty()) t0 = std::min(t0, s.t.front());
    if (r.x && !r.x->t.empty()) t0 = std::min(t0, r.x->t.front());
    if (std::isfinite(t0)) {
      for (auto& s : r.series)
        for (double& t : s.t) t -= t0;
      if (r.x)
        for (double& t : r.x->t) t -= t0;
    }
    r.time_label = stamped && !unstamped ? "header stamp" : !stamped ? "log time" : "time (stamp or log)";
    r.title = title;
    r.width = size.first;
    r.height = size.second;
    return r;
  }

  void report() const {
    for (const auto& [topic, sink] : topics) {
      std::fprintf(stderr, "pliant plot: %s: %lld sample(s)", topic.c_str(), sink.samples);
      if (sink.dropped) std::fprintf(stderr, ", %lld dropped (first: %s)", sink.dropped, sink.first_drop.c_str());
      std::fputc('\n', stderr);
    }
  }
};

int write_figure(const Collection& c, const std::string& out, const std::string& title, std::pair<int, int> size,
                 bool quiet) {
  for (const auto& [topic, sink] : c.topics)
    if (sink.samples == 0 && sink.dropped > 0)  // every sample refused: say why (a field that is no number, ...)
      return fail(kExitDataError, fmt::format("{}: none of {} sample(s) could be plotted: {}", topic, sink.dropped,
                                              sink.first_drop));
  try {
    pliant::plotcmd::make_figure(c.request(title, size)).save(out);
  } catch (const FieldError& e) {
    return fail(kExitNotFound, e.what());
  } catch (const pliant::plot::PlotError& e) {
    return fail(kExitDataError, e.what());
  }
  if (!quiet) std::printf("wrote %s\n", out.c_str());
  return kExitOk;
}

// ---------------------------------------------------------------------------------- file
int plot_file(const std::string& file, const ParsedArgs& args, const std::vector<std::string>& fields,
              const std::string& out, std::pair<int, int> size) {
  std::unique_ptr<pliant::bag::McapReader> reader;
  try {
    reader = std::make_unique<pliant::bag::McapReader>(file);
  } catch (const std::exception& e) {
    return fail(kExitDataError, e.what());
  }
  const auto& summary = reader->summary();
  std::vector<std::string> topics;
  for (const auto& [id, ch] : summary.channels) topics.push_back(ch.topic);
  Collection c;
  c.use_stamp = args.get("--time").value_or("stamp") == "stamp";
  try {
    c.build(fields, args.get("--x"), topics);
  } catch (const FieldError& e) {
    return fail(kExitNotFound, e.what());
  }
  // channel id -> sink, type; the units from the recorded schemas.
  std::map<std::uint16_t, TopicSink*> by_channel;
  for (const auto& [id, ch] : summary.channels) {
    auto it = c.topics.find(ch.topic);
    if (it == c.topics.end()) continue;
    const auto sc = summary.schemas.find(ch.schema_id);
    if (sc == summary.schemas.end())
      return fail(kExitDataError, fmt::format("{}: channel {} ('{}') has no schema to decode it by", file, id, ch.topic));
    if (sc->second.encoding != "omgidl" || ch.message_encoding != "cdr")
      return fail(kExitDataError, fmt::format("{}: channel '{}' is {} with a {} schema; pliant plot decodes cdr/omgidl",
                                              file, ch.topic, ch.message_encoding, sc->second.encoding));
    it->second.type = sc->second.name;
    by_channel[id] = &it->second;
    const std::string recorded(sc->second.data.begin(), sc->second.data.end());
    const auto& compiled = pliant::bag::generated_idl_schemas();
    const auto here = compiled.find(sc->second.name);
    if (here == compiled.end() || here->second != recorded)
      std::fprintf(stderr,
                   "pliant plot: WARN: %s was recorded with an IDL of %s that differs from this build's; it is "
                   "decoded with this build's type\n",
                   ch.topic.c_str(), sc->second.name.c_str());
    for (auto* s : it->second.series) s->unit = pliant::plotcmd::unit_from_schema(recorded, sc->second.name, s->field.steps);
  }
  Decoders decoders;
  for (const auto& [topic, sink] : c.topics) {
    if (sink.type.empty()) continue;  // no channel carries it: "no samples" below
    try {
      decoders.get(sink.type);
    } catch (const std::exception& e) {
      return fail(kExitDataError, fmt::format("{}: topic '{}': {}", file, topic, e.what()));
    }
  }
  pliant::bag::ReadOptions ro;
  const std::uint64_t first = summary.statistics ? summary.statistics->message_start_time : 0;
  if (args.has("--start")) ro.start_time = first + static_cast<std::uint64_t>(args.get_double("--start", 0, 0, 1e9) * 1e9);
  if (args.has("--end")) ro.end_time = first + static_cast<std::uint64_t>(args.get_double("--end", 0, 0, 1e9) * 1e9);
  ro.channel_filter = [&](const pliant::bag::Channel& ch) { return by_channel.count(ch.id) != 0; };
  try {
    reader->read_messages(
        [&](const pliant::bag::Channel& ch, const pliant::bag::MessageView& m) {
          TopicSink& sink = *by_channel.at(ch.id);
          try {
            const auto sample = decoders.get(sink.type).decode(m.data, m.size);
            c.add(sink, sample, static_cast<double>(m.log_time) * 1e-9);
          } catch (const std::runtime_error& e) {  // DecodeError, FieldError: counted, the first named
            c.drop(sink, fmt::format("message {} at log time {} ns: {}", m.sequence, m.log_time, e.what()));
          }
        },
        ro);
  } catch (const std::exception& e) {  // McapError: offset and record
    return fail(kExitDataError, e.what());
  }
  c.report();
  const auto slash = file.rfind('/');
  return write_figure(c, out, args.get("--title").value_or(file.substr(slash == std::string::npos ? 0 : slash + 1)),
                      size, false);
}

// ---------------------------------------------------------------------------------- live
int plot_live(const ParsedArgs& args, const std::vector<std::string>& fields, const std::string& out,
              std::pair<int, int> size) {
  pliant::topic::install_stop_handlers();
  const auto common = pliant::topic::common_options(args);
  const double duration = args.get_double("--duration", 0, 0.01, 1e7);
  const double refresh = args.get_double("--refresh", 1.0, 0.05, 3600);
  const long long count = args.get_int("--count", 0, 1, 1'000'000'000);
  pliant::topic::GraphMonitor graph(common.domain, fmt::format("pliant plot ({})", ::getpid()), common.qos_file);

  // Wait until every field names a topic with a writer.
  auto writer_topics = [&](const std::vector<pliant::topic::Endpoint>& eps) {
    std::vector<std::string> t;
    for (const auto& e : eps)
      if (e.kind == pliant::topic::EndpointKind::kWriter) t.push_back(e.topic);
    return t;
  };
  std::vector<std::string> wanted = fields;
  if (args.has("--x")) wanted.push_back(*args.get("--x"));
  auto all_found = [&](const std::vector<pliant::topic::Endpoint>& eps) {
    const auto t = writer_topics(eps);
    for (const auto& f : wanted) {
      try {
        pliant::plotcmd::resolve_field(f, t);
      } catch (const FieldError&) {
        return false;
      }
    }
    return true;
  };
  graph.wait_until(all_found, std::chrono::nanoseconds(static_cast<std::int64_t>(common.wait_s * 1e9)));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // the rest of a discovery burst
  Collection c;
  c.use_stamp = args.get("--time").value_or("stamp") == "stamp";
  try {
    c.build(fields, args.get("--x"), writer_topics(graph.endpoints()));
  } catch (const FieldError& e) {
    return fail(kExitNotFound, fmt::format("{} (domain {}, waited {} s)", e.what(), common.domain, common.wait_s));
  }
  const auto& compiled = pliant::bag::generated_idl_schemas();
  struct Live {
    TopicSink* sink;
    std::unique_ptr<pliant::topic::ToolReader> reader;
    const pliant::topic::SampleCodec* codec;
  };
  std::vector<Live> live;
  Decoders decoders;
  dds::WaitSet waitset;
  for (auto& [topic, sink] : c.topics) {
    std::vector<pliant::topic::Endpoint> writers;
    for (const auto& e : graph.endpoints(topic))
      if (e.kind == pliant::topic::EndpointKind::kWriter && (writers.empty() || e.type == writers.front().type))
        writers.push_back(e);
    sink.type = writers.front().type;
    const pliant::topic::SampleCodec* codec = nullptr;
    try {
      codec = &decoders.get(sink.type);
    } catch (const std::exception& e) {
      return fail(kExitNotFound, fmt::format("topic '{}': {}", topic, e.what()));
    }
    const auto schema = compiled.find(sink.type);
    for (auto* s : sink.series)
      s->unit = schema == compiled.end() ? "" : pliant::plotcmd::unit_from_schema(schema->second, sink.type, s->field.steps);
    const std::string type = sink.type;
    const bool keyed = writers.front().keyed;
    auto reader = std::make_unique<pliant::topic::ToolReader>(
        graph.dds(), topic, writers,
        [type, keyed] {
          return dds::TypeSupport(new pliant::topic::RawPayloadType(type, keyed, 4096, /*keep_bytes=*/true,
                                                                    pliant::idl::TypeRegistry::instance().create(type)));
        },
        /*history_depth=*/1000, nullptr, dds::StatusMask::none());
    auto& cond = reader->reader()->get_statuscondition();
    cond.set_enabled_statuses(dds::StatusMask::data_available());
    waitset.attach_condition(cond);
    live.push_back({&sink, std::move(reader), codec});
  }
  const std::string title = args.get("--title").value_or(fmt::format("live, domain {}", common.domain));
  const auto start = std::chrono::steady_clock::now();
  auto next_write = start + std::chrono::milliseconds(static_cast<std::int64_t>(refresh * 1e3));
  TopicSink* first_sink = &c.topics.at(c.series.front().field.topic);
  pliant::topic::RawSample raw;
  dds::SampleInfo info;
  while (!pliant::topic::stop_requested()) {
    const auto now = std::chrono::steady_clock::now();
    if (duration > 0 && now - start >= std::chrono::nanoseconds(static_cast<std::int64_t>(duration * 1e9))) break;
    if (count > 0 && first_sink->samples >= count) break;
    dds::ConditionSeq active;
    waitset.wait(active, eprosima::fastrtps::Duration_t(0, 100'000'000));
    for (auto& l : live) {
      while (l.reader->reader()->take_next_sample(&raw, &info) == ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data) continue;
        try {
          c.add(*l.sink, l.codec->decode(raw.bytes.data(), raw.bytes.size()),
                static_cast<double>(info.source_timestamp.to_ns()) * 1e-9);
        } catch (const std::exception& e) {  // DecodeError, FieldError: counted
          c.drop(*l.sink, e.what());
        }
        if (count > 0 && l.sink == first_sink && first_sink->samples >= count) break;
      }
    }
    if (std::chrono::steady_clock::now() >= next_write) {
      next_write += std::chrono::milliseconds(static_cast<std::int64_t>(refresh * 1e3));
      bool every = true;
      for (const auto& s : c.series) every = every && !s.y.empty();
      if (every && (!c.x || !c.x->y.empty())) write_figure(c, out, title, size, true);
    }
  }
  for (auto& l : live) waitset.detach_condition(l.reader->reader()->get_statuscondition());
  c.report();
  return write_figure(c, out, title, size, false);
}

}  // namespace

int run_plot(int argc, char** argv) {
  std::vector<std::string> words(argv + 1, argv + argc);
  if (!words.empty() && (words[0] == "-h" || words[0] == "--help")) {
    std::fputs(kUsage, stdout);
    return kExitOk;
  }
  try {
    auto spec = pliant::topic::common_option_specs();
    for (const char* o : {"-o", "--x", "--time", "--title", "--size", "--start", "--end", "--duration", "--refresh",
                          "--count"})
      spec.push_back({o, true});
    spec.push_back({"--live", false});
    const auto args = ParsedArgs::parse(words, spec);
    if (!args.has("-o")) throw UsageError("-o OUT.png|OUT.svg is required");
    const std::string out = *args.get("-o");
    const auto time = args.get("--time").value_or("stamp");
    if (time != "stamp" && time != "log") throw UsageError(fmt::format("--time '{}': expected stamp or log", time));
    const auto size = parse_size(args.get("--size").value_or("1200x600"));
    auto pos = args.positionals();
    const bool live = args.has("--live");
    for (const char* o : {"--duration", "--refresh", "--count", "--domain", "--wait", "--qos-file"})
      if (!live && args.has(o)) throw UsageError(fmt::format("{} applies to --live only", o));
    for (const char* o : {"--start", "--end"})
      if (live && args.has(o)) throw UsageError(fmt::format("{} applies to a file only", o));
    if (live) {
      if (pos.empty()) throw UsageError("--live needs at least one TOPIC.FIELD");
      return plot_live(args, pos, out, size);
    }
    if (pos.size() < 2) throw UsageError("expected FILE.mcap and at least one TOPIC.FIELD (or --live)");
    const std::string file = pos.front();
    pos.erase(pos.begin());
    return plot_file(file, args, pos, out, size);
  } catch (const UsageError& e) {
    std::fprintf(stderr, "pliant plot: %s\n\n%s", e.what(), kUsage);
    return kExitUsage;
  } catch (const pliant::plot::PlotError& e) {
    return fail(kExitUsage, e.what());  // a figure size out of range
  } catch (const std::exception& e) {
    return fail(kExitNotFound, e.what());  // DDS errors
  }
}

}  // namespace pliant::cli
