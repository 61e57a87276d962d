// `pliant play FILE [--rate R] [--loop] [--topics A,B] [--start S] [--clock]`: republishes a
// recording with its timing (log time, scaled by --rate) and its payloads byte for byte.

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastrtps/types/DynamicType.h>
#include <fastrtps/types/DynamicTypeMember.h>
#include <fastrtps/types/MemberDescriptor.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <map>
#include <limits>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <thread>

#include <fmt/format.h>

#include "pliant/idl/registry.hpp"
#include "pliant/idl/system_traits.hpp"
#include "pliant/runtime/clock.hpp"
#include "pliant/runtime/system_topics.hpp"
#include "tools/pliant/bag/lockstep_master.hpp"
#include "tools/pliant/bag/mcap_reader.hpp"
#include "tools/pliant/commands.hpp"
#include "tools/pliant/topic/graph.hpp"
#include "tools/pliant/topic/options.hpp"
#include "tools/pliant/topic/raw_type.hpp"
#include "tools/pliant/topic/sample_json.hpp"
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
  --clock [free]  the file is the deployment's sim-clock master: publishes free-mode time
                  references on pliant/clock (5 per second), the recorded sim time at the
                  current playback position (from the recorded pliant/clock samples), at
                  --rate times the recorded sim rate; the recorded pliant/clock and
                  pliant/clock_done are not replayed
  --clock lockstep  the file is a lockstep clock master (components/runtime clock.hpp) for the
                  sim-time components on the domain (their --clock-mode lockstep): before it
                  grants t it has published every message due up to t, so a component takes
                  each message inside the grant it was written in, at the same sim time and in
                  the same order as the recorded one. A message is due at the recorded sim time
                  at its log time, or at its header stamp if later (types that start with
                  pliant::common::Header). It also grants every instant at which a component
                  has an activity due, up to the recording's last sim time, no faster than
                  --rate times the recorded sim rate (--rate 1000: as fast as they answer).
                  Reproducible on one host with one transport (PLIANT_TRANSPORT=shm); no --loop
  --run-id ID     --clock lockstep: drive only the components of this run (default: all)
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
    prefix_max_.resize(samples_.size());
    std::int64_t m = std::numeric_limits<std::int64_t>::min();
    for (std::size_t i = 0; i < samples_.size(); ++i) prefix_max_[i] = m = std::max(m, samples_[i].c.ns());
  }
  /// Sim time at log time `log`: the newest sim time the recorded clock had given by then
  /// (a lockstep grant; a free-mode reference extrapolated at its rate). Binary search: a
  /// lockstep recording holds a few clock samples per granted instant.
  std::int64_t at(std::uint64_t log) const {
    const auto it = std::upper_bound(samples_.begin(), samples_.end(), log,
                                     [](std::uint64_t l, const S& s) { return l < s.log; });
    if (it == samples_.begin()) return 0;
    const std::size_t i = static_cast<std::size_t>(it - samples_.begin()) - 1;
    std::int64_t best = std::max<std::int64_t>(0, prefix_max_[i]);
    const auto& c = samples_[i].c;
    if (c.mode() == pliant::system::ClockMode::CLOCK_FREE && c.real_time_factor() > 0) {
      best = std::max(best, c.ns() + static_cast<std::int64_t>((static_cast<double>(log) - static_cast<double>(c.wall_ns())) *
                                                                c.real_time_factor()));
    }
    return best;
  }
  /// Sim seconds per log second over the whole recording (1 if it does not advance).
  double achieved_rate() const {
    if (samples_.size() < 2 || samples_.back().log <= samples_.front().log) return 1.0;
    const double sim = static_cast<double>(prefix_max_.back() - samples_.front().c.ns());
    const double wall = static_cast<double>(samples_.back().log - samples_.front().log);
    return sim > 0 ? sim / wall : 1.0;
  }
  bool lockstep() const {
    return std::any_of(samples_.begin(), samples_.end(),
                       [](const S& s) { return s.c.mode() == pliant::system::ClockMode::CLOCK_LOCKSTEP; });
  }

 private:
  struct S {
    std::uint64_t log;
    pliant::system::Clock c;
  };
  std::vector<S> samples_;
  std::vector<std::int64_t> prefix_max_;
};

struct StopPlay {};

/// The message's sim time for a lockstep replay: when its type starts with a
/// pliant::common::Header, its stamp (little or big endian CDR: the int64 right after the
/// encapsulation header).
std::optional<std::int64_t> header_stamp(const bag::MessageView& m) {
  if (m.size < 12 || m.data[0] != 0 || m.data[1] > 1) return std::nullopt;
  std::int64_t v = 0;
  for (int k = 0; k < 8; ++k) {
    const int b = m.data[1] == 1 ? 4 + k : 11 - k;  // little endian: lowest byte first
    v |= static_cast<std::int64_t>(m.data[b]) << (8 * k);
  }
  return v;
}

