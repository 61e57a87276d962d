#pragma once
// Recorder: the DDS half of `pliant record`. Discovers topics as their writers appear (late
// joiners included), reads each with the raw payload type (the CDR bytes as they came off the
// wire, encapsulation header included; no decode), a reader QoS that matches its writers
// (reliability, durability: a transient-local writer's latched samples are caught), and hands
// the samples through a bounded queue to one writer thread that writes MCAP (SplitWriter).
//
// Per topic it counts what it received and what it lost: DDS sample-lost events (a best-effort
// or overrun reader missed samples) and samples dropped because its own queue was full. The
// counts are printed in the summary and stored in every file's "pliant.record" metadata.
// Channel metadata carries the writers' QoS (reliability, durability, deadline, ownership,
// partitions: what DDS discovery announces; DDS does not announce the history kind/depth).

#include <atomic>
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <regex>
#include <string>
#include <vector>

#include "tools/pliant/bag/mcap_format.hpp"

namespace pliant::bag {

struct RecordOptions {
  std::string output;                 ///< file (or split pattern); required
  bool all = false;                   ///< every topic (else `topics`)
  std::vector<std::string> topics;
  std::optional<std::regex> exclude;  ///< topics matching it are not recorded
  std::string exclude_text;
  double duration_s = 0;              ///< 0: until SIGINT/SIGTERM
  std::uint64_t split_bytes = 0;
  double split_duration_s = 0;
  Compression compression = Compression::kZstd;
  int domain = 0;
  std::string qos_file;
  std::uint64_t queue_bytes = 512ull << 20;  ///< samples waiting for the writer thread
  bool progress = true;               ///< progress line on stderr, once a second
  /// Throws std::invalid_argument naming the option.
  void validate() const;
};

struct TopicCounts {
  std::string topic, type;
  std::uint64_t messages = 0, bytes = 0;
  std::uint64_t lost_dds = 0;    ///< sample-lost events
  std::uint64_t lost_queue = 0;  ///< own queue overflow
};

struct RecordResult {
  std::vector<std::string> files;
  std::vector<TopicCounts> topics;
  std::uint64_t messages = 0, bytes = 0;
  double seconds = 0;
  std::uint64_t lost() const;
};

/// Records until `stop()` returns true (polled every 50 ms) or the duration passes. Throws
/// std::runtime_error if the output cannot be written or DDS cannot start.
RecordResult record(const RecordOptions& options, bool (*stop)());

}  // namespace pliant::bag
