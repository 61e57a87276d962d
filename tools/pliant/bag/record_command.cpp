// `pliant record [-o FILE.mcap] [--all | TOPIC...] [--exclude REGEX] [--duration S]
//  [--split-size MB] [--split-duration S] [--compression zstd|lz4|none] [--domain N]`

#include <cstdio>
#include <ctime>

#include <fmt/format.h>

#include "tools/pliant/bag/recorder.hpp"
#include "tools/pliant/commands.hpp"
#include "tools/pliant/topic/options.hpp"
#include "tools/pliant/topic/signals.hpp"

namespace pliant::cli {

namespace {
constexpr const char* kUsage = R"(usage: pliant record [-o FILE.mcap] [--all | TOPIC...] [options]

Records DDS topics into an MCAP file: CDR payloads as they came off the wire (encapsulation
header included), omgidl schemas, the writers' QoS in the channel metadata, log time (reception,
wall clock) and publish time (the writer's source timestamp). Topics are discovered as their
writers appear. Ctrl-C (SIGINT/SIGTERM) ends the recording with a complete file.

options:
  -o FILE              output (default pliant_YYYYmmdd_HHMMSS.mcap); with splitting the
                       files are FILE_0.mcap, FILE_1.mcap, ...
  --all                every topic on the domain (else: the TOPICs named)
  --exclude REGEX      leave out topics matching REGEX (ECMAScript, searched anywhere)
  --duration S         stop after S seconds
  --split-size MB      start a new file when the current one would exceed MB (to within one chunk, 1 MiB)
  --split-duration S   start a new file every S seconds of log time
  --compression C      zstd (default), lz4 or none
  --queue-mb N         samples held for the writer thread before dropping (default 512)
  --quiet              no progress line
  --domain N           DDS domain (default: $PLIANT_DOMAIN, else 0)
  --qos-file F         Fast DDS XML profiles (default: the shipped ones)

prints per-topic counts and losses (DDS sample-lost, own queue overflow) at the end; the same
counts are in each file's "pliant.record" metadata.
exit codes: 0 ok, 1 nothing recorded, 2 samples were lost, 3 the file could not be written, 64 usage
)";

std::string default_name() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  localtime_r(&t, &tm);
  char buf[64];
  std::strftime(buf, sizeof buf, "pliant_%Y%m%d_%H%M%S.mcap", &tm);
  return buf;
}
}  // namespace

int run_record(int argc, char** argv) {
  using namespace pliant::topic;
  std::vector<std::string> args(argv + 1, argv + argc);
  if (!args.empty() && (args[0] == "-h" || args[0] == "--help")) {
    std::fputs(kUsage, stdout);
    return kExitOk;
  }
  bag::RecordOptions o;
  try {
    auto spec = common_option_specs();
    for (const char* n : {"-o", "--exclude", "--duration", "--split-size", "--split-duration", "--compression", "--queue-mb"})
      spec.push_back({n, true});
    spec.push_back({"--all", false});
    spec.push_back({"--quiet", false});
    const auto parsed = ParsedArgs::parse(args, spec);
    const auto common = common_options(parsed);
    o.domain = common.domain;
    o.qos_file = common.qos_file;
    o.output = parsed.get("-o").value_or(default_name());
    o.all = parsed.has("--all");
    o.topics = parsed.positionals();
    if (auto ex = parsed.get("--exclude")) {
      try {
        o.exclude = std::regex(*ex, std::regex::ECMAScript);
        o.exclude_text = *ex;
      } catch (const std::regex_error& e) {
        throw UsageError(fmt::format("--exclude: '{}' is no regular expression: {}", *ex, e.what()));
      }
    }
    o.duration_s = parsed.get_double("--duration", 0, 0, 1e9);
    o.split_bytes = static_cast<std::uint64_t>(parsed.get_double("--split-size", 0, 0, 1e7) * 1e6);
    o.split_duration_s = parsed.get_double("--split-duration", 0, 0, 1e9);
    o.queue_bytes = static_cast<std::uint64_t>(parsed.get_int("--queue-mb", 512, 1, 1 << 20)) << 20;
    o.progress = !parsed.has("--quiet");
    try {
      o.compression = bag::parse_compression(parsed.get("--compression").value_or("zstd"));
    } catch (const std::invalid_argument& e) {
      throw UsageError(std::string("--compression: ") + e.what());
    }
    try {
      o.validate();
    } catch (const std::invalid_argument& e) {
      throw UsageError(e.what());
    }
  } catch (const UsageError& e) {
    std::fprintf(stderr, "pliant record: %s\n\n%s", e.what(), kUsage);
    return kExitUsage;
  }
  install_stop_handlers();
  bag::RecordResult r;
  try {
    r = bag::record(o, &stop_requested);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "pliant record: %s\n", e.what());
    return kExitIncomplete;
  }
  std::printf("recorded %llu messages (%.1f MB) on %zu topics in %.1f s into %s%s\n",
              static_cast<unsigned long long>(r.messages), static_cast<double>(r.bytes) / 1e6, r.topics.size(), r.seconds,
              r.files.empty() ? "" : r.files.front().c_str(),
              r.files.size() > 1 ? fmt::format(" .. {} ({} files)", r.files.back(), r.files.size()).c_str() : "");
  for (const auto& t : r.topics) {
    std::printf("  %-40s %10llu msgs  lost %llu (sample-lost %llu, queue %llu)  %s\n", t.topic.c_str(),
                static_cast<unsigned long long>(t.messages), static_cast<unsigned long long>(t.lost_dds + t.lost_queue),
                static_cast<unsigned long long>(t.lost_dds), static_cast<unsigned long long>(t.lost_queue), t.type.c_str());
  }
  std::fflush(stdout);
  if (r.lost() > 0) {
    std::fprintf(stderr, "pliant record: %llu samples lost\n", static_cast<unsigned long long>(r.lost()));
    return 2;
  }
  return r.messages > 0 ? kExitOk : kExitNotFound;
}

}  // namespace pliant::cli
