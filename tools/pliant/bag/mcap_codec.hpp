#pragma once
// Serialization of MCAP records (the spec's "Serialization" section): encode_* build a whole
// record (opcode, uint64 length, content); decode_* parse a record's content and throw
// McapError naming the offset and the record when it is short or inconsistent. Used by
// McapWriter/McapReader, and by tests that craft files.

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "tools/pliant/bag/mcap_format.hpp"

namespace pliant::bag::codec {

using Bytes = std::vector<std::uint8_t>;

class Out {
 public:
  void u8(std::uint8_t v) { b_.push_back(v); }
  void u16(std::uint16_t v) { le(v, 2); }
  void u32(std::uint32_t v) { le(v, 4); }
  void u64(std::uint64_t v) { le(v, 8); }
  void raw(const void* p, std::size_t n) {
    const auto* c = static_cast<const std::uint8_t*>(p);
    b_.insert(b_.end(), c, c + n);
  }
  void str(const std::string& s) { u32(static_cast<std::uint32_t>(s.size())), raw(s.data(), s.size()); }
  void bytes32(const Bytes& d) { u32(static_cast<std::uint32_t>(d.size())), raw(d.data(), d.size()); }
  void bytes64(const std::uint8_t* d, std::size_t n) { u64(n), raw(d, n); }
  void string_map(const StringMap& m);
  void u16_u64_map(const std::map<std::uint16_t, std::uint64_t>& m);
  Bytes& bytes() { return b_; }
  std::size_t size() const { return b_.size(); }

 private:
  void le(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) b_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  Bytes b_;
};

/// Reads a record's content; every read is bounds-checked.
class In {
 public:
  /// `base`: the content's file offset (for messages); `record`: its name.
  In(const std::uint8_t* p, std::size_t n, std::uint64_t base, std::string record)
      : p_(p), n_(n), base_(base), record_(std::move(record)) {}
  std::uint8_t u8() { return static_cast<std::uint8_t>(le(1, "uint8")); }
  std::uint16_t u16() { return static_cast<std::uint16_t>(le(2, "uint16")); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(le(4, "uint32")); }
  std::uint64_t u64() { return le(8, "uint64"); }
  std::string str(const char* what);
  Bytes bytes32(const char* what);
  /// A uint64-prefixed byte field: returns a pointer into the buffer.
  const std::uint8_t* bytes64(const char* what, std::uint64_t& n);
  StringMap string_map(const char* what);
  std::map<std::uint16_t, std::uint64_t> u16_u64_map(const char* what);
  const std::uint8_t* rest(std::size_t& n) {
    n = n_ - pos_;
    const auto* r = p_ + pos_;
    pos_ = n_;
    return r;
  }
  std::size_t pos() const { return pos_; }
  std::size_t left() const { return n_ - pos_; }
  [[noreturn]] void fail(const std::string& what) const;

 private:
  std::uint64_t le(int n, const char* what);
  void need(std::uint64_t n, const char* what);
  const std::uint8_t* p_;
  std::size_t n_;
  std::size_t pos_ = 0;
  std::uint64_t base_;
  std::string record_;
};

/// A record: opcode, uint64 length, `content`.
Bytes record(Opcode op, const Bytes& content);

Bytes encode(const Header& h);
Bytes encode(const Footer& f);
Bytes encode(const Schema& s);
Bytes encode(const Channel& c);
Bytes encode_message(std::uint16_t channel, std::uint32_t sequence, std::uint64_t log_time, std::uint64_t publish_time,
                     const std::uint8_t* data, std::size_t size);
/// A Chunk record around already-compressed `records`.
Bytes encode_chunk(std::uint64_t start, std::uint64_t end, std::uint64_t uncompressed_size, std::uint32_t crc,
                   const std::string& compression, const Bytes& records);
Bytes encode_message_index(std::uint16_t channel, const std::vector<std::pair<std::uint64_t, std::uint64_t>>& entries);
Bytes encode(const ChunkIndex& c);
/// The Attachment record, its CRC computed over the preceding fields.
Bytes encode(const Attachment& a);
Bytes encode(const AttachmentIndex& a);
Bytes encode(const Statistics& s);
Bytes encode(const Metadata& m);
Bytes encode(const MetadataIndex& m);
Bytes encode(const SummaryOffset& s);
Bytes encode_data_end(std::uint32_t crc);

Header decode_header(In& in);
Footer decode_footer(In& in);
Schema decode_schema(In& in);
Channel decode_channel(In& in);
MessageView decode_message(In& in);
ChunkIndex decode_chunk_index(In& in);
Attachment decode_attachment(In& in, std::uint32_t& stored_crc, std::size_t& crc_covered);
AttachmentIndex decode_attachment_index(In& in);
Statistics decode_statistics(In& in);
Metadata decode_metadata(In& in);
MetadataIndex decode_metadata_index(In& in);
SummaryOffset decode_summary_offset(In& in);

}  // namespace pliant::bag::codec
