#include "tools/pliant/bag/mcap_reader.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <set>

#include <fmt/format.h>

#include "tools/pliant/bag/mcap_codec.hpp"
#include "tools/pliant/bag/mcap_writer.hpp"

namespace pliant::bag {

namespace {

constexpr std::uint64_t kRecordHead = 9;             // opcode + uint64 length
constexpr std::uint64_t kFooterRecord = 9 + 20;      // Footer: 3 fields
constexpr std::uint64_t kMagicSize = sizeof kMagic;

std::uint64_t le64(const std::uint8_t* p) {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(p[i]) << (8 * i);
  return v;
}

using Entries = std::vector<std::pair<std::uint64_t, std::uint64_t>>;

}  // namespace

/// Callbacks of walk(); `error` decides whether a checkable mismatch throws (default) or is
/// collected (check()).
struct McapReader::Visitor {
  virtual ~Visitor() = default;
  virtual void error(const McapError& e) { throw e; }
  virtual void schema(const Schema&, std::uint64_t /*offset*/) {}
  virtual void channel(const Channel&, std::uint64_t /*offset*/) {}
  /// `chunk`: the chunk's file offset, or 0 outside chunks; `offset`: in the file, or in the
  /// chunk's uncompressed records.
  virtual void message(const MessageView&, std::uint64_t /*offset*/, std::uint64_t /*chunk*/) {}
  virtual void chunk_begin(std::uint64_t /*offset*/, std::uint64_t /*length*/, const ChunkIndex&) {}
  virtual void chunk_end(std::uint64_t /*offset*/) {}
  virtual void message_index(std::uint16_t, const Entries&, std::uint64_t /*offset*/, std::uint64_t /*length*/) {}
  virtual void attachment(const Attachment&, std::uint64_t /*offset*/, std::uint64_t /*length*/) {}
  virtual void metadata(const Metadata&, std::uint64_t /*offset*/, std::uint64_t /*length*/) {}
  virtual void data_end(std::uint32_t /*crc*/, std::uint64_t /*offset*/) {}
  /// Whether to decompress chunks and visit their records.
  virtual bool wants_chunks() const { return true; }
};

McapReader::McapReader(const std::string& path, bool allow_unfinished) : path_(path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw std::runtime_error(fmt::format("cannot open {}: {}", path, std::strerror(errno)));
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    throw std::runtime_error(fmt::format("{} is not a regular file", path));
  }
  size_ = static_cast<std::uint64_t>(st.st_size);
  if (size_ > 0) {
    void* p = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE, fd, 0);
    if (p == MAP_FAILED) {
      ::close(fd);
      throw std::runtime_error(fmt::format("cannot map {}: {}", path, std::strerror(errno)));
    }
    data_ = static_cast<const std::uint8_t*>(p);
    ::madvise(p, size_, MADV_SEQUENTIAL);
  }
  ::close(fd);
  try {
    if (size_ < kMagicSize || std::memcmp(data_, kMagic, kMagicSize) != 0) {
      throw McapError(0, "magic", "not an MCAP file (no leading magic \\x89MCAP0\\r\\n)");
    }
    if (size_ < kMagicSize + kRecordHead || data_[kMagicSize] != static_cast<std::uint8_t>(Opcode::kHeader)) {
      throw McapError(kMagicSize, "Header", "the first record is not a Header");
    }
    const std::uint64_t hlen = le64(data_ + kMagicSize + 1);
    if (hlen > size_ - kMagicSize - kRecordHead) throw McapError(kMagicSize, "Header", "truncated");
    codec::In in(data_ + kMagicSize + kRecordHead, hlen, kMagicSize + kRecordHead, "Header");
    summary_.header = codec::decode_header(in);
    data_start_ = kMagicSize + kRecordHead + hlen;

    const bool has_footer =
        size_ >= data_start_ + kFooterRecord + kMagicSize &&
        std::memcmp(data_ + size_ - kMagicSize, kMagic, kMagicSize) == 0 &&
        data_[size_ - kMagicSize - kFooterRecord] == static_cast<std::uint8_t>(Opcode::kFooter) &&
        le64(data_ + size_ - kMagicSize - kFooterRecord + 1) == 20;
    if (has_footer) {
      read_summary();
    } else if (allow_unfinished) {
      scan_unfinished();
    } else {
      throw McapError(size_ >= kFooterRecord + kMagicSize ? size_ - kFooterRecord - kMagicSize : size_, "Footer",
                      "no Footer and closing magic: the file is unfinished or truncated (a recorder killed before "
                      "closing it?); `pliant bag check --recover` repairs it");
    }
  } catch (...) {
    if (data_) ::munmap(const_cast<std::uint8_t*>(data_), size_);
    data_ = nullptr;
    throw;
  }
}