bool starts_with_header(const std::string& type) {
  std::string why;
  const auto t = topic::dynamic_type_for(type, &why);
  if (!t) return false;
  std::map<eprosima::fastrtps::types::MemberId, eprosima::fastrtps::types::DynamicTypeMember*> members;
  t->get_all_members(members);
  for (const auto& [id, m] : members) {
    if (m->get_descriptor()->get_index() != 0) continue;
    const auto mt = m->get_descriptor()->get_type();
    return mt && mt->get_name() == "pliant::common::Header";
  }
  return false;
}

struct LockstepPlay {
  bag::McapReader& reader;
  const SimMap& sim;
  const std::map<std::uint16_t, std::unique_ptr<topic::ToolWriter>>& writers;
  std::map<std::uint16_t, bool> stamped;  // channel -> its sim time may come from the header stamp
  std::uint64_t first_log = 0, end_log = 0;
  double rate = 1;
  bool quiet = false;
  std::string run_id;

  int run(const std::string& path, bag::LockstepMaster& master, int followers) {
    const double pace = rate * sim.achieved_rate();  // sim s per wall s, a ceiling
    const std::int64_t start_ns = sim.at(first_log);
    const std::int64_t end_ns = std::max(start_ns, sim.at(end_log));
    const std::int64_t max_stamp = end_ns + bag::LockstepMaster::kHorizonNs;
    if (!sim.lockstep()) {
      std::fprintf(stderr, "pliant play: note: %s was not recorded on a lockstep clock: the sim time of each message "
                           "is the recorded free-mode time at its log time, not the grant it was written in\n",
                   path.c_str());
    }
    std::int64_t pending = bag::LockstepMaster::kNone;  // earliest message published but not granted
    std::uint64_t published = 0, failed = 0, late = 0, from_stamp = 0;
    bool started = false, stopped = false;
    const auto wall0 = Steady::now();
    auto last_progress = wall0;
    const bool tty = ::isatty(2);
    auto grant = [&](std::int64_t t) {
      if (rate < 1e3) {  // no faster than the pace (--rate 1000: as fast as the followers answer)
        const auto release = wall0 + std::chrono::nanoseconds(static_cast<std::int64_t>(static_cast<double>(t - start_ns) / pace));
        std::this_thread::sleep_until(release);
      }
      master.grant(t, topic::stop_requested, &stopped);
      if (stopped) throw StopPlay{};
      if (pending <= t) pending = bag::LockstepMaster::kNone;
      started = true;
      if (!quiet && Steady::now() - last_progress > std::chrono::seconds(1)) {
        std::fprintf(stderr, "%spliant play: sim %.1f / %.1f s, %llu published, %llu grants%s", tty ? "\r" : "",
                     static_cast<double>(t) * 1e-9, static_cast<double>(end_ns) * 1e-9,
                     static_cast<unsigned long long>(published),
                     static_cast<unsigned long long>(master.totals().grants), tty ? "   " : "\n");
        last_progress = Steady::now();
      }
    };
    // Grants every instant before `s` at which a follower or a published message is due.
    // `cap`: the last instant to grant (the recording's end).
    auto grant_before = [&](std::int64_t s, std::int64_t cap) {
      for (;;) {
        std::int64_t t = started ? bag::next_grant_ns(master.granted_ns(), master.followers_due_ns(master.granted_ns()),
                                                      pending, bag::LockstepMaster::kHorizonNs)
                                 : start_ns;
        if (started && cap > master.granted_ns()) t = std::min(t, cap);
        if (t >= s) return;
        grant(t);
      }
    };
    bag::ReadOptions ro;
    ro.start_time = first_log;
    ro.channel_filter = [&](const bag::Channel& c) { return writers.count(c.id) != 0; };
    try {
      reader.read_messages(
          [&](const bag::Channel& c, const bag::MessageView& m) {
            std::int64_t s = sim.at(m.log_time);
            if (stamped.at(c.id)) {
              // The writer stamps at the instant it writes (timers at their due instant): a
              // later stamp than the clock seen at the log time means the sample was logged
              // before the grant it belongs to (it overtook the grant on the way to the recorder).
              if (const auto st = header_stamp(m); st && *st > s && *st <= max_stamp) {
                s = *st;
                ++from_stamp;
              }
            }
            grant_before(s, bag::LockstepMaster::kNone);
            if (started && s <= master.granted_ns()) ++late;
            topic::RawSample r;
            r.bytes.assign(m.data, m.data + m.size);
            r.payload_bytes = m.size;
            if (writers.at(c.id)->writer()->write(&r)) {
              ++published;
            } else {
              ++failed;
            }
            pending = std::min(pending, std::max(s, started ? master.granted_ns() + 1 : start_ns));
          },
          ro);
      grant_before(end_ns + 1, end_ns);
      while (pending != bag::LockstepMaster::kNone) grant(pending);
    } catch (const StopPlay&) {
    }
    for (auto& [id, w] : writers) w->writer()->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(2, 0));
    if (!quiet && tty) std::fprintf(stderr, "\n");
    const auto& tot = master.totals();
    std::printf("published %llu messages on %zu topics from %s%s; lockstep: %llu grants in %llu rounds to sim %.3f s "
                "(%.3f to %.3f s recorded), %d follower%s, %llu messages late, %llu placed by their stamp, %llu resends, "
                "%llu exclusions, %llu rounds held by busy notes, %.2f s wall\n",
                static_cast<unsigned long long>(published), writers.size(), path.c_str(),
                failed ? fmt::format(" ({} writes failed)", failed).c_str() : "",
                static_cast<unsigned long long>(tot.grants), static_cast<unsigned long long>(tot.rounds),
                static_cast<double>(master.granted_ns()) * 1e-9, static_cast<double>(start_ns) * 1e-9,
                static_cast<double>(end_ns) * 1e-9, followers, followers == 1 ? "" : "s",
                static_cast<unsigned long long>(late), static_cast<unsigned long long>(from_stamp),
                static_cast<unsigned long long>(tot.resends), static_cast<unsigned long long>(tot.exclusions),
                static_cast<unsigned long long>(tot.busy_holds), std::chrono::duration<double>(Steady::now() - wall0).count());
    if (late) {
      std::fprintf(stderr, "pliant play: WARN: %llu messages were due before the time already granted: each went "
                           "into the next grant\n", static_cast<unsigned long long>(late));
    }
    return kExitOk;
  }
};

}  // namespace

