#pragma once
// MCAP records (format version 0, https://mcap.dev/spec), as plain structs shared by
// McapWriter and McapReader. Written by the project from the published specification; no
// DDS here. All integers little-endian; times are uint64 ns on the recording's clock.

#include <cstddef>
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace pliant::bag {

inline constexpr std::uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};

enum class Opcode : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

/// "Chunk", "Message", ... or "opcode 0x42" for an unknown one.
std::string opcode_name(std::uint8_t op);

/// Chunk compression. The spec's strings: "" (none), "lz4" (LZ4 frame), "zstd".
enum class Compression { kNone, kLz4, kZstd };
std::string compression_name(Compression c);
/// Parses "none"/""/"lz4"/"zstd"; throws std::invalid_argument otherwise.
Compression parse_compression(const std::string& text);

/// A file that does not follow the format: where (byte offset from the start of the file),
/// which record (opcode_name, or "magic"/"file"), and what is wrong.
class McapError : public std::runtime_error {
 public:
  McapError(std::uint64_t offset, std::string record, const std::string& what);
  std::uint64_t offset() const { return offset_; }
  const std::string& record() const { return record_; }
  /// what() without the "offset N: Record: " prefix.
  const std::string& detail() const { return detail_; }

 private:
  std::uint64_t offset_;
  std::string record_;
  std::string detail_;
};

using StringMap = std::map<std::string, std::string>;

struct Header {
  std::string profile;
  std::string library;
};

struct Footer {
  std::uint64_t summary_start = 0;
  std::uint64_t summary_offset_start = 0;
  std::uint32_t summary_crc = 0;
};

struct Schema {
  std::uint16_t id = 0;  ///< never 0
  std::string name;      ///< e.g. "pliant::sensing::Image"
  std::string encoding;  ///< e.g. "omgidl"
  std::vector<std::uint8_t> data;
  bool operator==(const Schema& o) const {
    return id == o.id && name == o.name && encoding == o.encoding && data == o.data;
  }
};

struct Channel {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;  ///< 0: no schema
  std::string topic;
  std::string message_encoding;  ///< e.g. "cdr"
  StringMap metadata;
  bool operator==(const Channel& o) const {
    return id == o.id && schema_id == o.schema_id && topic == o.topic && message_encoding == o.message_encoding &&
           metadata == o.metadata;
  }
};

/// A message as read: `data` points into the reader's buffer (valid during the callback).
struct MessageView {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0;
  std::uint64_t publish_time = 0;
  const std::uint8_t* data = nullptr;
  std::size_t size = 0;
};

struct ChunkIndex {
  std::uint64_t message_start_time = 0;
  std::uint64_t message_end_time = 0;
  std::uint64_t chunk_start_offset = 0;
  std::uint64_t chunk_length = 0;
  std::map<std::uint16_t, std::uint64_t> message_index_offsets;
  std::uint64_t message_index_length = 0;
  std::string compression;
  std::uint64_t compressed_size = 0;
  std::uint64_t uncompressed_size = 0;
};

struct Attachment {
  std::uint64_t log_time = 0;
  std::uint64_t create_time = 0;
  std::string name;
  std::string media_type;
  std::vector<std::uint8_t> data;
};

struct AttachmentIndex {
  std::uint64_t offset = 0;
  std::uint64_t length = 0;
  std::uint64_t log_time = 0;
  std::uint64_t create_time = 0;
  std::uint64_t data_size = 0;
  std::string name;
  std::string media_type;
};

struct Metadata {
  std::string name;
  StringMap metadata;
};

struct MetadataIndex {
  std::uint64_t offset = 0;
  std::uint64_t length = 0;
  std::string name;
};

struct Statistics {
  std::uint64_t message_count = 0;
  std::uint16_t schema_count = 0;
  std::uint32_t channel_count = 0;
  std::uint32_t attachment_count = 0;
  std::uint32_t metadata_count = 0;
  std::uint32_t chunk_count = 0;
  std::uint64_t message_start_time = 0;
  std::uint64_t message_end_time = 0;
  std::map<std::uint16_t, std::uint64_t> channel_message_counts;
};

struct SummaryOffset {
  std::uint8_t group_opcode = 0;
  std::uint64_t group_start = 0;
  std::uint64_t group_length = 0;
};

/// CRC-32 (IEEE 802.3, as zlib's crc32), the checksum MCAP uses. `crc` continues a previous value.
std::uint32_t crc32(const void* data, std::size_t size, std::uint32_t crc = 0);

/// Compresses `in` (kNone: a copy). Throws std::runtime_error if the library fails.
std::vector<std::uint8_t> compress(Compression c, const std::uint8_t* in, std::size_t size, int level = 0);
/// Decompresses a chunk's records into exactly `uncompressed_size` bytes; throws
/// std::runtime_error naming what is wrong (unknown algorithm, corrupt data, size mismatch).
std::vector<std::uint8_t> decompress(const std::string& compression, const std::uint8_t* in, std::size_t size,
                                     std::uint64_t uncompressed_size);

}  // namespace pliant::bag