McapReader::~McapReader() {
  if (data_) ::munmap(const_cast<std::uint8_t*>(data_), size_);
}

void McapReader::read_summary() {
  const std::uint64_t footer_off = size_ - kMagicSize - kFooterRecord;
  codec::In fin(data_ + footer_off + kRecordHead, 20, footer_off + kRecordHead, "Footer");
  const Footer footer = codec::decode_footer(fin);
  if (footer.summary_start != 0 && (footer.summary_start < data_start_ || footer.summary_start > footer_off)) {
    throw McapError(footer_off, "Footer", fmt::format("summary_start {} is outside the file's records [{}, {}]",
                                                      footer.summary_start, data_start_, footer_off));
  }
  if (footer.summary_offset_start != 0 &&
      (footer.summary_offset_start < std::max(footer.summary_start, data_start_) || footer.summary_offset_start > footer_off)) {
    throw McapError(footer_off, "Footer",
                    fmt::format("summary_offset_start {} is outside the summary [{}, {}]", footer.summary_offset_start,
                                footer.summary_start, footer_off));
  }
  if (footer.summary_start != 0 && footer.summary_crc != 0) {
    const std::uint32_t crc = crc32(data_ + footer.summary_start, footer_off + kRecordHead + 16 - footer.summary_start);
    if (crc != footer.summary_crc) {
      throw McapError(footer_off, "Footer",
                      fmt::format("summary CRC mismatch: stored {:08x}, computed {:08x}", footer.summary_crc, crc));
    }
  }
  summary_.footer = footer;
  data_end_ = footer.summary_start != 0 ? footer.summary_start
              : footer.summary_offset_start != 0 ? footer.summary_offset_start
                                                 : footer_off;
  if (footer.summary_start == 0) {
    scan_unfinished();  // no summary: learn schemas and channels from the data section
    return;
  }
  const std::uint64_t summary_end = footer.summary_offset_start != 0 ? footer.summary_offset_start : footer_off;
  std::uint64_t pos = footer.summary_start;
  while (pos < footer_off) {
    if (footer_off - pos < kRecordHead) throw McapError(pos, "file", "truncated record in the summary");
    const std::uint8_t op = data_[pos];
    const std::uint64_t len = le64(data_ + pos + 1);
    if (len > footer_off - pos - kRecordHead) {
      throw McapError(pos, opcode_name(op), fmt::format("length {} runs past the Footer at {}", len, footer_off));
    }
    codec::In in(data_ + pos + kRecordHead, len, pos + kRecordHead, opcode_name(op));
    const bool in_offsets = pos >= summary_end;
    if (in_offsets && op != static_cast<std::uint8_t>(Opcode::kSummaryOffset)) {
      throw McapError(pos, opcode_name(op), "only Summary Offset records may follow summary_offset_start");
    }
    switch (static_cast<Opcode>(op)) {
      case Opcode::kSchema: {
        auto s = codec::decode_schema(in);
        summary_.schemas[s.id] = std::move(s);
        break;
      }
      case Opcode::kChannel: {
        auto c = codec::decode_channel(in);
        summary_.channels[c.id] = std::move(c);
        break;
      }
      case Opcode::kStatistics:
        if (summary_.statistics) throw McapError(pos, "Statistics", "a second Statistics record");
        summary_.statistics = codec::decode_statistics(in);
        break;
      case Opcode::kChunkIndex: summary_.chunk_indexes.push_back(codec::decode_chunk_index(in)); break;
      case Opcode::kAttachmentIndex: summary_.attachment_indexes.push_back(codec::decode_attachment_index(in)); break;
      case Opcode::kMetadataIndex: summary_.metadata_indexes.push_back(codec::decode_metadata_index(in)); break;
      case Opcode::kSummaryOffset:
        if (!in_offsets) throw McapError(pos, "SummaryOffset", "before summary_offset_start");
        summary_.summary_offsets.push_back(codec::decode_summary_offset(in));
        break;
      default:
        if (op < 0x80) throw McapError(pos, opcode_name(op), "not allowed in the summary section");
        break;  // application extension: skipped
    }
    pos += kRecordHead + len;
  }
  for (const auto& [id, c] : summary_.channels) {
    if (c.schema_id != 0 && summary_.schemas.count(c.schema_id) == 0) {
      throw McapError(footer.summary_start, "Channel",
                      fmt::format("channel {} ('{}') refers to schema {}, which the summary lacks", id, c.topic, c.schema_id));
    }
  }
}

