#pragma once
// SplitWriter: a recording as one MCAP file or a sequence of them. Each file is complete on
// its own (every channel and schema known so far, Metadata from the provider at its close):
// a split never leaves a file that needs the others. No DDS.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "tools/pliant/bag/mcap_writer.hpp"

namespace pliant::bag {

class SplitWriter {
 public:
  /// `path`: the file, or with splitting (split_bytes > 0 or split_ns > 0) the name pattern:
  /// "run.mcap" gives run_0.mcap, run_1.mcap, ... A new file starts before the message that
  /// would make the current one exceed split_bytes, or whose log time is split_ns or more
  /// past the current file's first message.
  SplitWriter(std::string path, WriterOptions options, std::uint64_t split_bytes = 0, std::int64_t split_ns = 0);
  ~SplitWriter();

  /// Metadata records written into each file as it is closed (losses so far, ...).
  void set_metadata_provider(std::function<std::vector<Metadata>()> provider) { provider_ = std::move(provider); }

  /// A channel for every file from now on; returns its id (stable across files).
  std::uint16_t add_channel(const std::string& topic, const std::string& message_encoding, const Schema& schema,
                            const StringMap& metadata);
  void write(std::uint16_t channel, std::uint32_t sequence, std::uint64_t log_time, std::uint64_t publish_time,
             const std::uint8_t* data, std::size_t size);
  void flush();
  void close();

  const std::vector<std::string>& files() const { return files_; }
  std::uint64_t messages() const { return messages_; }
  std::uint64_t bytes() const { return bytes_; }  ///< payload bytes written, all files

 private:
  void open_next();
  struct Ch {
    std::string topic, encoding;
    Schema schema;
    StringMap metadata;
  };
  std::string path_;
  WriterOptions options_;
  std::uint64_t split_bytes_;
  std::int64_t split_ns_;
  std::function<std::vector<Metadata>()> provider_;
  std::vector<Ch> channels_;
  std::vector<std::uint16_t> file_ids_;  // logical -> current file's channel id
  std::unique_ptr<McapWriter> writer_;
  std::vector<std::string> files_;
  std::uint64_t file_first_log_ = 0;
  bool file_has_messages_ = false;
  std::uint64_t messages_ = 0, bytes_ = 0;
};

}  // namespace pliant::bag
