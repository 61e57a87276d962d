#include "tools/pliant/bag/recorder.hpp"

#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <unistd.h>

#include <cstdio>
#include <deque>
#include <mutex>
#include <thread>

#include <fmt/format.h>

#include "pliant/idl/registry.hpp"
#include "pliant/runtime/clock.hpp"
#include "tools/pliant/bag/idl_schema.hpp"
#include "tools/pliant/bag/split_writer.hpp"
#include "tools/pliant/topic/graph.hpp"
#include "tools/pliant/topic/raw_type.hpp"

namespace pliant::bag {

namespace dds = eprosima::fastdds::dds;
using topic::Endpoint;
using topic::EndpointKind;

void RecordOptions::validate() const {
  if (output.empty()) throw std::invalid_argument("-o: an output file is required");
  if (!all && topics.empty()) throw std::invalid_argument("name the topics to record, or --all");
  if (all && !topics.empty()) throw std::invalid_argument("--all and topic names exclude each other");
  if (!(duration_s >= 0)) throw std::invalid_argument("--duration must be >= 0");
  if (!(split_duration_s >= 0)) throw std::invalid_argument("--split-duration must be >= 0");
  if (queue_bytes == 0) throw std::invalid_argument("the queue must hold at least one sample");
}

std::uint64_t RecordResult::lost() const {
  std::uint64_t n = 0;
  for (const auto& t : topics) n += t.lost_dds + t.lost_queue;
  return n;
}

namespace {

struct Item {
  std::uint16_t channel = 0;
  std::uint64_t log = 0, pub = 0;
  std::vector<std::uint8_t> data;
};

/// Bounded by bytes: a slow disk makes the recorder drop (and count) rather than grow
/// without limit. The writer thread polls it (pop_all every few ms) instead of being woken
/// per sample: at 10 kHz a wake-up per sample cost more CPU than the recording itself.
class Queue {
 public:
  explicit Queue(std::uint64_t cap) : cap_(cap) {}
  bool push(Item&& item) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (bytes_ + item.data.size() > cap_ && !items_.empty()) return false;
    bytes_ += item.data.size();
    items_.push_back(std::move(item));
    return true;
  }
  /// Takes everything queued.
  void pop_all(std::deque<Item>& out) {
    std::lock_guard<std::mutex> lock(mutex_);
    out.swap(items_);
    bytes_ = 0;
  }

 private:
  std::mutex mutex_;
  std::deque<Item> items_;
  std::uint64_t bytes_ = 0;
  std::uint64_t cap_;
};

std::string qos_text(topic::Durability d) { return topic::to_string(d); }

struct TopicState : dds::DataReaderListener {
  TopicState(Queue& q, std::string t, std::string ty, std::uint16_t ch) : queue(q), topic(std::move(t)), type(std::move(ty)), channel(ch) {}
  void on_data_available(dds::DataReader* reader) override {
    topic::RawSample sample;
    dds::SampleInfo info;
    while (reader->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      Item item;
      item.channel = channel;
      item.log = static_cast<std::uint64_t>(runtime::Clock::wall_ns());
      const auto src = info.source_timestamp.to_ns();
      item.pub = src > 0 ? static_cast<std::uint64_t>(src) : item.log;
      item.data = std::move(sample.bytes);
      const std::size_t n = item.data.size();
      if (queue.push(std::move(item))) {
        received.fetch_add(1, std::memory_order_relaxed);
        bytes.fetch_add(n, std::memory_order_relaxed);
      } else {
        lost_queue.fetch_add(1, std::memory_order_relaxed);
      }
    }
  }
  void on_sample_lost(dds::DataReader*, const dds::SampleLostStatus& status) override {
    lost_dds.fetch_add(static_cast<std::uint64_t>(status.total_count_change), std::memory_order_relaxed);
  }
  Queue& queue;
  std::string topic, type;
  std::uint16_t channel;
  std::atomic<std::uint64_t> received{0}, bytes{0}, lost_dds{0}, lost_queue{0};
  std::uint32_t sequence = 0;  // writer thread only
  std::unique_ptr<topic::ToolReader> reader;
};

std::string mb(double bytes) { return fmt::format("{:.1f} MB", bytes / 1e6); }

}  // namespace

