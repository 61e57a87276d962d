#include "tools/pliant/bag/mcap_writer.hpp"

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include <fmt/format.h>

#include "tools/pliant/bag/mcap_codec.hpp"

namespace pliant::bag {

void WriterOptions::validate() const {
  if (chunked && chunk_size == 0) throw std::invalid_argument("chunk_size must be > 0");
  if (compression_level < 0 || compression_level > 19) throw std::invalid_argument("compression_level must be in [0, 19]");
}

McapWriter::McapWriter(const std::string& path, WriterOptions options) : path_(path), options_(std::move(options)) {
  options_.validate();
  file_ = std::fopen(path.c_str(), "wb");
  if (!file_) throw std::runtime_error(fmt::format("cannot create {}: {}", path, std::strerror(errno)));
  // Large samples (camera frames) pass straight through; small records coalesce.
  std::setvbuf(file_, nullptr, _IOFBF, 1 << 20);
  put(kMagic, sizeof kMagic);
  put_record(codec::encode(Header{options_.profile, options_.library}));
}

McapWriter::~McapWriter() {
  try {
    close();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "pliant bag: %s: %s\n", path_.c_str(), e.what());
  }
}

void McapWriter::put(const void* data, std::size_t size) {
  if (size == 0) return;
  if (std::fwrite(data, 1, size, file_) != size) {
    throw std::runtime_error(fmt::format("cannot write {}: {}", path_, std::strerror(errno)));
  }
  if (in_data_) data_crc_ = crc32(data, size, data_crc_);
  offset_ += size;
}

void McapWriter::put_record(const std::vector<std::uint8_t>& rec) { put(rec.data(), rec.size()); }

void McapWriter::emit(std::vector<std::uint8_t> rec) {
  if (options_.chunked) {
    chunk_.insert(chunk_.end(), rec.begin(), rec.end());
  } else {
    put_record(rec);
  }
}

std::uint16_t McapWriter::add_schema(const std::string& name, const std::string& encoding,
                                     const std::vector<std::uint8_t>& data) {
  if (closed_) throw std::logic_error("add_schema after close");
  for (const auto& s : schemas_) {
    if (s.name == name && s.encoding == encoding && s.data == data) return s.id;
  }
  if (schemas_.size() >= 65535) throw std::runtime_error("more than 65535 schemas");
  Schema s{static_cast<std::uint16_t>(schemas_.size() + 1), name, encoding, data};
  emit(codec::encode(s));
  schemas_.push_back(std::move(s));
  return schemas_.back().id;
}

std::uint16_t McapWriter::add_channel(std::uint16_t schema_id, const std::string& topic,
                                      const std::string& message_encoding, const StringMap& metadata) {
  if (closed_) throw std::logic_error("add_channel after close");
  if (schema_id > schemas_.size()) throw std::invalid_argument(fmt::format("unknown schema id {}", schema_id));
  if (channels_.size() >= 65535) throw std::runtime_error("more than 65535 channels");
  Channel c{static_cast<std::uint16_t>(channels_.size()), schema_id, topic, message_encoding, metadata};
  emit(codec::encode(c));
  channels_.push_back(std::move(c));
  return channels_.back().id;
}

void McapWriter::write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time,
                       std::uint64_t publish_time, const std::uint8_t* data, std::size_t size) {
  if (closed_) throw std::logic_error("write after close");
  if (channel_id >= channels_.size()) throw std::invalid_argument(fmt::format("unknown channel id {}", channel_id));
  // The record's head (opcode, length, channel, sequence, times), then the payload: copied
  // once into the open chunk, or not at all when unchunked (camera frames are 8 MB).
  codec::Out head;
  head.u8(static_cast<std::uint8_t>(Opcode::kMessage));
  head.u64(2 + 4 + 8 + 8 + size);
  head.u16(channel_id), head.u32(sequence), head.u64(log_time), head.u64(publish_time);
  if (options_.chunked) {
    if (!chunk_has_messages_) {
      chunk_start_ = chunk_end_ = log_time;
      chunk_has_messages_ = true;
    }
    chunk_start_ = std::min(chunk_start_, log_time);
    chunk_end_ = std::max(chunk_end_, log_time);
    chunk_index_[channel_id].emplace_back(log_time, chunk_.size());
    chunk_.insert(chunk_.end(), head.bytes().begin(), head.bytes().end());
    chunk_.insert(chunk_.end(), data, data + size);
  } else {
    put(head.bytes().data(), head.size());
    put(data, size);
  }
  if (stats_.message_count == 0) stats_.message_start_time = stats_.message_end_time = log_time;
  stats_.message_start_time = std::min(stats_.message_start_time, log_time);
  stats_.message_end_time = std::max(stats_.message_end_time, log_time);
  ++stats_.message_count;
  ++stats_.channel_message_counts[channel_id];
  message_bytes_ += size;
  if (options_.chunked && chunk_.size() >= options_.chunk_size) close_chunk();
}