int run_play(int argc, char** argv) {
  using namespace pliant::topic;
  std::vector<std::string> args(argv + 1, argv + argc);
  if (!args.empty() && (args[0] == "-h" || args[0] == "--help")) {
    std::fputs(kUsage, stdout);
    return kExitOk;
  }
  double rate = 1, start_s = 0;
  bool loop = false, clock = false, quiet = false, lockstep = false;
  std::string run_id;
  // `--clock [free|lockstep]`: the mode word, if one follows, is the flag's value.
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "--clock=lockstep" || (args[i] == "--clock" && i + 1 < args.size() && args[i + 1] == "lockstep")) {
      lockstep = true;
    }
    if (args[i] == "--clock=lockstep" || args[i] == "--clock=free") {
      args[i] = "--clock";
    } else if (args[i] == "--clock" && i + 1 < args.size() && (args[i + 1] == "lockstep" || args[i + 1] == "free")) {
      args.erase(args.begin() + static_cast<std::ptrdiff_t>(i) + 1);
    }
  }
  std::set<std::string> only;
  std::string path;
  CommonOptions common;
  try {
    auto spec = common_option_specs();
    for (const char* n : {"--rate", "--topics", "--start", "--run-id"}) spec.push_back({n, true});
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
    run_id = parsed.get("--run-id").value_or("");
    if (lockstep && loop) throw UsageError("--clock lockstep cannot --loop (sim time does not go back)");
    if (!run_id.empty() && !lockstep) throw UsageError("--run-id is for --clock lockstep");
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
      if (clock && (c.topic == runtime::topics::kClock || c.topic == runtime::topics::kClockDone)) continue;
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
    // --clock lockstep: the followers first (their readers exist once they are active), then
    // the discovery of the readers below finds theirs.
    std::unique_ptr<bag::LockstepMaster> master;
    int followers = 0;
    if (lockstep) {
      bag::LockstepMaster::Options mo;
      mo.run_id = run_id;
      mo.real_time_factor = rate * sim.achieved_rate();
      master = std::make_unique<bag::LockstepMaster>(graph.dds(), mo);
      const double timeout = std::max(10.0, 2 * common.wait_s);
      followers = master->wait_for_followers(timeout, 0.0, stop_requested);
      if (stop_requested()) return kExitOk;
      if (followers == 0) {
        std::fprintf(stderr, "pliant play: --clock lockstep: no lockstep follower on the domain (a sim-time component "
                             "with --clock-mode lockstep) within %.0f s; granting anyway\n", timeout);
      }
    }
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
    if (lockstep) {
      LockstepPlay lp{reader, sim, writers, {}, stats.message_start_time + static_cast<std::uint64_t>(start_s * 1e9),
                      stats.message_end_time, rate, quiet, run_id};
      for (const auto& [id, w] : writers) {
        const auto& c = channels.at(id);
        const auto schema = summary.schemas.find(c.schema_id);
        const auto dt = c.metadata.find("dds_type");
        lp.stamped[id] = starts_with_header(dt != c.metadata.end() ? dt->second
                                            : schema != summary.schemas.end() ? schema->second.name : std::string());
      }
      return lp.run(path, *master, followers);
    }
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