void McapReader::scan_unfinished() {
  // Schemas, channels and counts from the records themselves (chunks decompressed).
  struct Scan : Visitor {
    Summary& s;
    Statistics stats;
    explicit Scan(Summary& sum) : s(sum) {}
    void schema(const Schema& x, std::uint64_t) override { s.schemas[x.id] = x; }
    void channel(const Channel& x, std::uint64_t) override { s.channels[x.id] = x; }
    void message(const MessageView& m, std::uint64_t, std::uint64_t) override {
      if (stats.message_count == 0) stats.message_start_time = stats.message_end_time = m.log_time;
      stats.message_start_time = std::min(stats.message_start_time, m.log_time);
      stats.message_end_time = std::max(stats.message_end_time, m.log_time);
      ++stats.message_count;
      ++stats.channel_message_counts[m.channel_id];
    }
    void chunk_begin(std::uint64_t, std::uint64_t, const ChunkIndex&) override { ++stats.chunk_count; }
    void attachment(const Attachment&, std::uint64_t, std::uint64_t) override { ++stats.attachment_count; }
    void metadata(const Metadata&, std::uint64_t, std::uint64_t) override { ++stats.metadata_count; }
  } scan(summary_);
  if (data_end_ == 0) data_end_ = size_;
  tail_ = data_end_;
  walk(scan, /*tolerate_tail=*/!summary_.footer.has_value());
  scan.stats.schema_count = static_cast<std::uint16_t>(summary_.schemas.size());
  scan.stats.channel_count = static_cast<std::uint32_t>(summary_.channels.size());
  summary_.statistics = scan.stats;
}

