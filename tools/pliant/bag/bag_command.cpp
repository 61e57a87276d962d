// `pliant bag info FILE` and `pliant bag check FILE [--recover [-o OUT]]`.

#include <cstdio>
#include <filesystem>
#include <set>

#include <fmt/format.h>

#include "tools/pliant/bag/mcap_reader.hpp"
#include "tools/pliant/commands.hpp"
#include "tools/pliant/topic/options.hpp"

namespace pliant::cli {

namespace {
constexpr const char* kUsage = R"(usage: pliant bag <info|check> FILE [options]

  info FILE              duration, per-channel message counts and rates, compression,
                         schemas, QoS, and the recorder's losses
  check FILE             verifies structure, CRCs (data section, chunks, attachments,
                         summary), message and chunk indexes, statistics
      --recover          a file that fails (e.g. of a killed recorder): rebuild it from its
                         whole records, complete and indexed
      -o OUT             write the repaired file to OUT (default: in place; the original
                         is kept as FILE.orig)
      --compression C    chunks of the repaired file: zstd (default), lz4, none

exit codes: 0 ok (check: no problem, or repaired), 64 usage, 65 the file is not a valid MCAP
(the message names the byte offset and the record), 1 the file cannot be opened
)";

std::string seconds_text(std::uint64_t a, std::uint64_t b) { return fmt::format("{:.3f} s", (b - a) * 1e-9); }

int info(const std::string& path) {
  bag::McapReader r(path, /*allow_unfinished=*/true);
  const auto& s = r.summary();
  std::printf("file:        %s (%.2f MB%s)\n", path.c_str(), r.size() / 1e6,
              r.finished() ? "" : fmt::format(", UNFINISHED: {}; `pliant bag check --recover`", r.tail_problem()).c_str());
  std::printf("library:     %s%s\n", s.header.library.c_str(), s.header.profile.empty() ? "" : (" profile " + s.header.profile).c_str());
  const auto st = s.statistics.value_or(bag::Statistics{});
  std::printf("duration:    %s (log time %llu .. %llu ns)\n", seconds_text(st.message_start_time, st.message_end_time).c_str(),
              static_cast<unsigned long long>(st.message_start_time), static_cast<unsigned long long>(st.message_end_time));
  std::uint64_t compressed = 0, uncompressed = 0;
  std::set<std::string> compressions;
  for (const auto& c : s.chunk_indexes) {
    compressed += c.compressed_size;
    uncompressed += c.uncompressed_size;
    compressions.insert(c.compression.empty() ? "none" : c.compression);
  }
  std::string comp;
  for (const auto& c : compressions) comp += (comp.empty() ? "" : ",") + c;
  std::printf("messages:    %llu in %u chunks", static_cast<unsigned long long>(st.message_count), st.chunk_count);
  if (!s.chunk_indexes.empty()) {
    std::printf(" (compression %s: %.2f MB -> %.2f MB)", comp.c_str(), uncompressed / 1e6, compressed / 1e6);
  }
  std::printf("\nattachments: %u, metadata: %u\n", st.attachment_count, st.metadata_count);
  std::printf("schemas:     %zu\n", s.schemas.size());
  for (const auto& [id, sc] : s.schemas) {
    std::printf("  %3u %-42s %s, %zu bytes\n", id, sc.name.c_str(), sc.encoding.c_str(), sc.data.size());
  }
  const double dur = (st.message_end_time - st.message_start_time) * 1e-9;
  std::printf("channels:    %zu\n", s.channels.size());
  std::printf("  %3s %-36s %-34s %10s %10s  %s\n", "id", "topic", "schema", "messages", "rate Hz", "qos");
  for (const auto& [id, c] : s.channels) {
    const auto it = st.channel_message_counts.find(id);
    const std::uint64_t n = it == st.channel_message_counts.end() ? 0 : it->second;
    auto meta = [&](const char* k) {
      auto m = c.metadata.find(k);
      return m == c.metadata.end() ? std::string("-") : m->second;
    };
    const auto sc = s.schemas.find(c.schema_id);
    std::printf("  %3u %-36s %-34s %10llu %10.2f  %s %s\n", id, c.topic.c_str(),
                sc == s.schemas.end() ? "(none)" : sc->second.name.c_str(), static_cast<unsigned long long>(n),
                dur > 0 && n > 1 ? (n - 1) / dur : 0.0, meta("reliability").c_str(), meta("durability").c_str());
  }
  for (const auto& m : r.metadata()) {
    if (m.name != "pliant.record") continue;
    auto lost = m.metadata.find("lost");
    std::printf("losses:      %s sample(s) (recorder)\n", lost == m.metadata.end() ? "?" : lost->second.c_str());
    for (const auto& [k, v] : m.metadata) {
      if ((k.rfind("lost_dds.", 0) == 0 || k.rfind("lost_queue.", 0) == 0) && v != "0") {
        std::printf("  %s %s\n", k.c_str(), v.c_str());
      }
    }
  }
  return kExitOk;
}

int check(const std::string& path, bool repair, const std::string& out, bag::Compression compression) {
  std::vector<std::string> errors;
  std::uint64_t messages = 0, chunks = 0;
  try {
    bag::McapReader r(path);
    const auto rep = r.check();
    errors = rep.errors;
    messages = rep.messages;
    chunks = rep.chunks;
  } catch (const bag::McapError& e) {
    errors.push_back(e.what());
  }
  if (errors.empty()) {
    std::printf("%s: ok: %llu messages in %llu chunks, CRCs and indexes verified\n", path.c_str(),
                static_cast<unsigned long long>(messages), static_cast<unsigned long long>(chunks));
    return kExitOk;
  }
  for (const auto& e : errors) std::fprintf(stderr, "pliant bag check: %s: %s\n", path.c_str(), e.c_str());
  if (!repair) return kExitDataError;
  const std::string target = out.empty() ? path : out;
  const std::string tmp = target + ".recover.tmp";
  const auto rep = bag::recover(path, tmp, compression);
  if (out.empty()) {
    std::filesystem::rename(path, path + ".orig");
  }
  std::filesystem::rename(tmp, target);
  std::printf("%s: repaired into %s: %llu messages kept, %llu of %llu bytes dropped%s%s\n", path.c_str(), target.c_str(),
              static_cast<unsigned long long>(rep.messages), static_cast<unsigned long long>(rep.bytes_dropped),
              static_cast<unsigned long long>(rep.bytes_kept + rep.bytes_dropped), rep.tail_problem.empty() ? "" : " at ",
              rep.tail_problem.c_str());
  if (out.empty()) std::printf("  the original is kept as %s.orig\n", path.c_str());
  return kExitOk;
}
}  // namespace

