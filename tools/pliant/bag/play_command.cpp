// `pliant play FILE [--rate R] [--loop] [--topics A,B] [--start S] [--clock]`: republishes a
// recording with its timing (log time, scaled by --rate) and its payloads byte for byte.

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <thread>

#include <fmt/format.h>

#include "pliant/idl/registry.hpp"
#include "pliant/idl/system_traits.hpp"
#include "pliant/runtime/clock.hpp"
#include "pliant/runtime/system_topics.hpp"
#include "tools/pliant/bag/mcap_reader.hpp"
#include "tools/pliant/commands.hpp"
#include "tools/pliant/topic/graph.hpp"
#include "tools/pliant/topic/options.hpp"
#include "tools/pliant/topic/raw_type.hpp"
#include "tools/pliant/topic/signals.hpp"

namespace pliant::cli {

namespace {

namespace dds = eprosima::fastdds::dds;
using Steady = std::chrono::steady_clock;

constexpr const char* kUsage = R"(usage: pliant play FILE [options]

Republishes an MCAP recording on DDS with its recorded timing: each message at its log time
(relative to the start, divided by --rate), its payload byte for byte. Every writer offers
reliable + transient-local QoS, so every reader the recorded writers served matches and
latched topics replay latched.

options:
  --rate R        playback speed (default 1; 2: twice as fast)
  --loop          start over at the end, until Ctrl-C
  --topics A,B    only these topics (comma-separated)
  --start S       skip the first S seconds of the recording
  --clock         the file is the deployment's sim-clock master: publishes free-mode time
                  references on pliant/clock (5 per second), the recorded sim time at the
                  current playback position (from the recorded pliant/clock samples), at
                  --rate times the recorded sim rate; the recorded pliant/clock is not replayed
  --wait S        discovery time for readers before the writers are made (default 1.5); then
                  every writer waits (at most max(S, 2) s) to match the readers found, and 0.3 s
                  for those readers to match it, before the first message
  --quiet         no progress line
  --domain N      DDS domain (default: $PLIANT_DOMAIN, else 0)
  --qos-file F    Fast DDS XML profiles

exit codes: 0 ok, 1 nothing to play, 64 usage, 65 the file is not a valid MCAP (the message
names the byte offset and the record)
)";

// Samples a play writer keeps for repairs: a reader matched while the first messages were
// already out gets them resent (Fast DDS repairs from the writer's history, 2.5 s at 100 Hz).
constexpr int kPlayHistoryDepth = 256;
// After its writer matched, a reader still has to receive the writer's announcement; until
// then it drops what it is sent. Same-host discovery takes milliseconds; this covers a busy host.
constexpr auto kReaderSideSettle = std::chrono::milliseconds(300);

// Before the first message: every writer has matched the readers discovered for its topic
// (bounded by `timeout_s`; the topics still short are named in a warning), then the readers'
// side of the match settles.
void wait_for_matches(const std::map<std::uint16_t, std::unique_ptr<topic::ToolWriter>>& writers,
                      const std::map<std::uint16_t, int>& expected, const std::map<std::uint16_t, bag::Channel>& channels,
                      double timeout_s) {
  const auto until = Steady::now() + std::chrono::duration<double>(timeout_s);
  auto short_of = [&] {
    std::vector<std::string> topics;
    for (const auto& [id, w] : writers) {
      const int want = expected.at(id);
      const int have = w->matched_readers();
      if (have < want) topics.push_back(fmt::format("'{}' ({} of {} readers)", channels.at(id).topic, have, want));
    }
    return topics;
  };
  bool any = false;
  for (const auto& [id, n] : expected) any = any || n > 0;
  if (!any) return;
  std::vector<std::string> missing;
  while (!(missing = short_of()).empty() && Steady::now() < until && !topic::stop_requested()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (!missing.empty()) {
    std::fprintf(stderr, "pliant play: WARN: after %.1f s not every discovered reader matched: %s\n", timeout_s,
                 fmt::format("{}", fmt::join(missing, ", ")).c_str());
  }
  std::this_thread::sleep_for(kReaderSideSettle);
}

std::vector<std::string> split_commas(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  for (std::string part; std::getline(in, part, ',');) {
    if (!part.empty()) out.push_back(part);
  }
  return out;
}

/// Sim time as a function of log time, from the recorded pliant/clock samples.
class SimMap {
 public:
  void add(std::uint64_t log, const pliant::system::Clock& c) { samples_.push_back({log, c}); }
  bool empty() const { return samples_.empty(); }
  void sort() {
    std::stable_sort(samples_.begin(), samples_.end(), [](const S& a, const S& b) { return a.log < b.log; });
  }
  std::int64_t at(std::uint64_t log) const {
    std::int64_t best = 0;
    for (const auto& s : samples_) {  // piecewise; a recording has a few clock samples per second
      if (s.log > log) break;
      if (s.c.mode() == pliant::system::ClockMode::CLOCK_FREE && s.c.real_time_factor() > 0) {
        best = std::max(best, s.c.ns() + static_cast<std::int64_t>(
                                             (static_cast<double>(log) - static_cast<double>(s.c.wall_ns())) *
                                             s.c.real_time_factor()));
      } else {
        best = std::max(best, s.c.ns());
      }
    }
    return best;
  }

 private:
  struct S {
    std::uint64_t log;
    pliant::system::Clock c;
  };
  std::vector<S> samples_;
};

struct StopPlay {};

}  // namespace

int run_play(int argc, char** argv) {
  using namespace pliant::topic;
  std::vector<std::string> args(argv + 1, argv + argc);
  if (!args.empty() && (args[0] == "-h" || args[0] == "--help")) {
    std::fputs(kUsage, stdout);
    return kExitOk;
  }
  double rate = 1, start_s = 0;
  bool loop = false, clock = false, quiet = false;
  std::set<std::string> only;
  std::string path;
  CommonOptions common;
  try {
    auto spec = common_option_specs();
    for (const char* n : {"--rate", "--topics", "--start"}) spec.push_back({n, true});
    for (const char* n : {"--loop", "--clock", "--quiet"}) spec.push_back({n, false});
    const auto parsed = ParsedArgs::parse(args, spec);
    if (parsed.positionals().size() != 1) throw UsageError("pliant play takes one FILE");
    path = parsed.positionals()[0];
    common = common_options(parsed);
    rate = parsed.get_double("--rate", 1, 1e-3, 1e3);
    start_s = parsed.get_double("--start", 0, 0, 1e9);
    loop = parsed.has("--loop");
    clock = parsed.has("--clock");
    quiet = parsed.has("--quiet");
    if (auto t = parsed.get("--topics")) {
      for (const auto& x : split_commas(*t)) only.insert(x);
      if (only.empty()) throw UsageError("--topics names no topic");
    }
  } catch (const UsageError& e) {
    std::fprintf(stderr, "pliant play: %s\n\n%s", e.what(), kUsage);
    return kExitUsage;
  }

  try {
    bag::McapReader reader(path);
    const auto& summary = reader.summary();
    const auto stats = summary.statistics.value_or(bag::Statistics{});
    std::map<std::uint16_t, bag::Channel> channels;
    for (const auto& [id, c] : summary.channels) {
      if (!only.empty() && !only.count(c.topic)) continue;
      if (clock && c.topic == runtime::topics::kClock) continue;
      if (c.message_encoding != "cdr") {
        std::fprintf(stderr, "pliant play: WARN: '%s' is encoded as '%s', not cdr: skipped\n", c.topic.c_str(),
                     c.message_encoding.c_str());
        continue;
      }
      channels[id] = c;
    }
    for (const auto& t : only) {
      if (std::none_of(channels.begin(), channels.end(), [&](const auto& kv) { return kv.second.topic == t; })) {
        std::fprintf(stderr, "pliant play: no topic '%s' in %s\n", t.c_str(), path.c_str());
        return kExitNotFound;
      }
    }
    if (channels.empty() && !clock) {
      std::fprintf(stderr, "pliant play: nothing to play in %s\n", path.c_str());
      return kExitNotFound;
    }
    SimMap sim;
    if (clock) {
      pliant::idl::TypeTraits<pliant::system::Clock>::PubSubType codec;
      reader.read_messages(
          [&](const bag::Channel&, const bag::MessageView& m) {
            eprosima::fastrtps::rtps::SerializedPayload_t p(static_cast<std::uint32_t>(m.size));
            std::copy(m.data, m.data + m.size, p.data);
            p.length = static_cast<std::uint32_t>(m.size);
            pliant::system::Clock c;
            if (codec.deserialize(&p, &c)) sim.add(m.log_time, c);
          },
          bag::ReadOptions{0, std::numeric_limits<std::uint64_t>::max(),
                           [](const bag::Channel& c) { return c.topic == runtime::topics::kClock; }});
      sim.sort();
      if (sim.empty()) {
        std::fprintf(stderr, "pliant play: --clock: %s has no pliant/clock samples (not a sim-time recording)\n",
                     path.c_str());
        return kExitNotFound;
      }
    }

    pliant::idl::link_pliant_idl();
    install_stop_handlers();
    GraphMonitor graph(common.domain, fmt::format("pliant play ({})", ::getpid()), common.qos_file);
    // Readers have this long to be discovered: a writer created before its readers are known
    // still matches them, but the first samples may go before they did.
    std::this_thread::sleep_for(std::chrono::milliseconds(static_cast<int>(common.wait_s * 1000)));
    std::map<std::uint16_t, std::unique_ptr<ToolWriter>> writers;
    std::map<std::uint16_t, int> expected_readers;
    for (const auto& [id, c] : channels) {
      auto meta = [&](const char* k, const std::string& fallback) {
        auto it = c.metadata.find(k);
        return it == c.metadata.end() ? fallback : it->second;
      };
      const auto schema = summary.schemas.find(c.schema_id);
      const std::string type = meta("dds_type", schema == summary.schemas.end() ? std::string() : schema->second.name);
      if (type.empty()) {
        std::fprintf(stderr, "pliant play: WARN: '%s' has no type name (no schema, no dds_type): skipped\n", c.topic.c_str());
        continue;
      }
      const bool keyed = meta("keyed", "false") == "true";
      std::vector<Endpoint> readers;
      for (const auto& e : graph.endpoints(c.topic)) {
        if (e.kind == EndpointKind::kReader) readers.push_back(e);
      }
      writers[id] = std::make_unique<ToolWriter>(
          graph.dds(), c.topic, type,
          [&] {
            dds::TypeSupport key;
            if (keyed) {
              try {
                key = pliant::idl::TypeRegistry::instance().create(type);
              } catch (const std::exception&) {
              }
            }
            return dds::TypeSupport(new RawPayloadType(type, keyed, 4096, /*keep_bytes=*/true, key));
          },
          readers, "", kPlayHistoryDepth);
      expected_readers[id] = static_cast<int>(readers.size());
    }
    wait_for_matches(writers, expected_readers, channels, std::max(2.0, common.wait_s));
    dds::DataWriter* clock_writer = nullptr;
    if (clock) {
      clock_writer = graph.dds().create_writer(graph.dds().topic<pliant::system::Clock>(runtime::topics::kClock), "sensor");
    }

    const std::uint64_t first = stats.message_start_time + static_cast<std::uint64_t>(start_s * 1e9);
    std::uint64_t published = 0, failed = 0;
    std::atomic<bool> done{false};
    std::thread clock_thread;
    Steady::time_point wall0 = Steady::now();
    std::atomic<std::int64_t> wall0_ns{0};
    auto ns_of = [](Steady::time_point t) {
      return std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
    };
    // The log time being played at wall instant `now` (the clock thread's view).
    auto playing_at = [&](Steady::time_point now) {
      return static_cast<std::int64_t>(first) + static_cast<std::int64_t>(static_cast<double>(ns_of(now) - wall0_ns.load()) * rate);
    };
    if (clock) {
      clock_thread = std::thread([&] {
        std::uint64_t sent = 0;
        while (!done && !stop_requested()) {
          const std::int64_t pos = std::min<std::int64_t>(playing_at(Steady::now()), static_cast<std::int64_t>(stats.message_end_time));
          const std::int64_t ns = sim.at(static_cast<std::uint64_t>(pos));
          const std::int64_t ahead = sim.at(static_cast<std::uint64_t>(pos + static_cast<std::int64_t>(0.2e9 * rate)));
          pliant::system::Clock c;
          c.ns(ns);
          // Sim seconds per wall second over the next 0.2 s of playback; a recording whose
          // time stood still there gives a rate that barely moves (the protocol needs > 0).
          c.real_time_factor(std::max(1e-6, static_cast<double>(ahead - ns) / 0.2e9));
          c.mode(pliant::system::ClockMode::CLOCK_FREE);
          c.wall_ns(runtime::Clock::wall_ns());
          c.run_id("");
          clock_writer->write(&c);
          ++sent;
          std::this_thread::sleep_for(std::chrono::milliseconds(200));
        }
      });
    }
    auto last_progress = Steady::now();
    const bool tty = ::isatty(2);
    bag::ReadOptions ro;
    ro.start_time = first;
    ro.channel_filter = [&](const bag::Channel& c) { return writers.count(c.id) != 0; };
    try {
      do {
        wall0 = Steady::now();
        wall0_ns = ns_of(wall0);
        reader.read_messages(
            [&](const bag::Channel& c, const bag::MessageView& m) {
              const auto target = wall0 + std::chrono::nanoseconds(static_cast<std::int64_t>((m.log_time - first) / rate));
              for (;;) {
                if (stop_requested()) throw StopPlay{};
                const auto now = Steady::now();
                if (now >= target) break;
                std::this_thread::sleep_for(std::min<Steady::duration>(target - now, std::chrono::milliseconds(20)));
              }
              RawSample s;
              s.bytes.assign(m.data, m.data + m.size);
              s.payload_bytes = m.size;
              if (writers.at(c.id)->writer()->write(&s)) {
                ++published;
              } else {
                ++failed;
              }
              if (!quiet && Steady::now() - last_progress > std::chrono::seconds(1)) {
                std::fprintf(stderr, "%spliant play: %.1f / %.1f s, %llu published%s", tty ? "\r" : "",
                             (m.log_time - stats.message_start_time) * 1e-9,
                             (stats.message_end_time - stats.message_start_time) * 1e-9,
                             static_cast<unsigned long long>(published), tty ? "   " : "\n");
                last_progress = Steady::now();
              }
            },
            ro);
      } while (loop && !stop_requested());
    } catch (const StopPlay&) {
    }
    if (clock && !stop_requested()) {
      // Keep the clock running to the recording's end (messages may end before the clock).
      while (!stop_requested() && playing_at(Steady::now()) < static_cast<std::int64_t>(stats.message_end_time)) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
    }
    done = true;
    if (clock_thread.joinable()) clock_thread.join();
    // Reliable writers: let the readers acknowledge the tail before the writers go.
    for (auto& [id, w] : writers) w->writer()->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(2, 0));
    if (clock_writer) graph.dds().delete_writer(clock_writer);
    if (!quiet && tty) std::fprintf(stderr, "\n");
    std::printf("published %llu messages on %zu topics from %s%s\n", static_cast<unsigned long long>(published),
                writers.size(), path.c_str(), failed ? fmt::format(" ({} writes failed)", failed).c_str() : "");
    return published > 0 || clock ? kExitOk : kExitNotFound;
  } catch (const bag::McapError& e) {
    std::fprintf(stderr, "pliant play: %s: %s\n", path.c_str(), e.what());
    return kExitDataError;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "pliant play: %s\n", e.what());
    return kExitNotFound;
  }
}

}  // namespace pliant::cli
