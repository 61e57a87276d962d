#include "tools/pliant/bag/mcap_format.hpp"

#include <lz4frame.h>
#include <zlib.h>
#include <zstd.h>

#include <fmt/format.h>

namespace pliant::bag {

std::string opcode_name(std::uint8_t op) {
  switch (static_cast<Opcode>(op)) {
    case Opcode::kHeader: return "Header";
    case Opcode::kFooter: return "Footer";
    case Opcode::kSchema: return "Schema";
    case Opcode::kChannel: return "Channel";
    case Opcode::kMessage: return "Message";
    case Opcode::kChunk: return "Chunk";
    case Opcode::kMessageIndex: return "MessageIndex";
    case Opcode::kChunkIndex: return "ChunkIndex";
    case Opcode::kAttachment: return "Attachment";
    case Opcode::kAttachmentIndex: return "AttachmentIndex";
    case Opcode::kStatistics: return "Statistics";
    case Opcode::kMetadata: return "Metadata";
    case Opcode::kMetadataIndex: return "MetadataIndex";
    case Opcode::kSummaryOffset: return "SummaryOffset";
    case Opcode::kDataEnd: return "DataEnd";
  }
  return fmt::format("opcode 0x{:02x}", op);
}

std::string compression_name(Compression c) {
  switch (c) {
    case Compression::kNone: return "";
    case Compression::kLz4: return "lz4";
    case Compression::kZstd: return "zstd";
  }
  return "";
}

Compression parse_compression(const std::string& text) {
  if (text.empty() || text == "none") return Compression::kNone;
  if (text == "lz4") return Compression::kLz4;
  if (text == "zstd") return Compression::kZstd;
  throw std::invalid_argument(fmt::format("unknown compression '{}' (zstd, lz4 or none)", text));
}

McapError::McapError(std::uint64_t offset, std::string record, const std::string& what)
    : std::runtime_error(fmt::format("offset {}: {}: {}", offset, record, what)), offset_(offset), record_(std::move(record)), detail_(what) {}

std::uint32_t crc32(const void* data, std::size_t size, std::uint32_t crc) {
  // zlib's crc32 is the IEEE polynomial MCAP specifies, and fast (it is on the recorder's
  // hot path for every chunk). It takes uInt sizes: feed large buffers in slices.
  const auto* p = static_cast<const Bytef*>(data);
  uLong c = crc;
  while (size > 0) {
    const std::size_t n = std::min<std::size_t>(size, 1u << 30);
    c = ::crc32(c, p, static_cast<uInt>(n));
    p += n;
    size -= n;
  }
  return static_cast<std::uint32_t>(c);
}

std::vector<std::uint8_t> compress(Compression c, const std::uint8_t* in, std::size_t size, int level) {
  switch (c) {
    case Compression::kNone: return std::vector<std::uint8_t>(in, in + size);
    case Compression::kZstd: {
      std::vector<std::uint8_t> out(ZSTD_compressBound(size));
      const std::size_t n = ZSTD_compress(out.data(), out.size(), in, size, level > 0 ? level : 1);
      if (ZSTD_isError(n)) throw std::runtime_error(fmt::format("zstd: {}", ZSTD_getErrorName(n)));
      out.resize(n);
      return out;
    }
    case Compression::kLz4: {
      LZ4F_preferences_t prefs{};
      prefs.frameInfo.contentSize = size;
      prefs.compressionLevel = level;
      std::vector<std::uint8_t> out(LZ4F_compressFrameBound(size, &prefs));
      const std::size_t n = LZ4F_compressFrame(out.data(), out.size(), in, size, &prefs);
      if (LZ4F_isError(n)) throw std::runtime_error(fmt::format("lz4: {}", LZ4F_getErrorName(n)));
      out.resize(n);
      return out;
    }
  }
  return {};
}

std::vector<std::uint8_t> decompress(const std::string& compression, const std::uint8_t* in, std::size_t size,
                                     std::uint64_t uncompressed_size) {
  if (compression.empty()) {
    if (size != uncompressed_size) {
      throw std::runtime_error(fmt::format("uncompressed records are {} bytes, the chunk says {}", size, uncompressed_size));
    }
    return std::vector<std::uint8_t>(in, in + size);
  }
  if (uncompressed_size > (std::uint64_t{1} << 36)) {
    throw std::runtime_error(fmt::format("implausible uncompressed size {}", uncompressed_size));
  }
  std::vector<std::uint8_t> out(uncompressed_size);
  if (compression == "zstd") {
    const std::size_t n = ZSTD_decompress(out.data(), out.size(), in, size);
    if (ZSTD_isError(n)) throw std::runtime_error(fmt::format("zstd: {}", ZSTD_getErrorName(n)));
    if (n != uncompressed_size) {
      throw std::runtime_error(fmt::format("zstd: {} bytes decompressed, the chunk says {}", n, uncompressed_size));
    }
    return out;
  }
  if (compression == "lz4") {
    LZ4F_dctx* ctx = nullptr;
    if (LZ4F_isError(LZ4F_createDecompressionContext(&ctx, LZ4F_VERSION))) throw std::runtime_error("lz4: no context");
    std::size_t in_pos = 0, out_pos = 0;
    std::size_t hint = 1;
    while (hint != 0 && in_pos < size) {
      std::size_t in_n = size - in_pos, out_n = out.size() - out_pos;
      hint = LZ4F_decompress(ctx, out.data() + out_pos, &out_n, in + in_pos, &in_n, nullptr);
      if (LZ4F_isError(hint)) {
        const std::string e = LZ4F_getErrorName(hint);
        LZ4F_freeDecompressionContext(ctx);
        throw std::runtime_error("lz4: " + e);
      }
      in_pos += in_n;
      out_pos += out_n;
      if (in_n == 0 && out_n == 0) break;  // no progress: output full or input ends mid-frame
    }
    LZ4F_freeDecompressionContext(ctx);
    if (hint != 0) throw std::runtime_error("lz4: the frame is truncated or longer than the chunk says");
    if (out_pos != uncompressed_size) {
      throw std::runtime_error(fmt::format("lz4: {} bytes decompressed, the chunk says {}", out_pos, uncompressed_size));
    }
    return out;
  }
  throw std::runtime_error(fmt::format("unknown compression '{}'", compression));
}

}  // namespace pliant::bag