int run_bag(int argc, char** argv) {
  using namespace pliant::topic;
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty() || args[0] == "-h" || args[0] == "--help") {
    std::fputs(kUsage, args.empty() ? stderr : stdout);
    return args.empty() ? kExitUsage : kExitOk;
  }
  try {
    const auto parsed = ParsedArgs::parse(args, {{"--recover", false}, {"-o", true}, {"--compression", true}});
    const auto& pos = parsed.positionals();
    if (pos.size() != 2) throw UsageError(fmt::format("'{}' takes one FILE", pos.empty() ? "" : pos[0]));
    const std::string sub = pos[0];
    if (sub != "check" && (parsed.has("--recover") || parsed.has("-o") || parsed.has("--compression"))) {
      throw UsageError("--recover, -o and --compression belong to 'check'");
    }
    if (parsed.has("-o") && !parsed.has("--recover")) throw UsageError("-o needs --recover");
    bag::Compression c = bag::Compression::kZstd;
    try {
      c = bag::parse_compression(parsed.get("--compression").value_or("zstd"));
    } catch (const std::invalid_argument& e) {
      throw UsageError(e.what());
    }
    try {
      if (sub == "info") return info(pos[1]);
      if (sub == "check") return check(pos[1], parsed.has("--recover"), parsed.get("-o").value_or(""), c);
    } catch (const bag::McapError& e) {
      std::fprintf(stderr, "pliant bag %s: %s: %s\n", sub.c_str(), pos[1].c_str(), e.what());
      return kExitDataError;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "pliant bag %s: %s\n", sub.c_str(), e.what());
      return kExitNotFound;
    }
    throw UsageError(fmt::format("unknown subcommand '{}'", sub));
  } catch (const UsageError& e) {
    std::fprintf(stderr, "pliant bag: %s\n\n%s", e.what(), kUsage);
    return kExitUsage;
  }
}

}  // namespace pliant::cli