void McapReader::walk(Visitor& v, bool tolerate_tail, std::uint64_t* tail) {
  const std::uint64_t limit = data_end_;
  std::uint64_t pos = data_start_;
  if (tail) *tail = limit;
  bool saw_data_end = false;
  auto torn = [&](std::uint64_t at, const std::string& record, const std::string& what) {
    if (tolerate_tail) {
      if (tail) *tail = at;
      tail_ = at;
      tail_problem_ = fmt::format("offset {}: {}: {}", at, record, what);
      return;
    }
    throw McapError(at, record, what);
  };
  while (pos < limit && !saw_data_end) {
    if (limit - pos < kRecordHead) return torn(pos, "file", fmt::format("{} bytes are left, a record needs 9", limit - pos));
    const std::uint8_t op = data_[pos];
    const std::uint64_t len = le64(data_ + pos + 1);
    const std::string name = opcode_name(op);
    if (len > limit - pos - kRecordHead) {
      return torn(pos, name, fmt::format("length {} runs past the end of the data at {}", len, limit));
    }
    const std::uint8_t* content = data_ + pos + kRecordHead;
    codec::In in(content, len, pos + kRecordHead, name);
    try {
      switch (static_cast<Opcode>(op)) {
        case Opcode::kSchema: v.schema(codec::decode_schema(in), pos); break;
        case Opcode::kChannel: v.channel(codec::decode_channel(in), pos); break;
        case Opcode::kMessage: v.message(codec::decode_message(in), pos, 0); break;
        case Opcode::kChunk: {
          ChunkIndex ci;
          ci.message_start_time = in.u64();
          ci.message_end_time = in.u64();
          ci.uncompressed_size = in.u64();
          const std::uint32_t ucrc = in.u32();
          ci.compression = in.str("compression");
          std::uint64_t csize = 0;
          const std::uint8_t* records = in.bytes64("records", csize);
          ci.compressed_size = csize;
          ci.chunk_start_offset = pos;
          ci.chunk_length = kRecordHead + len;
          v.chunk_begin(pos, kRecordHead + len, ci);
          if (!v.wants_chunks()) break;
          std::vector<std::uint8_t> plain;
          try {
            plain = decompress(ci.compression, records, csize, ci.uncompressed_size);
          } catch (const std::runtime_error& e) {
            v.error(McapError(pos, "Chunk", e.what()));
            v.chunk_end(pos);
            break;
          }
          if (ucrc != 0) {
            const std::uint32_t crc = crc32(plain.data(), plain.size());
            if (crc != ucrc) {
              v.error(McapError(pos, "Chunk", fmt::format("uncompressed CRC mismatch: stored {:08x}, computed {:08x}", ucrc, crc)));
              v.chunk_end(pos);
              break;
            }
          }
          std::uint64_t ip = 0;
          while (ip < plain.size()) {
            auto inner_fail = [&](const std::string& rec, const std::string& what) {
              v.error(McapError(pos, "Chunk", fmt::format("{} at uncompressed offset {}: {}", rec, ip, what)));
            };
            if (plain.size() - ip < kRecordHead) {
              inner_fail("record", "torn record header");
              break;
            }
            const std::uint8_t iop = plain[ip];
            const std::uint64_t ilen = le64(plain.data() + ip + 1);
            if (ilen > plain.size() - ip - kRecordHead) {
              inner_fail(opcode_name(iop), fmt::format("length {} runs past the chunk's records", ilen));
              break;
            }
            codec::In iin(plain.data() + ip + kRecordHead, ilen, 0, opcode_name(iop));
            try {
              switch (static_cast<Opcode>(iop)) {
                case Opcode::kSchema: v.schema(codec::decode_schema(iin), pos); break;
                case Opcode::kChannel: v.channel(codec::decode_channel(iin), pos); break;
                case Opcode::kMessage: v.message(codec::decode_message(iin), ip, pos); break;
                default:
                  if (iop < 0x80) inner_fail(opcode_name(iop), "not allowed inside a Chunk");
                  break;
              }
            } catch (const McapError& e) {
              if (e.record() == "Chunk") throw;
              inner_fail(e.record(), e.detail());
              break;
            }
            ip += kRecordHead + ilen;
          }
          v.chunk_end(pos);
          break;
        }
        case Opcode::kMessageIndex: {
          const std::uint16_t channel = in.u16();
          const std::uint32_t n = in.u32();
          if (n % 16 != 0 || n > in.left()) in.fail(fmt::format("records array of {} bytes is malformed", n));
          Entries entries;
          for (std::uint32_t i = 0; i < n / 16; ++i) {
            const std::uint64_t t = in.u64();
            entries.emplace_back(t, in.u64());
          }
          v.message_index(channel, entries, pos, kRecordHead + len);
          break;
        }
        case Opcode::kAttachment: {
          std::uint32_t stored = 0;
          std::size_t covered = 0;
          auto a = codec::decode_attachment(in, stored, covered);
          if (stored != 0) {
            const std::uint32_t crc = crc32(content, covered);
            if (crc != stored) {
              v.error(McapError(pos, "Attachment",
                                fmt::format("'{}': CRC mismatch: stored {:08x}, computed {:08x}", a.name, stored, crc)));
            }
          }
          v.attachment(a, pos, kRecordHead + len);
          break;
        }
        case Opcode::kMetadata: v.metadata(codec::decode_metadata(in), pos, kRecordHead + len); break;
        case Opcode::kDataEnd: {
          v.data_end(in.u32(), pos);
          saw_data_end = true;
          break;
        }
        case Opcode::kHeader:
        case Opcode::kFooter:
        case Opcode::kChunkIndex:
        case Opcode::kAttachmentIndex:
        case Opcode::kStatistics:
        case Opcode::kMetadataIndex:
        case Opcode::kSummaryOffset:
          throw McapError(pos, name, "not allowed in the data section");
        default:
          break;  // unknown or extension records are skipped (the spec's forward compatibility)
      }
    } catch (const McapError& e) {
      // A record cut short by a crash parses as garbage: in an unfinished file, a bad record
      // is where the file ends.
      if (tolerate_tail && e.offset() >= pos) return torn(pos, e.record(), e.detail());
      throw;
    }
    pos += kRecordHead + len;
  }
  if (summary_.footer && !saw_data_end) {
    v.error(McapError(limit, "DataEnd", "the data section does not end with a Data End record"));
  }
  if (saw_data_end && pos != limit && summary_.footer) {
    v.error(McapError(pos, "DataEnd", fmt::format("{} bytes follow the Data End record before the summary", limit - pos)));
  }
}