RecordResult record(const RecordOptions& options, bool (*stop)()) {
  options.validate();
  pliant::idl::link_pliant_idl();
  WriterOptions wo;
  wo.compression = options.compression;
  wo.library = "pliant record";
  SplitWriter out(options.output, wo, options.split_bytes,
                  static_cast<std::int64_t>(options.split_duration_s * 1e9));
  std::mutex out_mutex;  // the SplitWriter and `topics`
  std::map<std::string, std::unique_ptr<TopicState>> topics;
  std::vector<TopicState*> by_channel;
  const std::int64_t started_wall = runtime::Clock::wall_ns();
  out.set_metadata_provider([&] {
    Metadata m{"pliant.record", {}};
    m.metadata["domain"] = std::to_string(options.domain);
    m.metadata["started_wall_ns"] = std::to_string(started_wall);
    m.metadata["compression"] = options.compression == Compression::kNone ? "none" : compression_name(options.compression);
    if (!options.exclude_text.empty()) m.metadata["exclude"] = options.exclude_text;
    std::uint64_t lost = 0;
    for (const auto& [name, t] : topics) {
      const auto d = t->lost_dds.load(), q = t->lost_queue.load();
      m.metadata["received." + name] = std::to_string(t->received.load());
      m.metadata["lost_dds." + name] = std::to_string(d);
      m.metadata["lost_queue." + name] = std::to_string(q);
      lost += d + q;
    }
    m.metadata["lost"] = std::to_string(lost);
    return std::vector<Metadata>{m};
  });

  Queue queue(options.queue_bytes);
  std::atomic<bool> draining{false};
  std::exception_ptr writer_error;
  std::thread writer([&] {
    std::deque<Item> batch;
    auto last_flush = std::chrono::steady_clock::now();
    try {
      for (;;) {
        const bool last = draining.load();
        queue.pop_all(batch);
        const bool idle = batch.empty();
        {
          std::lock_guard<std::mutex> lock(out_mutex);
          for (auto& item : batch) {
            TopicState* t = by_channel[item.channel];
            out.write(item.channel, t->sequence++, item.log, item.pub, item.data.data(), item.data.size());
          }
          // A killed recorder loses at most the last second (the open chunk).
          if (std::chrono::steady_clock::now() - last_flush > std::chrono::seconds(1)) {
            out.flush();
            last_flush = std::chrono::steady_clock::now();
          }
        }
        batch.clear();
        if (last) break;
        if (idle) std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
    } catch (...) {
      writer_error = std::current_exception();
    }
  });

  auto finish_writer = [&] {
    draining = true;
    if (writer.joinable()) writer.join();
  };

  std::unique_ptr<topic::GraphMonitor> graph;
  try {
    graph = std::make_unique<topic::GraphMonitor>(options.domain, fmt::format("pliant record ({})", ::getpid()),
                                                  options.qos_file);
  } catch (...) {
    finish_writer();
    throw;
  }
  const auto& schemas = generated_idl_schemas();
  const auto start = std::chrono::steady_clock::now();
  auto last_progress = start;
  std::uint64_t last_bytes = 0;
  const bool tty = ::isatty(2);

  auto wanted = [&](const std::string& name) {
    if (options.exclude && std::regex_search(name, *options.exclude)) return false;
    if (options.all) return true;
    return std::find(options.topics.begin(), options.topics.end(), name) != options.topics.end();
  };

  auto discover = [&] {
    std::map<std::string, std::vector<Endpoint>> writers;
    for (auto& e : graph->endpoints()) {
      if (e.kind == EndpointKind::kWriter && wanted(e.topic) && !topics.count(e.topic)) writers[e.topic].push_back(e);
    }
    for (auto& [name, ws] : writers) {
      const std::string type = ws.front().type;
      std::vector<Endpoint> same;
      for (const auto& w : ws) {
        if (w.type == type) same.push_back(w);
        else std::fprintf(stderr, "pliant record: WARN: '%s' has writers of types %s and %s; recording %s\n",
                          name.c_str(), type.c_str(), w.type.c_str(), type.c_str());
      }
      Schema schema;
      if (auto it = schemas.find(type); it != schemas.end()) {
        schema = Schema{0, type, "omgidl", std::vector<std::uint8_t>(it->second.begin(), it->second.end())};
      } else {
        std::fprintf(stderr, "pliant record: WARN: '%s' has type %s, not one of pliant's: recorded without a schema\n",
                     name.c_str(), type.c_str());
      }
      const auto qos = topic::matching_reader_qos(same);
      StringMap meta;
      meta["dds_type"] = type;
      meta["keyed"] = same.front().keyed ? "true" : "false";
      meta["reliability"] = topic::to_string(qos.reliability);
      meta["durability"] = qos_text(same.front().qos.durability);
      meta["reader_durability"] = qos_text(qos.durability);
      meta["ownership"] = topic::to_string(same.front().qos.ownership);
      meta["deadline"] = topic::duration_text(same.front().qos.deadline_ns);
      std::string parts;
      for (const auto& p : same.front().qos.partitions) parts += (parts.empty() ? "" : ",") + p;
      meta["partitions"] = parts;
      meta["history"] = "not announced by DDS discovery";
      TopicState* state = nullptr;
      {
        std::lock_guard<std::mutex> lock(out_mutex);
        const std::uint16_t ch = out.add_channel(name, "cdr", schema, meta);
        auto t = std::make_unique<TopicState>(queue, name, type, ch);
        state = t.get();
        by_channel.push_back(state);
        topics[name] = std::move(t);
      }
      const bool keyed = same.front().keyed;
      const std::uint32_t hint = std::min<std::uint32_t>(std::max<std::uint32_t>(same.front().type_max_serialized, 256), 1u << 20);
      try {
        state->reader = std::make_unique<topic::ToolReader>(
            graph->dds(), name, same,
            [&] {
              eprosima::fastdds::dds::TypeSupport key;
              if (keyed && pliant::idl::TypeRegistry::instance().names().size() > 0) {
                try {
                  key = pliant::idl::TypeRegistry::instance().create(type);
                } catch (const std::exception&) {
                }
              }
              return dds::TypeSupport(new topic::RawPayloadType(type, keyed, hint, /*keep_bytes=*/true, key));
            },
            /*history_depth=*/256, state, dds::StatusMask::data_available() << dds::StatusMask::sample_lost());
      } catch (const std::exception& e) {
        std::fprintf(stderr, "pliant record: WARN: cannot read '%s': %s\n", name.c_str(), e.what());
      }
    }
  };

  while (!stop()) {
    discover();
    const auto now = std::chrono::steady_clock::now();
    const double elapsed = std::chrono::duration<double>(now - start).count();
    if (options.duration_s > 0 && elapsed >= options.duration_s) break;
    if (writer_error) break;
    if (options.progress && now - last_progress >= std::chrono::seconds(1)) {
      std::uint64_t msgs = 0, bytes = 0, lost = 0;
      std::size_t n = 0;
      {
        std::lock_guard<std::mutex> lock(out_mutex);
        n = topics.size();
        for (const auto& [name, t] : topics) {
          msgs += t->received;
          bytes += t->bytes;
          lost += t->lost_dds + t->lost_queue;
        }
      }
      const double rate = static_cast<double>(bytes - last_bytes) / std::chrono::duration<double>(now - last_progress).count();
      std::fprintf(stderr, "%spliant record: %zu topics, %llu msgs, %s, %.2f MB/s, lost %llu%s", tty ? "\r" : "", n,
                   static_cast<unsigned long long>(msgs), mb(static_cast<double>(bytes)).c_str(), rate / 1e6,
                   static_cast<unsigned long long>(lost), tty ? "   " : "\n");
      std::fflush(stderr);
      last_progress = now;
      last_bytes = bytes;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  if (options.progress && tty) std::fprintf(stderr, "\n");
  // Readers first: no callback may push after the writer thread has drained the queue.
  for (auto& [name, t] : topics) t->reader.reset();
  graph.reset();
  finish_writer();
  RecordResult result;
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  out.close();
  if (writer_error) std::rethrow_exception(writer_error);
  result.files = out.files();
  for (const auto& [name, t] : topics) {
    result.topics.push_back({name, t->type, t->received, t->bytes, t->lost_dds, t->lost_queue});
  }
  result.messages = out.messages();
  result.bytes = out.bytes();
  return result;
}

}  // namespace pliant::bag
