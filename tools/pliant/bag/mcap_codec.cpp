#include "tools/pliant/bag/mcap_codec.hpp"

#include <fmt/format.h>

namespace pliant::bag::codec {

void Out::string_map(const StringMap& m) {
  Out body;
  for (const auto& [k, v] : m) body.str(k), body.str(v);
  bytes32(body.bytes());
}

void Out::u16_u64_map(const std::map<std::uint16_t, std::uint64_t>& m) {
  Out body;
  for (const auto& [k, v] : m) body.u16(k), body.u64(v);
  bytes32(body.bytes());
}

void In::fail(const std::string& what) const { throw McapError(base_ + pos_, record_, what); }

void In::need(std::uint64_t n, const char* what) {
  if (n > n_ - pos_) {
    fail(fmt::format("{} needs {} bytes, the record has {} left", what, n, n_ - pos_));
  }
}

std::uint64_t In::le(int n, const char* what) {
  need(static_cast<std::uint64_t>(n), what);
  std::uint64_t v = 0;
  for (int i = 0; i < n; ++i) v |= static_cast<std::uint64_t>(p_[pos_ + i]) << (8 * i);
  pos_ += static_cast<std::size_t>(n);
  return v;
}

std::string In::str(const char* what) {
  const std::uint32_t n = u32();
  need(n, what);
  std::string s(reinterpret_cast<const char*>(p_ + pos_), n);
  pos_ += n;
  return s;
}

Bytes In::bytes32(const char* what) {
  const std::uint32_t n = u32();
  need(n, what);
  Bytes b(p_ + pos_, p_ + pos_ + n);
  pos_ += n;
  return b;
}

const std::uint8_t* In::bytes64(const char* what, std::uint64_t& n) {
  n = u64();
  need(n, what);
  const auto* r = p_ + pos_;
  pos_ += static_cast<std::size_t>(n);
  return r;
}

StringMap In::string_map(const char* what) {
  const std::uint32_t n = u32();
  need(n, what);
  In body(p_ + pos_, n, base_ + pos_, record_);
  pos_ += n;
  StringMap m;
  while (body.left() > 0) {
    std::string k = body.str(what);
    m[k] = body.str(what);
  }
  return m;
}

std::map<std::uint16_t, std::uint64_t> In::u16_u64_map(const char* what) {
  const std::uint32_t n = u32();
  need(n, what);
  if (n % 10 != 0) fail(fmt::format("{}: {} bytes is no whole number of (uint16, uint64) entries", what, n));
  In body(p_ + pos_, n, base_ + pos_, record_);
  pos_ += n;
  std::map<std::uint16_t, std::uint64_t> m;
  while (body.left() > 0) {
    const std::uint16_t k = body.u16();
    m[k] = body.u64();
  }
  return m;
}

Bytes record(Opcode op, const Bytes& content) {
  Out o;
  o.u8(static_cast<std::uint8_t>(op));
  o.u64(content.size());
  o.raw(content.data(), content.size());
  return std::move(o.bytes());
}

Bytes encode(const Header& h) {
  Out o;
  o.str(h.profile), o.str(h.library);
  return record(Opcode::kHeader, o.bytes());
}

Bytes encode(const Footer& f) {
  Out o;
  o.u64(f.summary_start), o.u64(f.summary_offset_start), o.u32(f.summary_crc);
  return record(Opcode::kFooter, o.bytes());
}

Bytes encode(const Schema& s) {
  Out o;
  o.u16(s.id), o.str(s.name), o.str(s.encoding), o.bytes32(s.data);
  return record(Opcode::kSchema, o.bytes());
}

Bytes encode(const Channel& c) {
  Out o;
  o.u16(c.id), o.u16(c.schema_id), o.str(c.topic), o.str(c.message_encoding), o.string_map(c.metadata);
  return record(Opcode::kChannel, o.bytes());
}

Bytes encode_message(std::uint16_t channel, std::uint32_t sequence, std::uint64_t log_time, std::uint64_t publish_time,
                     const std::uint8_t* data, std::size_t size) {
  Out o;
  o.u8(static_cast<std::uint8_t>(Opcode::kMessage));
  o.u64(2 + 4 + 8 + 8 + size);
  o.u16(channel), o.u32(sequence), o.u64(log_time), o.u64(publish_time);
  o.raw(data, size);
  return std::move(o.bytes());
}

Bytes encode_chunk(std::uint64_t start, std::uint64_t end, std::uint64_t uncompressed_size, std::uint32_t crc,
                   const std::string& compression, const Bytes& records) {
  Out o;
  o.u8(static_cast<std::uint8_t>(Opcode::kChunk));
  o.u64(8 + 8 + 8 + 4 + 4 + compression.size() + 8 + records.size());
  o.u64(start), o.u64(end), o.u64(uncompressed_size), o.u32(crc), o.str(compression);
  o.bytes64(records.data(), records.size());
  return std::move(o.bytes());
}

Bytes encode_message_index(std::uint16_t channel, const std::vector<std::pair<std::uint64_t, std::uint64_t>>& entries) {
  Out o;
  o.u16(channel);
  o.u32(static_cast<std::uint32_t>(entries.size() * 16));
  for (const auto& [t, off] : entries) o.u64(t), o.u64(off);
  return record(Opcode::kMessageIndex, o.bytes());
}

Bytes encode(const ChunkIndex& c) {
  Out o;
  o.u64(c.message_start_time), o.u64(c.message_end_time), o.u64(c.chunk_start_offset), o.u64(c.chunk_length);
  o.u16_u64_map(c.message_index_offsets);
  o.u64(c.message_index_length), o.str(c.compression), o.u64(c.compressed_size), o.u64(c.uncompressed_size);
  return record(Opcode::kChunkIndex, o.bytes());
}

Bytes encode(const Attachment& a) {
  Out o;
  o.u64(a.log_time), o.u64(a.create_time), o.str(a.name), o.str(a.media_type);
  o.bytes64(a.data.data(), a.data.size());
  o.u32(crc32(o.bytes().data(), o.size()));
  return record(Opcode::kAttachment, o.bytes());
}

Bytes encode(const AttachmentIndex& a) {
  Out o;
  o.u64(a.offset), o.u64(a.length), o.u64(a.log_time), o.u64(a.create_time), o.u64(a.data_size);
  o.str(a.name), o.str(a.media_type);
  return record(Opcode::kAttachmentIndex, o.bytes());
}

Bytes encode(const Statistics& s) {
  Out o;
  o.u64(s.message_count), o.u16(s.schema_count), o.u32(s.channel_count), o.u32(s.attachment_count);
  o.u32(s.metadata_count), o.u32(s.chunk_count), o.u64(s.message_start_time), o.u64(s.message_end_time);
  o.u16_u64_map(s.channel_message_counts);
  return record(Opcode::kStatistics, o.bytes());
}

Bytes encode(const Metadata& m) {
  Out o;
  o.str(m.name), o.string_map(m.metadata);
  return record(Opcode::kMetadata, o.bytes());
}

Bytes encode(const MetadataIndex& m) {
  Out o;
  o.u64(m.offset), o.u64(m.length), o.str(m.name);
  return record(Opcode::kMetadataIndex, o.bytes());
}

Bytes encode(const SummaryOffset& s) {
  Out o;
  o.u8(s.group_opcode), o.u64(s.group_start), o.u64(s.group_length);
  return record(Opcode::kSummaryOffset, o.bytes());
}

Bytes encode_data_end(std::uint32_t crc) {
  Out o;
  o.u32(crc);
  return record(Opcode::kDataEnd, o.bytes());
}

Header decode_header(In& in) {
  Header h;
  h.profile = in.str("profile");
  h.library = in.str("library");
  return h;
}

Footer decode_footer(In& in) {
  Footer f;
  f.summary_start = in.u64();
  f.summary_offset_start = in.u64();
  f.summary_crc = in.u32();
  return f;
}

Schema decode_schema(In& in) {
  Schema s;
  s.id = in.u16();
  s.name = in.str("name");
  s.encoding = in.str("encoding");
  s.data = in.bytes32("data");
  if (s.id == 0) in.fail("schema id 0 is reserved");
  return s;
}

Channel decode_channel(In& in) {
  Channel c;
  c.id = in.u16();
  c.schema_id = in.u16();
  c.topic = in.str("topic");
  c.message_encoding = in.str("message_encoding");
  c.metadata = in.string_map("metadata");
  return c;
}

MessageView decode_message(In& in) {
  MessageView m;
  m.channel_id = in.u16();
  m.sequence = in.u32();
  m.log_time = in.u64();
  m.publish_time = in.u64();
  m.data = in.rest(m.size);
  return m;
}

ChunkIndex decode_chunk_index(In& in) {
  ChunkIndex c;
  c.message_start_time = in.u64();
  c.message_end_time = in.u64();
  c.chunk_start_offset = in.u64();
  c.chunk_length = in.u64();
  c.message_index_offsets = in.u16_u64_map("message_index_offsets");
  c.message_index_length = in.u64();
  c.compression = in.str("compression");
  c.compressed_size = in.u64();
  c.uncompressed_size = in.u64();
  return c;
}

Attachment decode_attachment(In& in, std::uint32_t& stored_crc, std::size_t& crc_covered) {
  Attachment a;
  a.log_time = in.u64();
  a.create_time = in.u64();
  a.name = in.str("name");
  a.media_type = in.str("media_type");
  std::uint64_t n = 0;
  const auto* d = in.bytes64("data", n);
  a.data.assign(d, d + n);
  crc_covered = in.pos();
  stored_crc = in.u32();
  return a;
}

AttachmentIndex decode_attachment_index(In& in) {
  AttachmentIndex a;
  a.offset = in.u64();
  a.length = in.u64();
  a.log_time = in.u64();
  a.create_time = in.u64();
  a.data_size = in.u64();
  a.name = in.str("name");
  a.media_type = in.str("media_type");
  return a;
}

Statistics decode_statistics(In& in) {
  Statistics s;
  s.message_count = in.u64();
  s.schema_count = in.u16();
  s.channel_count = in.u32();
  s.attachment_count = in.u32();
  s.metadata_count = in.u32();
  s.chunk_count = in.u32();
  s.message_start_time = in.u64();
  s.message_end_time = in.u64();
  s.channel_message_counts = in.u16_u64_map("channel_message_counts");
  return s;
}

Metadata decode_metadata(In& in) {
  Metadata m;
  m.name = in.str("name");
  m.metadata = in.string_map("metadata");
  return m;
}

MetadataIndex decode_metadata_index(In& in) {
  MetadataIndex m;
  m.offset = in.u64();
  m.length = in.u64();
  m.name = in.str("name");
  return m;
}

SummaryOffset decode_summary_offset(In& in) {
  SummaryOffset s;
  s.group_opcode = in.u8();
  s.group_start = in.u64();
  s.group_length = in.u64();
  return s;
}

}  // namespace pliant::bag::codec
