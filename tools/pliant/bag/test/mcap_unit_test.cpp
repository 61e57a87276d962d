// MCAP writer/reader: round trip of every record kind (chunked and unchunked, each
// compression), CRCs and indexes verified, crafted corrupt, truncated and foreign files
// refused naming the offset and the record, recovery of an unfinished file.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "tools/pliant/bag/mcap_codec.hpp"
#include "tools/pliant/bag/mcap_reader.hpp"
#include "tools/pliant/bag/mcap_writer.hpp"
#include "tools/pliant/bag/split_writer.hpp"

namespace pliant::bag {
namespace {

using Bytes = std::vector<std::uint8_t>;

std::string temp_path(const std::string& name) {
  return "/tmp/pliant_mcap_unit_" + std::to_string(::getpid()) + "_" + name + ".mcap";
}

Bytes read_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(f), {});
}

void write_file(const std::string& path, const Bytes& b) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

struct Msg {
  std::uint16_t channel;
  std::uint32_t seq;
  std::uint64_t log, pub;
  Bytes data;
  bool operator==(const Msg& o) const {
    return channel == o.channel && seq == o.seq && log == o.log && pub == o.pub && data == o.data;
  }
};

Bytes payload(std::size_t n, std::uint32_t seed) {
  Bytes b(n);
  std::mt19937 rng(seed);
  // Half random, half repetitive: compressors get something to do either way.
  for (std::size_t i = 0; i < n; ++i) b[i] = i < n / 2 ? static_cast<std::uint8_t>(rng()) : static_cast<std::uint8_t>(i / 7);
  return b;
}

struct Fixture {
  std::vector<Msg> messages;
  Metadata meta{"pliant.record", {{"lost./a", "3"}, {"domain", "180"}}};
  Attachment att{5, 4, "notes.txt", "text/plain", {'h', 'i', '\n'}};
};

/// Writes three channels (one without schema), two schemas, messages of sizes 0..100 KB,
/// one attachment and one metadata record.
Fixture write_sample(const std::string& path, WriterOptions options) {
  Fixture fx;
  McapWriter w(path, options);
  const auto s1 = w.add_schema("pliant::common::Header", "omgidl", {'s', 't', 'r', 'u', 'c', 't'});
  const auto s2 = w.add_schema("pliant::sensing::Image", "omgidl", payload(300, 1));
  EXPECT_EQ(w.add_schema("pliant::common::Header", "omgidl", {'s', 't', 'r', 'u', 'c', 't'}), s1);
  const auto c0 = w.add_channel(s1, "/a", "cdr", {{"reliability", "reliable"}, {"durability", "transient_local"}});
  const auto c1 = w.add_channel(s2, "/camera", "cdr");
  const auto c2 = w.add_channel(0, "/raw", "x-bytes");
  w.write_metadata(fx.meta);
  std::uint64_t t = 1'000'000'000;
  for (std::uint32_t i = 0; i < 60; ++i) {
    const std::uint16_t ch = i % 3 == 0 ? c0 : i % 3 == 1 ? c1 : c2;
    const std::size_t n = ch == c1 ? 20'000 + 1000 * i : i;  // 0-byte messages too
    fx.messages.push_back({ch, i, t, t - 500, payload(n, i)});
    t += 1'000'000;
  }
  for (const auto& m : fx.messages) {
    if (m.seq == 30) w.write_attachment(fx.att);  // between chunks, while one is open
    w.write(m.channel, m.seq, m.log, m.pub, m.data.data(), m.data.size());
  }
  w.close();
  return fx;
}

std::vector<Msg> read_all(McapReader& r, const ReadOptions& o = {}) {
  std::vector<Msg> out;
  r.read_messages([&](const Channel& c, const MessageView& m) {
    EXPECT_EQ(c.id, m.channel_id);
    out.push_back({m.channel_id, m.sequence, m.log_time, m.publish_time, Bytes(m.data, m.data + m.size)});
  }, o);
  return out;
}

struct Variant {
  const char* name;
  bool chunked;
  Compression compression;
};

class RoundTrip : public ::testing::TestWithParam<Variant> {};

