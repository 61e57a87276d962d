#pragma once
// McapReader: reads and verifies MCAP files (https://mcap.dev/spec) — pliant's own and any
// other conforming writer's. Public API for the `pliant play|bag|plot` commands.
//
//   pliant::bag::McapReader r("run.mcap");            // throws McapError on a bad file
//   for (auto& [id, ch] : r.summary().channels) ...    // topics, schemas, statistics
//   r.read_messages([](const Channel& ch, const MessageView& m) { ... });
//
// Contract:
// - The constructor maps the file, checks the leading magic and the Header, then the Footer,
//   the closing magic and the summary (CRC included). A file without a valid footer (a killed
//   recorder's) is refused with McapError unless `allow_unfinished` is set; then it is read by
//   scanning the data section, and read_messages stops at the first incomplete record.
// - Every error is a McapError naming the byte offset from the file start, the record
//   ("Chunk", "Message", "magic", ...) and what is wrong; never a crash on any input.
// - read_messages visits messages in file order, each chunk's messages in log-time order
//   (stable), verifying chunk CRCs; messages of a Chunk point into a buffer valid during the
//   callback only.
// - check() verifies everything the format makes checkable (see CheckReport).
// Not thread-safe; one reader per thread.

#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "tools/pliant/bag/mcap_format.hpp"

namespace pliant::bag {

struct Summary {
  Header header;
  std::optional<Footer> footer;  ///< missing: the file is unfinished (allow_unfinished)
  std::map<std::uint16_t, Schema> schemas;
  std::map<std::uint16_t, Channel> channels;
  std::optional<Statistics> statistics;
  std::vector<ChunkIndex> chunk_indexes;
  std::vector<AttachmentIndex> attachment_indexes;
  std::vector<MetadataIndex> metadata_indexes;
  std::vector<SummaryOffset> summary_offsets;
};

struct ReadOptions {
  std::uint64_t start_time = 0;  ///< log_time range [start_time, end_time]
  std::uint64_t end_time = std::numeric_limits<std::uint64_t>::max();
  /// Only messages of channels this accepts (default: all).
  std::function<bool(const Channel&)> channel_filter;
};

/// What check() found: errors (each naming offset and record) and what it counted.
struct CheckReport {
  std::vector<std::string> errors;
  std::uint64_t messages = 0;
  std::uint64_t chunks = 0;
  std::uint64_t attachments = 0;
  std::uint64_t metadata = 0;
  bool indexed = false;  ///< footer, summary, chunk and message indexes present
  bool ok() const { return errors.empty(); }
};

class McapReader {
 public:
  /// Throws McapError (bad file) or std::runtime_error (cannot open `path`).
  explicit McapReader(const std::string& path, bool allow_unfinished = false);
  ~McapReader();
  McapReader(const McapReader&) = delete;
  McapReader& operator=(const McapReader&) = delete;

  const std::string& path() const { return path_; }
  std::uint64_t size() const { return size_; }
  /// From the summary section; for an unfinished file: what a scan of the data found.
  const Summary& summary() const { return summary_; }
  bool finished() const { return summary_.footer.has_value(); }
  /// Unfinished file: the offset where its whole records end (the rest is a torn tail), and
  /// what is wrong there ("" if the records end cleanly). Finished file: size(), "".
  std::uint64_t readable_bytes() const { return finished() ? size_ : tail_; }
  const std::string& tail_problem() const { return tail_problem_; }

  /// Streams the messages (see the contract above). Returns the number visited. Throws
  /// McapError at the first bad record (in an unfinished file the torn tail ends the scan
  /// without an error).
  std::uint64_t read_messages(const std::function<void(const Channel&, const MessageView&)>& on_message,
                              const ReadOptions& options = {});
  /// The Metadata / Attachment records, in file order.
  std::vector<Metadata> metadata();
  std::vector<Attachment> attachments();

  /// Full verification: record structure, data-section, chunk, attachment and summary CRCs,
  /// each chunk's message indexes against its messages, the chunk/attachment/metadata
  /// indexes against the records, statistics against the counts, schema/channel references
  /// and the summary's copies against the data section's. Never throws for a bad file.
  CheckReport check();

 private:
  struct Visitor;
  /// Walks the data section. `tolerate_tail`: a torn last record ends the walk quietly and
  /// its offset is returned in `tail`.
  void walk(Visitor& v, bool tolerate_tail, std::uint64_t* tail = nullptr);
  void read_summary();
  void scan_unfinished();

  std::string path_;
  const std::uint8_t* data_ = nullptr;
  std::uint64_t size_ = 0;
  std::uint64_t data_start_ = 0;  // first record after the Header
  std::uint64_t data_end_ = 0;    // end of the data section (summary start, or footer)
  Summary summary_;
  std::uint64_t tail_ = 0;
  std::string tail_problem_;
};

/// Result of recover().
struct RecoverReport {
  std::uint64_t messages = 0;
  std::uint64_t chunks = 0;
  std::uint64_t bytes_kept = 0;     ///< bytes of the input that held whole records
  std::uint64_t bytes_dropped = 0;  ///< the torn tail
  std::string tail_problem;         ///< what ended the scan ("" if the input was complete)
};

/// Writes a complete, indexed file at `out` from every whole record of `in` (an unfinished
/// file of a killed recorder, or any readable one): schemas, channels, messages, attachments
/// and metadata, re-chunked with `compression`. Throws McapError if even the start of `in`
/// is unreadable, std::runtime_error if `out` cannot be written. `in` and `out` must differ.
RecoverReport recover(const std::string& in, const std::string& out, Compression compression);

}  // namespace pliant::bag