void McapWriter::close_chunk() {
  if (chunk_.empty()) return;
  if (!chunk_has_messages_) {
    // Only Schema/Channel records (a flush before a new topic's first message): straight into
    // the data section, not a Chunk without messages, whose message times (0) would make the
    // file start in 1970 for viewers that take the span from the chunk index (Foxglove's
    // McapIndexedIterableSource does).
    put(chunk_.data(), chunk_.size());
    chunk_.clear();
    chunk_index_.clear();
    return;
  }
  const std::uint32_t crc = crc32(chunk_.data(), chunk_.size());
  std::vector<std::uint8_t> compressed;
  if (options_.compression != Compression::kNone) {
    compressed = compress(options_.compression, chunk_.data(), chunk_.size(), options_.compression_level);
  }
  const std::vector<std::uint8_t>& records = options_.compression == Compression::kNone ? chunk_ : compressed;
  ChunkIndex index;
  index.message_start_time = chunk_start_;
  index.message_end_time = chunk_end_;
  index.chunk_start_offset = offset_;
  index.compression = compression_name(options_.compression);
  index.compressed_size = records.size();
  index.uncompressed_size = chunk_.size();
  // The Chunk record's head, then its records straight from the buffer (no copy).
  codec::Out head;
  head.u8(static_cast<std::uint8_t>(Opcode::kChunk));
  head.u64(8 + 8 + 8 + 4 + 4 + index.compression.size() + 8 + records.size());
  head.u64(index.message_start_time), head.u64(index.message_end_time), head.u64(chunk_.size()), head.u32(crc);
  head.str(index.compression);
  head.u64(records.size());
  put(head.bytes().data(), head.size());
  put(records.data(), records.size());
  index.chunk_length = offset_ - index.chunk_start_offset;
  const std::uint64_t indexes_start = offset_;
  for (const auto& [channel, entries] : chunk_index_) {
    index.message_index_offsets[channel] = offset_;
    put_record(codec::encode_message_index(channel, entries));
  }
  index.message_index_length = offset_ - indexes_start;
  chunk_indexes_.push_back(std::move(index));
  ++stats_.chunk_count;
  chunk_.clear();
  chunk_index_.clear();
  chunk_has_messages_ = false;
}

void McapWriter::write_attachment(const Attachment& a) {
  if (closed_) throw std::logic_error("write_attachment after close");
  AttachmentIndex index{offset_, 0, a.log_time, a.create_time, a.data.size(), a.name, a.media_type};
  put_record(codec::encode(a));
  index.length = offset_ - index.offset;
  attachment_indexes_.push_back(std::move(index));
  ++stats_.attachment_count;
}

void McapWriter::write_metadata(const Metadata& m) {
  if (closed_) throw std::logic_error("write_metadata after close");
  MetadataIndex index{offset_, 0, m.name};
  put_record(codec::encode(m));
  index.length = offset_ - index.offset;
  metadata_indexes_.push_back(std::move(index));
  ++stats_.metadata_count;
}

void McapWriter::flush() {
  if (closed_) return;
  close_chunk();
  if (std::fflush(file_) != 0) throw std::runtime_error(fmt::format("cannot write {}: {}", path_, std::strerror(errno)));
}

void McapWriter::close() {
  if (closed_) return;
  closed_ = true;
  struct Closer {
    std::FILE*& f;
    ~Closer() {
      if (f) std::fclose(f);
      f = nullptr;
    }
  } closer{file_};
  close_chunk();
  put_record(codec::encode_data_end(data_crc_));
  in_data_ = false;

  // The summary, grouped by opcode, each group's extent kept for the Summary Offsets.
  const std::uint64_t summary_start = offset_;
  std::vector<SummaryOffset> groups;
  auto group = [&](Opcode op, auto&& body) {
    const std::uint64_t start = offset_;
    body();
    if (offset_ > start) groups.push_back({static_cast<std::uint8_t>(op), start, offset_ - start});
  };
  // The CRC covers summary, offsets and the footer's first fields.
  std::uint32_t summary_crc = 0;
  auto put_summary = [&](const std::vector<std::uint8_t>& rec) {
    summary_crc = crc32(rec.data(), rec.size(), summary_crc);
    put_record(rec);
  };
  group(Opcode::kSchema, [&] {
    for (const auto& s : schemas_) put_summary(codec::encode(s));
  });
  group(Opcode::kChannel, [&] {
    for (const auto& c : channels_) put_summary(codec::encode(c));
  });
  stats_.schema_count = static_cast<std::uint16_t>(schemas_.size());
  stats_.channel_count = static_cast<std::uint32_t>(channels_.size());
  group(Opcode::kStatistics, [&] { put_summary(codec::encode(stats_)); });
  group(Opcode::kChunkIndex, [&] {
    for (const auto& c : chunk_indexes_) put_summary(codec::encode(c));
  });
  group(Opcode::kAttachmentIndex, [&] {
    for (const auto& a : attachment_indexes_) put_summary(codec::encode(a));
  });
  group(Opcode::kMetadataIndex, [&] {
    for (const auto& m : metadata_indexes_) put_summary(codec::encode(m));
  });
  const std::uint64_t offsets_start = offset_;
  for (const auto& g : groups) put_summary(codec::encode(g));

  Footer footer{summary_start, offsets_start, 0};
  auto footer_rec = codec::encode(footer);
  // The CRC runs through summary_offset_start: the footer record less its last 4 bytes.
  footer.summary_crc = crc32(footer_rec.data(), footer_rec.size() - 4, summary_crc);
  footer_rec = codec::encode(footer);
  put_record(footer_rec);
  put(kMagic, sizeof kMagic);
  if (std::fflush(file_) != 0) throw std::runtime_error(fmt::format("cannot write {}: {}", path_, std::strerror(errno)));
}

}  // namespace pliant::bag