TEST_P(RoundTrip, EveryRecordKindComesBackAndChecks) {
  const auto v = GetParam();
  const auto path = temp_path(std::string("rt_") + v.name);
  WriterOptions o;
  o.chunked = v.chunked;
  o.compression = v.compression;
  o.chunk_size = 64 * 1024;  // several chunks
  const Fixture fx = write_sample(path, o);

  McapReader r(path);
  ASSERT_TRUE(r.finished());
  const auto& s = r.summary();
  EXPECT_EQ(s.header.library, "pliant");
  ASSERT_EQ(s.schemas.size(), 2u);
  EXPECT_EQ(s.schemas.at(1).name, "pliant::common::Header");
  EXPECT_EQ(s.schemas.at(2).data, payload(300, 1));
  ASSERT_EQ(s.channels.size(), 3u);
  EXPECT_EQ(s.channels.at(0).metadata.at("durability"), "transient_local");
  EXPECT_EQ(s.channels.at(2).schema_id, 0);
  ASSERT_TRUE(s.statistics);
  EXPECT_EQ(s.statistics->message_count, 60u);
  EXPECT_EQ(s.statistics->channel_message_counts.at(1), 20u);
  EXPECT_EQ(s.statistics->attachment_count, 1u);
  EXPECT_EQ(s.statistics->metadata_count, 1u);
  EXPECT_EQ(s.statistics->message_start_time, 1'000'000'000u);
  EXPECT_EQ(s.statistics->message_end_time, 1'059'000'000u);
  if (v.chunked) {
    EXPECT_GT(s.chunk_indexes.size(), 3u);
    EXPECT_EQ(s.chunk_indexes.front().compression, compression_name(v.compression));
  } else {
    EXPECT_TRUE(s.chunk_indexes.empty());
  }
  EXPECT_EQ(read_all(r), fx.messages);
  const auto meta = r.metadata();
  ASSERT_EQ(meta.size(), 1u);
  EXPECT_EQ(meta[0].metadata, fx.meta.metadata);
  const auto att = r.attachments();
  ASSERT_EQ(att.size(), 1u);
  EXPECT_EQ(att[0].data, fx.att.data);
  EXPECT_EQ(att[0].name, "notes.txt");

  const auto report = r.check();
  EXPECT_TRUE(report.ok()) << (report.errors.empty() ? "" : report.errors.front());
  EXPECT_EQ(report.messages, 60u);
  EXPECT_EQ(report.indexed, true);

  // Time and channel filters.
  ReadOptions ro;
  ro.start_time = 1'010'000'000;
  ro.end_time = 1'019'000'000;
  ro.channel_filter = [](const Channel& c) { return c.topic == "/a"; };
  const auto some = read_all(r, ro);
  ASSERT_EQ(some.size(), 3u);  // i = 12, 15, 18
  EXPECT_EQ(some[0].seq, 12u);
  std::remove(path.c_str());
}

INSTANTIATE_TEST_SUITE_P(Variants, RoundTrip,
                         ::testing::Values(Variant{"zstd", true, Compression::kZstd}, Variant{"lz4", true, Compression::kLz4},
                                           Variant{"none", true, Compression::kNone},
                                           Variant{"unchunked", false, Compression::kNone}),
                         [](const auto& info) { return std::string(info.param.name); });

TEST(Mcap, EmptyFileIsValid) {
  const auto path = temp_path("empty");
  { McapWriter w(path); }  // destructor closes
  McapReader r(path);
  EXPECT_TRUE(r.finished());
  EXPECT_EQ(r.summary().statistics->message_count, 0u);
  EXPECT_TRUE(r.check().ok());
  EXPECT_EQ(read_all(r).size(), 0u);
  std::remove(path.c_str());
}

TEST(Mcap, ChunkMessagesComeInLogTimeOrder) {
  const auto path = temp_path("order");
  {
    McapWriter w(path);
    const auto c = w.add_channel(0, "/t", "x");
    const std::uint8_t b = 0;
    for (std::uint64_t t : {30u, 10u, 20u}) w.write(c, static_cast<std::uint32_t>(t), t, t, &b, 1);
  }
  McapReader r(path);
  const auto m = read_all(r);
  ASSERT_EQ(m.size(), 3u);
  EXPECT_EQ(m[0].log, 10u);
  EXPECT_EQ(m[2].log, 30u);
  EXPECT_TRUE(r.check().ok());
  std::remove(path.c_str());
}

// The position of the first record with opcode `op` (top level) at or after `from`.
std::size_t find_record(const Bytes& f, Opcode op, std::size_t from = 8) {
  std::size_t p = from;
  while (p + 9 <= f.size()) {
    std::uint64_t len = 0;
    for (int i = 0; i < 8; ++i) len |= static_cast<std::uint64_t>(f[p + 1 + i]) << (8 * i);
    if (f[p] == static_cast<std::uint8_t>(op)) return p;
    p += 9 + len;
  }
  return std::string::npos;
}

std::string first_error(McapReader& r) {
  const auto rep = r.check();
  return rep.errors.empty() ? std::string() : rep.errors.front();
}

TEST(McapCorrupt, FlippedChunkByteFailsItsCrcNamingTheChunk) {
  for (auto c : {Compression::kNone, Compression::kLz4, Compression::kZstd}) {
    const auto path = temp_path("crc_chunk");
    WriterOptions o;
    o.compression = c;
    write_sample(path, o);
    auto f = read_file(path);
    const std::size_t chunk = find_record(f, Opcode::kChunk);
    ASSERT_NE(chunk, std::string::npos);
    f[chunk + 9 + 8 + 8 + 8 + 4 + 4 + static_cast<std::size_t>(compression_name(c).size()) + 8 + 100] ^= 0x40;
    write_file(path, f);
    McapReader r(path);  // the summary is intact: opening works
    const auto err = first_error(r);
    EXPECT_NE(err.find("offset " + std::to_string(chunk) + ": Chunk:"), std::string::npos) << err;
    try {
      read_all(r);
      ADD_FAILURE() << "read_messages accepted a corrupt chunk";
    } catch (const McapError& e) {
      EXPECT_EQ(e.offset(), chunk);
      EXPECT_EQ(e.record(), "Chunk");
    }
    std::remove(path.c_str());
  }
}

TEST(McapCorrupt, FlippedUnchunkedPayloadFailsTheDataSectionCrc) {
  const auto path = temp_path("crc_data");
  WriterOptions o;
  o.chunked = false;
  write_sample(path, o);
  auto f = read_file(path);
  const std::size_t msg = find_record(f, Opcode::kMessage);  // empty payload
  const std::size_t msg2 = find_record(f, Opcode::kMessage, msg + 1);
  f[msg2 + 9 + 22 + 0] ^= 1;
  write_file(path, f);
  McapReader r(path);
  const auto err = first_error(r);
  EXPECT_NE(err.find(": DataEnd: data section CRC mismatch"), std::string::npos) << err;
  std::remove(path.c_str());
}

TEST(McapCorrupt, FlippedSummaryByteIsRefusedAtOpen) {
  const auto path = temp_path("crc_summary");
  write_sample(path, {});
  auto f = read_file(path);
  const std::size_t stats = find_record(f, Opcode::kStatistics, find_record(f, Opcode::kDataEnd));
  ASSERT_NE(stats, std::string::npos);
  f[stats + 9] ^= 0x01;  // message_count
  write_file(path, f);
  try {
    McapReader r(path);
    ADD_FAILURE() << "opened";
  } catch (const McapError& e) {
    EXPECT_EQ(e.record(), "Footer");
    EXPECT_EQ(e.offset(), f.size() - 8 - 29);
    EXPECT_NE(std::string(e.what()).find("summary CRC mismatch"), std::string::npos);
  }
  std::remove(path.c_str());
}

TEST(McapCorrupt, WrongMessageIndexAndStatisticsAreFoundByCheck) {
  // A file crafted with the codec: one chunk with two messages, a message index that lists
  // one, a chunk index and statistics that are right otherwise. No CRCs (0 = not checked).
  using namespace codec;
  Bytes f(kMagic, kMagic + 8);
  auto add = [&](const Bytes& rec) { f.insert(f.end(), rec.begin(), rec.end()); };
  add(encode(Header{"", "crafted"}));
  Bytes records;
  auto addr = [&](const Bytes& rec) { records.insert(records.end(), rec.begin(), rec.end()); };
  addr(encode(Channel{1, 0, "/x", "x", {}}));
  const std::uint64_t m1 = records.size();
  const std::uint8_t d = 7;
  addr(encode_message(1, 0, 10, 10, &d, 1));
  addr(encode_message(1, 1, 20, 20, &d, 1));
  const std::uint64_t chunk_at = f.size();
  add(encode_chunk(10, 20, records.size(), 0, "", records));
  const std::uint64_t chunk_len = f.size() - chunk_at;
  const std::uint64_t index_at = f.size();
  add(encode_message_index(1, {{10, m1}}));
  const std::uint64_t index_len = f.size() - index_at;
  add(encode_data_end(0));
  const std::uint64_t summary = f.size();
  add(encode(Channel{1, 0, "/x", "x", {}}));
  Statistics st;
  st.message_count = 3;  // wrong: 2
  st.channel_count = 1;
  st.chunk_count = 1;
  st.message_start_time = 10;
  st.message_end_time = 20;
  add(encode(st));
  ChunkIndex ci{10, 20, chunk_at, chunk_len, {{1, index_at}}, index_len, "", records.size(), records.size()};
  add(encode(ci));
  add(encode(Footer{summary, 0, 0}));
  f.insert(f.end(), kMagic, kMagic + 8);
  const auto path = temp_path("crafted");
  write_file(path, f);
  McapReader r(path);
  const auto rep = r.check();
  ASSERT_EQ(rep.errors.size(), 2u) << (rep.errors.empty() ? "" : rep.errors[0]);
  EXPECT_NE(rep.errors[0].find("offset " + std::to_string(index_at) + ": MessageIndex: channel 1: 1 entries"),
            std::string::npos) << rep.errors[0];
  EXPECT_NE(rep.errors[1].find("Statistics: message_count: stored 3, counted 2"), std::string::npos) << rep.errors[1];
  EXPECT_EQ(read_all(r).size(), 2u);
  std::remove(path.c_str());
}

TEST(McapCorrupt, ForeignFilesAreRefusedNamingMagicOrHeader) {
  const auto path = temp_path("foreign");
  write_file(path, Bytes{0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n', 0, 0, 0, 13});
  try {
    McapReader r(path);
    ADD_FAILURE();
  } catch (const McapError& e) {
    EXPECT_EQ(e.offset(), 0u);
    EXPECT_EQ(e.record(), "magic");
  }
  Bytes f(kMagic, kMagic + 8);
  f.push_back(0x05);  // a Message where the Header belongs
  f.resize(40, 0);
  write_file(path, f);
  try {
    McapReader r(path);
    ADD_FAILURE();
  } catch (const McapError& e) {
    EXPECT_EQ(e.offset(), 8u);
    EXPECT_EQ(e.record(), "Header");
  }
  write_file(path, {});
  EXPECT_THROW(McapReader r(path), McapError);
  EXPECT_THROW(McapReader r("/nonexistent/x.mcap"), std::runtime_error);
  std::remove(path.c_str());
}

TEST(McapCorrupt, HugeLengthFieldNamesTheRecord) {
  const auto path = temp_path("length");
  WriterOptions o;
  o.chunked = false;
  write_sample(path, o);
  auto f = read_file(path);
  const std::size_t msg = find_record(f, Opcode::kMessage);
  f[msg + 8] = 0x7f;  // the length's top byte
  write_file(path, f);
  McapReader r(path);
  try {
    read_all(r);
    ADD_FAILURE();
  } catch (const McapError& e) {
    EXPECT_EQ(e.offset(), msg);
    EXPECT_EQ(e.record(), "Message");
    EXPECT_NE(std::string(e.what()).find("runs past the end"), std::string::npos);
  }
  std::remove(path.c_str());
}

// The recorder flushes every second, also right after a new topic's Schema and Channel and
// before its first message: those records go between chunks, and every chunk holds messages
// (a chunk index entry with message times 0 would start the file in 1970 for Foxglove, which
// takes the file's span from the chunk index).
TEST(Mcap, FlushBeforeTheFirstMessageWritesNoChunkWithoutMessages) {
  const auto path = temp_path("flush_first");
  const auto cut_path = temp_path("flush_first_cut");
  const auto fixed = temp_path("flush_first_fixed");
  std::uint64_t bytes_after_flush = 0;
  {
    McapWriter w(path);
    const auto s = w.add_schema("pliant::x::T", "omgidl", {'s'});
    const auto a = w.add_channel(s, "/a", "cdr");
    w.flush();
    bytes_after_flush = w.file_bytes();
    const std::uint8_t b[4] = {0, 1, 0, 0};
    for (std::uint32_t i = 0; i < 5; ++i) w.write(a, i, 1'000 + i, 1'000 + i, b, sizeof b);
    w.flush();
    const auto c = w.add_channel(s, "/b", "cdr");  // a late topic, flushed before its message
    w.flush();
    w.write(c, 0, 2'000, 2'000, b, sizeof b);
  }
  McapReader r(path);
  const auto& sum = r.summary();
  ASSERT_EQ(sum.chunk_indexes.size(), 2u);
  for (const auto& ci : sum.chunk_indexes) {
    EXPECT_GE(ci.message_start_time, 1'000u);
    EXPECT_FALSE(ci.message_index_offsets.empty());
  }
  EXPECT_EQ(sum.chunk_indexes.front().message_start_time, 1'000u);
  EXPECT_EQ(sum.chunk_indexes.back().message_start_time, 2'000u);
  EXPECT_EQ(read_all(r).size(), 6u);
  EXPECT_TRUE(r.check().ok()) << first_error(r);
  // Killed right after the first flush: the channel is in the file and the file recovers.
  const auto full = read_file(path);
  write_file(cut_path, Bytes(full.begin(), full.begin() + static_cast<long>(bytes_after_flush)));
  const auto rep = recover(cut_path, fixed, Compression::kZstd);
  EXPECT_EQ(rep.messages, 0u);
  McapReader rf(fixed);
  EXPECT_TRUE(rf.check().ok()) << first_error(rf);
  ASSERT_EQ(rf.summary().channels.size(), 1u);
  EXPECT_EQ(rf.summary().channels.at(0).topic, "/a");
  std::remove(path.c_str());
  std::remove(cut_path.c_str());
  std::remove(fixed.c_str());
}

TEST(McapTruncated, RefusedUnlessAskedThenRecoveredToAValidFile) {
  const auto path = temp_path("trunc");
  const auto fixed = temp_path("trunc_fixed");
  WriterOptions o;
  o.chunk_size = 16 * 1024;
  write_sample(path, o);
  auto full = read_file(path);
  // Cut inside the data section, in the middle of some chunk past the first few.
  const std::size_t data_end = find_record(full, Opcode::kDataEnd);
  Bytes cut(full.begin(), full.begin() + static_cast<long>(data_end * 2 / 3));
  write_file(path, cut);
  try {
    McapReader r(path);
    ADD_FAILURE();
  } catch (const McapError& e) {
    EXPECT_EQ(e.record(), "Footer");
    EXPECT_NE(std::string(e.what()).find("--recover"), std::string::npos);
  }
  McapReader partial(path, /*allow_unfinished=*/true);
  EXPECT_FALSE(partial.finished());
  EXPECT_LT(partial.readable_bytes(), cut.size());
  EXPECT_NE(partial.tail_problem(), "");
  const auto some = read_all(partial);
  EXPECT_GT(some.size(), 10u);
  EXPECT_LT(some.size(), 60u);

  const auto rep = recover(path, fixed, Compression::kZstd);
  EXPECT_EQ(rep.messages, some.size());
  EXPECT_EQ(rep.bytes_kept + rep.bytes_dropped, cut.size());
  McapReader r(fixed);
  const auto chk = r.check();
  EXPECT_TRUE(chk.ok()) << chk.errors.front();
  EXPECT_EQ(read_all(r), some);
  EXPECT_EQ(r.metadata().size(), 1u);  // written before the cut
  EXPECT_EQ(r.summary().channels.size(), 3u);
  std::remove(path.c_str());
  std::remove(fixed.c_str());
}

TEST(McapTruncated, EveryCutAndFlipIsAnErrorOrAResultNeverACrash) {
  const auto path = temp_path("fuzz");
  const auto cutp = temp_path("fuzz_cut");
  WriterOptions o;
  o.chunk_size = 4096;
  o.compression = Compression::kLz4;
  {
    McapWriter w(path, o);
    const auto s = w.add_schema("T", "omgidl", {'x'});
    const auto c = w.add_channel(s, "/t", "cdr", {{"k", "v"}});
    for (std::uint32_t i = 0; i < 40; ++i) {
      const auto p = payload(200, i);
      w.write(c, i, i, i, p.data(), p.size());
    }
    w.write_metadata({"m", {{"a", "b"}}});
  }
  const auto full = read_file(path);
  std::mt19937 rng(42);
  int refused = 0, read_ok = 0;
  for (int i = 0; i < 300; ++i) {
    Bytes f = full;
    if (i % 2 == 0) {
      f.resize(rng() % f.size());
    } else {
      f[rng() % f.size()] ^= static_cast<std::uint8_t>(1u << (rng() % 8));
    }
    write_file(cutp, f);
    try {
      McapReader r(cutp, i % 4 == 0);
      read_all(r);
      r.check();
      ++read_ok;
    } catch (const McapError& e) {
      ++refused;
      EXPECT_NE(std::string(e.what()).find("offset "), std::string::npos);
    }
  }
  EXPECT_GT(refused, 50);
  EXPECT_GT(read_ok, 10);
  std::remove(path.c_str());
  std::remove(cutp.c_str());
}

TEST(SplitWriter, EachFileIsCompleteAndTheyAddUp) {
  const std::string base = temp_path("split");
  const std::string stem = base.substr(0, base.size() - 5);
  int closes = 0;
  {
    SplitWriter w(base, {}, /*split_bytes=*/0, /*split_ns=*/100);
    w.set_metadata_provider([&] {
      ++closes;
      return std::vector<Metadata>{{"pliant.record", {{"closes", std::to_string(closes)}}}};
    });
    const auto a = w.add_channel("/a", "cdr", Schema{0, "T", "omgidl", {'x'}}, {{"k", "v"}});
    const std::uint8_t b[4] = {0, 1, 0, 0};
    for (std::uint64_t t = 0; t < 250; t += 10) w.write(a, static_cast<std::uint32_t>(t), t, t, b, sizeof b);
    const auto c = w.add_channel("/late", "cdr", Schema{}, {});  // a late joiner, in later files
    for (std::uint64_t t = 250; t < 300; t += 10) w.write(c, 0, t, t, b, sizeof b);
    EXPECT_EQ(w.files().size(), 3u);
  }
  std::uint64_t total = 0;
  for (int k = 0; k < 3; ++k) {
    const std::string f = stem + "_" + std::to_string(k) + ".mcap";
    McapReader r(f);
    EXPECT_TRUE(r.check().ok()) << f;
    total += r.summary().statistics->message_count;
    EXPECT_EQ(r.summary().channels.at(0).metadata.at("k"), "v");
    EXPECT_EQ(r.summary().schemas.at(1).name, "T");
    ASSERT_EQ(r.metadata().size(), 1u);
    EXPECT_EQ(r.metadata()[0].metadata.at("closes"), std::to_string(k + 1));
    const auto m = read_all(r);
    EXPECT_LT(m.back().log - m.front().log, 100u);
    std::remove(f.c_str());
  }
  EXPECT_EQ(total, 30u);
  // By size: a new file before the message that would pass the limit.
  {
    SplitWriter w(base, WriterOptions{"", "t", false, Compression::kNone, 1, 0}, /*split_bytes=*/2000, 0);
    const auto a = w.add_channel("/a", "cdr", Schema{}, {});
    const Bytes p(300, 7);
    for (int i = 0; i < 20; ++i) w.write(a, i, i, i, p.data(), p.size());
    EXPECT_GE(w.files().size(), 3u);
    w.close();
    for (const auto& f : w.files()) {
      McapReader r(f);
      EXPECT_TRUE(r.check().ok()) << f;
      EXPECT_LE(r.summary().statistics->message_count * 300, 2000u);
      EXPECT_GT(r.summary().statistics->message_count, 0u);
      std::remove(f.c_str());
    }
  }
}

TEST(Mcap, Crc32MatchesTheStandardCheckValue) {
  const std::string s = "123456789";
  EXPECT_EQ(crc32(s.data(), s.size()), 0xCBF43926u);
  EXPECT_EQ(crc32(s.data() + 4, 5, crc32(s.data(), 4)), 0xCBF43926u);
}

TEST(Mcap, CompressionNamesParse) {
  EXPECT_EQ(parse_compression("none"), Compression::kNone);
  EXPECT_EQ(parse_compression("lz4"), Compression::kLz4);
  EXPECT_EQ(parse_compression("zstd"), Compression::kZstd);
  EXPECT_THROW(parse_compression("gzip"), std::invalid_argument);
  const auto p = payload(5000, 3);
  for (auto c : {Compression::kNone, Compression::kLz4, Compression::kZstd}) {
    const auto z = compress(c, p.data(), p.size());
    EXPECT_EQ(decompress(compression_name(c), z.data(), z.size(), p.size()), p);
    EXPECT_THROW(decompress(compression_name(c), z.data(), z.size(), p.size() + 1), std::runtime_error);
  }
}

}  // namespace
}  // namespace pliant::bag
