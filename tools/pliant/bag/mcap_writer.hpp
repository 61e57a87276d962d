#pragma once
// McapWriter: writes an MCAP file (https://mcap.dev/spec) from the project's own code.
//
// Layout it writes: magic, Header, then the data section (chunks of Schema/Channel/Message
// records, each chunk followed by one Message Index per channel in it, or plain records when
// unchunked; Attachments and Metadata between chunks; Schema/Channel records flushed before
// any message of their chunk go between chunks too: every chunk holds messages), Data End with the data-section CRC,
// the summary (Schemas, Channels, Statistics, Chunk Indexes, Attachment Indexes, Metadata
// Indexes, grouped by opcode), one Summary Offset per group, the Footer with the summary
// CRC and the closing magic. The data-section CRC covers every byte from the file's first
// byte up to the Data End record.
//
// Durability: a chunk reaches the file (and the OS, with fflush) when it is full or when
// flush() is called; a process killed between two flushes loses at most the open chunk, and
// the file up to the last complete record can be repaired (McapReader::recover). close()
// must be called for a complete file; the destructor calls it if it was not (errors then
// only printed). Not thread-safe: one writer thread.

#include <cstdint>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "tools/pliant/bag/mcap_format.hpp"

namespace pliant::bag {

struct WriterOptions {
  std::string profile;                   ///< Header profile ("" or "x-..."; pliant writes "")
  std::string library = "pliant";        ///< Header library
  bool chunked = true;                   ///< false: messages straight into the data section (no index)
  Compression compression = Compression::kZstd;
  std::uint64_t chunk_size = 1u << 20;   ///< a chunk is closed once its records exceed this (bytes, > 0)
  int compression_level = 0;             ///< 0: the library's fast default
  /// Throws std::invalid_argument if a value is out of range.
  void validate() const;
};

class McapWriter {
 public:
  /// Creates (truncates) `path` and writes magic and Header. Throws std::runtime_error
  /// naming the path when it cannot be opened.
  McapWriter(const std::string& path, WriterOptions options = {});
  ~McapWriter();
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  /// Adds a schema; returns its id (1, 2, ...). The same name+encoding+data gives the same id.
  std::uint16_t add_schema(const std::string& name, const std::string& encoding, const std::vector<std::uint8_t>& data);
  /// Adds a channel on `schema_id` (0: none; otherwise one add_schema returned); returns its id.
  std::uint16_t add_channel(std::uint16_t schema_id, const std::string& topic, const std::string& message_encoding,
                            const StringMap& metadata = {});
  /// Writes one message on a channel add_channel returned. Throws std::invalid_argument for
  /// an unknown channel, std::runtime_error if the file cannot be written.
  void write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time, std::uint64_t publish_time,
             const std::uint8_t* data, std::size_t size);
  void write_attachment(const Attachment& attachment);
  void write_metadata(const Metadata& metadata);

  /// Closes the open chunk (if any) and hands the file to the OS.
  void flush();
  /// Writes the rest of the file (see above) and closes it. Idempotent.
  void close();

  /// Bytes in the file so far (not counting the open chunk).
  std::uint64_t file_bytes() const { return offset_; }
  /// Bytes of messages written (payloads only), including those in the open chunk.
  std::uint64_t message_bytes() const { return message_bytes_; }
  std::uint64_t message_count() const { return stats_.message_count; }
  const std::string& path() const { return path_; }

 private:
  void put(const void* data, std::size_t size);           // to the file, CRC'd while in the data section
  void put_record(const std::vector<std::uint8_t>& rec);  // a whole record
  void emit(std::vector<std::uint8_t> rec);               // into the open chunk, or to the file if unchunked
  void close_chunk();

  std::string path_;
  WriterOptions options_;
  std::FILE* file_ = nullptr;
  std::uint64_t offset_ = 0;
  std::uint32_t data_crc_ = 0;
  bool in_data_ = true;
  bool closed_ = false;

  std::vector<Schema> schemas_;
  std::vector<Channel> channels_;
  Statistics stats_;
  std::uint64_t message_bytes_ = 0;

  // The open chunk.
  std::vector<std::uint8_t> chunk_;
  std::uint64_t chunk_start_ = 0, chunk_end_ = 0;
  bool chunk_has_messages_ = false;
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_index_;  // channel -> (time, offset)

  std::vector<ChunkIndex> chunk_indexes_;
  std::vector<AttachmentIndex> attachment_indexes_;
  std::vector<MetadataIndex> metadata_indexes_;
};

}  // namespace pliant::bag
