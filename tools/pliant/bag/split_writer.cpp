#include "tools/pliant/bag/split_writer.hpp"

#include <fmt/format.h>

namespace pliant::bag {

SplitWriter::SplitWriter(std::string path, WriterOptions options, std::uint64_t split_bytes, std::int64_t split_ns)
    : path_(std::move(path)), options_(std::move(options)), split_bytes_(split_bytes), split_ns_(split_ns) {
  open_next();
}

SplitWriter::~SplitWriter() {
  try {
    close();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "pliant record: %s\n", e.what());
  }
}

void SplitWriter::open_next() {
  if (writer_) {
    if (provider_) {
      for (const auto& m : provider_()) writer_->write_metadata(m);
    }
    writer_->close();
  }
  std::string name = path_;
  if (split_bytes_ > 0 || split_ns_ > 0) {
    const auto dot = path_.rfind(".mcap");
    const std::string stem = dot != std::string::npos && dot + 5 == path_.size() ? path_.substr(0, dot) : path_;
    name = fmt::format("{}_{}.mcap", stem, files_.size());
  }
  writer_ = std::make_unique<McapWriter>(name, options_);
  files_.push_back(name);
  file_has_messages_ = false;
  file_ids_.clear();
  for (const auto& c : channels_) {
    const std::uint16_t sid =
        c.schema.encoding.empty() ? 0 : writer_->add_schema(c.schema.name, c.schema.encoding, c.schema.data);
    file_ids_.push_back(writer_->add_channel(sid, c.topic, c.encoding, c.metadata));
  }
}

std::uint16_t SplitWriter::add_channel(const std::string& topic, const std::string& message_encoding,
                                       const Schema& schema, const StringMap& metadata) {
  channels_.push_back({topic, message_encoding, schema, metadata});
  const std::uint16_t sid = schema.encoding.empty() ? 0 : writer_->add_schema(schema.name, schema.encoding, schema.data);
  file_ids_.push_back(writer_->add_channel(sid, topic, message_encoding, metadata));
  return static_cast<std::uint16_t>(channels_.size() - 1);
}

void SplitWriter::write(std::uint16_t channel, std::uint32_t sequence, std::uint64_t log_time,
                        std::uint64_t publish_time, const std::uint8_t* data, std::size_t size) {
  if (file_has_messages_) {
    const bool too_big = split_bytes_ > 0 && writer_->file_bytes() + size > split_bytes_ &&
                         writer_->message_bytes() > 0;
    const bool too_long = split_ns_ > 0 && log_time >= file_first_log_ + static_cast<std::uint64_t>(split_ns_);
    if (too_big || too_long) open_next();
  }
  if (!file_has_messages_) {
    file_first_log_ = log_time;
    file_has_messages_ = true;
  }
  writer_->write(file_ids_.at(channel), sequence, log_time, publish_time, data, size);
  ++messages_;
  bytes_ += size;
}

void SplitWriter::flush() {
  if (writer_) writer_->flush();
}

void SplitWriter::close() {
  if (!writer_) return;
  if (provider_) {
    for (const auto& m : provider_()) writer_->write_metadata(m);
  }
  writer_->close();
  writer_.reset();
}

}  // namespace pliant::bag