std::uint64_t McapReader::read_messages(const std::function<void(const Channel&, const MessageView&)>& on_message,
                                        const ReadOptions& options) {
  struct Read : Visitor {
    const std::function<void(const Channel&, const MessageView&)>& cb;
    const ReadOptions& opt;
    std::map<std::uint16_t, Channel> channels;
    std::map<std::uint16_t, bool> accepted;
    std::vector<MessageView> pending;  // the open chunk's messages
    bool in_chunk = false;
    std::uint64_t count = 0;
    Read(const std::function<void(const Channel&, const MessageView&)>& c, const ReadOptions& o) : cb(c), opt(o) {}
    void channel(const Channel& c, std::uint64_t) override {
      channels[c.id] = c;
      accepted[c.id] = !opt.channel_filter || opt.channel_filter(c);
    }
    void message(const MessageView& m, std::uint64_t offset, std::uint64_t chunk) override {
      auto it = accepted.find(m.channel_id);
      if (it == accepted.end()) {
        throw McapError(chunk ? chunk : offset, chunk ? "Chunk" : "Message",
                        fmt::format("message on channel {}, which no earlier Channel record defines", m.channel_id));
      }
      if (!it->second || m.log_time < opt.start_time || m.log_time > opt.end_time) return;
      if (in_chunk) {
        pending.push_back(m);
      } else {
        ++count;
        cb(channels[m.channel_id], m);
      }
    }
    void chunk_begin(std::uint64_t, std::uint64_t, const ChunkIndex& ci) override {
      in_chunk = true;
      pending.clear();
      skip_chunk = ci.message_end_time < opt.start_time || ci.message_start_time > opt.end_time;
    }
    bool wants_chunks() const override { return !skip_chunk; }
    void chunk_end(std::uint64_t) override {
      std::stable_sort(pending.begin(), pending.end(),
                       [](const MessageView& a, const MessageView& b) { return a.log_time < b.log_time; });
      for (const auto& m : pending) {
        ++count;
        cb(channels[m.channel_id], m);
      }
      pending.clear();
      in_chunk = false;
    }
    bool skip_chunk = false;
  } read(on_message, options);
  // Chunks outside the time range are skipped, with any Channel records in them: start from
  // the summary's channels (for an unfinished file, those its scan found).
  for (const auto& [id, c] : summary_.channels) read.channel(c, 0);
  walk(read, /*tolerate_tail=*/!finished());
  return read.count;
}

std::vector<Metadata> McapReader::metadata() {
  struct V : Visitor {
    std::vector<Metadata> out;
    bool wants_chunks() const override { return false; }
    void metadata(const Metadata& m, std::uint64_t, std::uint64_t) override { out.push_back(m); }
  } v;
  if (finished() && !summary_.metadata_indexes.empty()) {
    for (const auto& mi : summary_.metadata_indexes) {
      if (mi.offset < data_start_ || mi.length < kRecordHead || mi.offset + mi.length > data_end_ ||
          data_[mi.offset] != static_cast<std::uint8_t>(Opcode::kMetadata)) {
        throw McapError(mi.offset, "MetadataIndex", fmt::format("'{}' does not point at a Metadata record", mi.name));
      }
      codec::In in(data_ + mi.offset + kRecordHead, mi.length - kRecordHead, mi.offset + kRecordHead, "Metadata");
      v.out.push_back(codec::decode_metadata(in));
    }
    return v.out;
  }
  walk(v, !finished());
  return v.out;
}

std::vector<Attachment> McapReader::attachments() {
  struct V : Visitor {
    std::vector<Attachment> out;
    bool wants_chunks() const override { return false; }
    void attachment(const Attachment& a, std::uint64_t, std::uint64_t) override { out.push_back(a); }
  } v;
  walk(v, !finished());
  return v.out;
}

CheckReport McapReader::check() {
  CheckReport report;
  struct V : Visitor {
    CheckReport& r;
    const Summary& summary;
    std::map<std::uint16_t, Schema> schemas;
    std::map<std::uint16_t, Channel> channels;
    std::vector<ChunkIndex> chunks;          // as found
    std::map<std::uint16_t, Entries> chunk_messages;  // the open chunk's, per channel
    std::uint64_t last_chunk = 0, last_chunk_end = 0;
    std::map<std::uint16_t, std::pair<std::uint64_t, std::uint64_t>> indexes_after;  // channel -> offset,len
    std::vector<std::pair<std::uint64_t, std::uint64_t>> attachments, metadata_records;
    Statistics stats;
    bool saw_end = false;
    std::uint32_t data_crc = 0;
    std::uint64_t data_end_offset = 0;
    V(CheckReport& rep, const Summary& s) : r(rep), summary(s) {}
    void error(const McapError& e) override { r.errors.push_back(e.what()); }
    void schema(const Schema& s, std::uint64_t off) override {
      auto [it, fresh] = schemas.emplace(s.id, s);
      if (!fresh && !(it->second == s)) error(McapError(off, "Schema", fmt::format("schema {} redefined differently", s.id)));
    }
    void channel(const Channel& c, std::uint64_t off) override {
      if (c.schema_id != 0 && schemas.count(c.schema_id) == 0) {
        error(McapError(off, "Channel", fmt::format("channel {} refers to schema {} before it is defined", c.id, c.schema_id)));
      }
      auto [it, fresh] = channels.emplace(c.id, c);
      if (!fresh && !(it->second == c)) error(McapError(off, "Channel", fmt::format("channel {} redefined differently", c.id)));
    }
    void message(const MessageView& m, std::uint64_t off, std::uint64_t chunk) override {
      if (channels.count(m.channel_id) == 0) {
        error(McapError(chunk ? chunk : off, chunk ? "Chunk" : "Message",
                        fmt::format("message on undefined channel {}", m.channel_id)));
      }
      if (chunk) {
        chunk_messages[m.channel_id].emplace_back(m.log_time, off);
        if (m.log_time < chunks.back().message_start_time || m.log_time > chunks.back().message_end_time) {
          error(McapError(chunk, "Chunk", fmt::format("message log_time {} outside the chunk's [{}, {}]", m.log_time,
                                                      chunks.back().message_start_time, chunks.back().message_end_time)));
        }
      }
      if (stats.message_count == 0) stats.message_start_time = stats.message_end_time = m.log_time;
      stats.message_start_time = std::min(stats.message_start_time, m.log_time);
      stats.message_end_time = std::max(stats.message_end_time, m.log_time);
      ++stats.message_count;
      ++stats.channel_message_counts[m.channel_id];
      ++r.messages;
    }
    void finish_chunk_indexes() {
      // The message indexes that followed the last chunk must list exactly its messages.
      if (!last_chunk) return;
      for (const auto& [channel, entries] : chunk_messages) {
        if (indexes_after.count(channel) == 0) {
          error(McapError(last_chunk, "Chunk", fmt::format("no Message Index for channel {} after the chunk", channel)));
        }
      }
      auto& ci = chunks.back();
      for (const auto& [channel, ol] : indexes_after) ci.message_index_offsets[channel] = ol.first;
      ci.message_index_length = 0;
      for (const auto& [channel, ol] : indexes_after) ci.message_index_length += ol.second;
      indexes_after.clear();
      last_chunk = 0;
    }
    void chunk_begin(std::uint64_t off, std::uint64_t len, const ChunkIndex& ci) override {
      finish_chunk_indexes();
      chunks.push_back(ci);
      chunk_messages.clear();
      last_chunk = off;
      last_chunk_end = off + len;
      ++stats.chunk_count;
      ++r.chunks;
    }
    void message_index(std::uint16_t channel, const Entries& entries, std::uint64_t off, std::uint64_t len) override {
      if (!last_chunk) {
        error(McapError(off, "MessageIndex", "not after a chunk"));
        return;
      }
      indexes_after[channel] = {off, len};
      auto expected = chunk_messages[channel];
      if (entries != expected) {
        error(McapError(off, "MessageIndex",
                        fmt::format("channel {}: {} entries do not match the chunk's {} messages (time, offset)", channel,
                                    entries.size(), expected.size())));
      }
    }
    void attachment(const Attachment&, std::uint64_t off, std::uint64_t len) override {
      finish_chunk_indexes();
      attachments.emplace_back(off, len);
      ++stats.attachment_count;
      ++r.attachments;
    }
    void metadata(const Metadata&, std::uint64_t off, std::uint64_t len) override {
      finish_chunk_indexes();
      metadata_records.emplace_back(off, len);
      ++stats.metadata_count;
      ++r.metadata;
    }
    void data_end(std::uint32_t crc, std::uint64_t off) override {
      finish_chunk_indexes();
      saw_end = true;
      data_crc = crc;
      data_end_offset = off;
    }
  } v(report, summary_);

  try {
    walk(v, /*tolerate_tail=*/false);
  } catch (const McapError& e) {
    report.errors.push_back(e.what());
    return report;
  }
  v.finish_chunk_indexes();
  if (!finished()) {
    report.errors.push_back(McapError(size_, "Footer", "no Footer: the file is unfinished").what());
    return report;
  }
  if (v.saw_end && v.data_crc != 0) {
    const std::uint32_t crc = crc32(data_, v.data_end_offset);
    if (crc != v.data_crc) {
      report.errors.push_back(McapError(v.data_end_offset, "DataEnd",
                                        fmt::format("data section CRC mismatch: stored {:08x}, computed {:08x}", v.data_crc, crc))
                                  .what());
    }
  }
  const auto& s = summary_;
  const std::uint64_t summary_at = s.footer->summary_start;
  for (const auto& [id, sc] : s.schemas) {
    auto it = v.schemas.find(id);
    if (it == v.schemas.end() || !(it->second == sc)) {
      report.errors.push_back(McapError(summary_at, "Schema", fmt::format("summary schema {} differs from the data section's", id)).what());
    }
  }
  for (const auto& [id, ch] : s.channels) {
    auto it = v.channels.find(id);
    if (it == v.channels.end() || !(it->second == ch)) {
      report.errors.push_back(McapError(summary_at, "Channel", fmt::format("summary channel {} differs from the data section's", id)).what());
    }
  }
  if (!s.chunk_indexes.empty() || !v.chunks.empty()) {
    if (s.chunk_indexes.size() != v.chunks.size()) {
      report.errors.push_back(McapError(summary_at, "ChunkIndex", fmt::format("{} chunk indexes for {} chunks",
                                                                              s.chunk_indexes.size(), v.chunks.size())).what());
    } else {
      for (std::size_t i = 0; i < v.chunks.size(); ++i) {
        const auto& a = s.chunk_indexes[i];
        const auto& b = v.chunks[i];
        for (const auto& [channel, off] : a.message_index_offsets) {
          if (v.channels.count(channel) && s.channels.count(channel) == 0) {
            report.errors.push_back(McapError(summary_at, "ChunkIndex", fmt::format("channel {} is indexed but not in the summary", channel)).what());
          }
        }
        if (a.chunk_start_offset != b.chunk_start_offset || a.chunk_length != b.chunk_length ||
            a.message_start_time != b.message_start_time || a.message_end_time != b.message_end_time ||
            a.compression != b.compression || a.compressed_size != b.compressed_size ||
            a.uncompressed_size != b.uncompressed_size || a.message_index_offsets != b.message_index_offsets ||
            a.message_index_length != b.message_index_length) {
          report.errors.push_back(McapError(b.chunk_start_offset, "ChunkIndex",
                                            fmt::format("chunk index {} does not describe the chunk at {}", i, b.chunk_start_offset))
                                      .what());
        }
      }
    }
  }
  if (s.attachment_indexes.size() != v.attachments.size()) {
    report.errors.push_back(McapError(summary_at, "AttachmentIndex", fmt::format("{} attachment indexes for {} attachments",
                                                                                  s.attachment_indexes.size(), v.attachments.size())).what());
  } else {
    for (std::size_t i = 0; i < v.attachments.size(); ++i) {
      if (s.attachment_indexes[i].offset != v.attachments[i].first || s.attachment_indexes[i].length != v.attachments[i].second) {
        report.errors.push_back(McapError(v.attachments[i].first, "AttachmentIndex", "does not point at its Attachment").what());
      }
    }
  }
  if (s.metadata_indexes.size() != v.metadata_records.size()) {
    report.errors.push_back(McapError(summary_at, "MetadataIndex", fmt::format("{} metadata indexes for {} records",
                                                                                s.metadata_indexes.size(), v.metadata_records.size())).what());
  } else {
    for (std::size_t i = 0; i < v.metadata_records.size(); ++i) {
      if (s.metadata_indexes[i].offset != v.metadata_records[i].first || s.metadata_indexes[i].length != v.metadata_records[i].second) {
        report.errors.push_back(McapError(v.metadata_records[i].first, "MetadataIndex", "does not point at its Metadata").what());
      }
    }
  }
  if (s.statistics && s.footer->summary_start != 0) {
    const auto& a = *s.statistics;
    const auto& b = v.stats;
    auto mismatch = [&](const char* what, std::uint64_t stored, std::uint64_t counted) {
      if (stored != counted) {
        report.errors.push_back(McapError(summary_at, "Statistics", fmt::format("{}: stored {}, counted {}", what, stored, counted)).what());
      }
    };
    mismatch("message_count", a.message_count, b.message_count);
    mismatch("chunk_count", a.chunk_count, b.chunk_count);
    mismatch("attachment_count", a.attachment_count, b.attachment_count);
    mismatch("metadata_count", a.metadata_count, b.metadata_count);
    mismatch("schema_count", a.schema_count, v.schemas.size());
    mismatch("channel_count", a.channel_count, v.channels.size());
    mismatch("message_start_time", a.message_start_time, b.message_start_time);
    mismatch("message_end_time", a.message_end_time, b.message_end_time);
    if (!a.channel_message_counts.empty() && a.channel_message_counts != b.channel_message_counts) {
      report.errors.push_back(McapError(summary_at, "Statistics", "channel_message_counts differ from the messages").what());
    }
  }
  // Summary offsets: each group must cover exactly the records of its opcode.
  for (const auto& g : s.summary_offsets) {
    std::uint64_t p = g.group_start, end = g.group_start + g.group_length;
    bool ok = g.group_start >= s.footer->summary_start && end <= size_;
    while (ok && p < end) {
      if (end - p < kRecordHead || data_[p] != g.group_opcode) {
        ok = false;
        break;
      }
      p += kRecordHead + le64(data_ + p + 1);
    }
    if (!ok || p != end) {
      report.errors.push_back(McapError(g.group_start, "SummaryOffset",
                                        fmt::format("group {} does not cover whole {} records", opcode_name(g.group_opcode),
                                                    opcode_name(g.group_opcode))).what());
    }
  }
  report.indexed = s.footer->summary_start != 0 && (v.chunks.empty() || !s.chunk_indexes.empty());
  return report;
}

RecoverReport recover(const std::string& in_path, const std::string& out_path, Compression compression) {
  if (in_path == out_path) throw std::invalid_argument("recover: input and output must differ");
  McapReader in(in_path, /*allow_unfinished=*/true);
  RecoverReport report;
  WriterOptions wo;
  wo.profile = in.summary().header.profile;
  wo.library = in.summary().header.library.empty() ? "pliant (recovered)" : in.summary().header.library + " (recovered)";
  wo.compression = compression;
  McapWriter out(out_path, wo);
  std::map<std::uint16_t, std::uint16_t> schema_map, channel_map;
  for (const auto& [id, s] : in.summary().schemas) schema_map[id] = out.add_schema(s.name, s.encoding, s.data);
  for (const auto& [id, c] : in.summary().channels) {
    const std::uint16_t sid = c.schema_id == 0 ? 0 : schema_map.at(c.schema_id);
    channel_map[id] = out.add_channel(sid, c.topic, c.message_encoding, c.metadata);
  }
  for (const auto& m : in.metadata()) out.write_metadata(m);
  for (const auto& a : in.attachments()) out.write_attachment(a);
  report.messages = in.read_messages([&](const Channel& c, const MessageView& m) {
    out.write(channel_map.at(c.id), m.sequence, m.log_time, m.publish_time, m.data, m.size);
  });
  report.chunks = in.summary().statistics ? in.summary().statistics->chunk_count : 0;
  out.close();
  report.bytes_kept = in.readable_bytes();
  report.bytes_dropped = in.size() - in.readable_bytes();
  report.tail_problem = in.tail_problem();
  return report;
}

}  // namespace pliant::bag
