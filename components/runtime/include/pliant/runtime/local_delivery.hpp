#pragma once
// Local delivery: a sample written by an output port reaches the input ports of the same
// participant (the components of one container, or of one process) as a shared, immutable
// object -- no serialisation, no deserialisation, no copy of its buffers when the writer hands
// over its sample (OutputPort::write(T&&)) -- while DDS keeps carrying it to every other
// reader (other processes, `pliant record`, `pliant topic echo`, Cyclone DDS).
//
// The DDS entities stay exactly as they are without it: every port still has its DataWriter or
// DataReader, matched by discovery, so `pliant ps`, `pliant topic info`, readiness gates and
// the fault counters see the same graph. What changes is the data:
//   - The writer hands the sample to every local input of its topic (LocalSink::deliver, on the
//     writing thread: the same synchronous delivery as Fast DDS's intra-process path).
//   - It still writes to DDS when some matched reader is not such a local input (a remote or
//     foreign reader), when a local input asked for the DDS copy as well (its reader has a
//     finite DDS deadline, which only DDS samples feed), or when its own QoS needs DDS (a
//     finite offered deadline). Otherwise the DDS write is skipped: nobody would read it.
//   - A local input takes the DDS copy of a sample it already got locally (its publication
//     handle is a local source's) without deserialising it (DiscardingType), so no local
//     reader sees a sample twice.
// Not delivered locally (DDS as before): non-volatile writers (TRANSIENT_LOCAL: a late local
// reader must get the history from DDS, and could not tell it from the local copy), keyed
// types (history is per instance), types whose size differs between the two modules.
//
// In a container every member module has its own copy of the runtime; the bus lives in the
// container's DdsContext, which all of them share, so one bus serves the whole process. Its
// code is this header's and dds.cpp's, the same in every copy.

#include <fastdds/rtps/common/InstanceHandle.h>
#include <fastdds/rtps/common/SerializedPayload.h>

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace pliant::runtime {

/// An input port's end of the bus. Created by the port, shared with the writers' snapshots.
struct LocalSink {
  std::string type_key;                          ///< LocalBus::type_key of the port's type
  // Written under the bus's lock only (add_sink, set_reader); writers read them through sinks().
  eprosima::fastrtps::rtps::InstanceHandle_t reader;  ///< its DDS reader (set once created)
  bool wants_dds = false;  ///< the DDS copy is wanted too (finite DDS deadline on the reader)
  void* port = nullptr;
  /// Queues `sample` (a const T of type_key) at the port and notifies it. Called on the
  /// writer's thread; must not block on the component.
  void (*deliver)(void* port, const std::shared_ptr<const void>& sample) = nullptr;

  // Delivery vs close: a writer marks itself in flight before it looks at `closed`; the port
  // marks `closed` and waits until no writer is in flight (LocalBus::remove_sink).
  std::atomic<int> in_flight{0};
  std::atomic<bool> closed{false};
};

class LocalBus {
 public:
  /// "<IDL name>/<sizeof>": two modules' T agree on it or are not delivered to each other.
  static std::string type_key(const char* idl_name, std::size_t size) {
    return std::string(idl_name) + "/" + std::to_string(size);
  }

  /// Adds an input; bumps version(). The sink's reader handle may be set later (set_reader).
  void add_sink(const std::string& topic, const std::shared_ptr<LocalSink>& sink);
  void set_reader(const std::shared_ptr<LocalSink>& sink, const eprosima::fastrtps::rtps::InstanceHandle_t& reader);
  /// Removes an input and waits until no writer delivers to it any more. A delivery never
  /// blocks on the component (the runner's dispatch only try-locks it), so this is short; the
  /// caller must not be inside a delivery to this very sink (ports close on the executor).
  void remove_sink(const std::string& topic, const std::shared_ptr<LocalSink>& sink);
  /// A writer that delivers locally. Kept for the bus's lifetime (its DDS samples may still be
  /// in readers' histories after it closed): readers drop their DDS copies of its samples.
  void add_source(const std::string& topic, const std::string& type_key,
                  const eprosima::fastrtps::rtps::InstanceHandle_t& writer);
  /// Whether `writer` is a local source of `topic` with type `type_key`.
  bool is_source(const std::string& topic, const std::string& type_key,
                 const eprosima::fastrtps::rtps::InstanceHandle_t& writer) const;
  /// Whether `topic` has any local source at all (readers skip the per-sample check if not).
  bool has_sources(const std::string& topic) const;
  /// An input as a writer sees it (reader and wants_dds read under the bus's lock).
  struct SinkRef {
    std::shared_ptr<LocalSink> sink;
    eprosima::fastrtps::rtps::InstanceHandle_t reader;
    bool wants_dds = false;
  };
  /// The inputs of `topic` with `type_key` whose DDS reader exists.
  std::vector<SinkRef> sinks(const std::string& topic, const std::string& type_key) const;
  /// Changes with every add/remove/set_reader (writers refresh their snapshot when it moved).
  std::uint64_t version() const { return version_.load(std::memory_order_acquire); }

  /// Delivers to one sink unless it is closed (LocalSink's in-flight protocol).
  static void deliver(LocalSink& sink, const std::shared_ptr<const void>& sample);

  /// Types registered through DdsContext::topic<T> as a DiscardingType (their DDS copies can
  /// be dropped without deserialising); other types are deserialised into a scratch sample.
  void mark_discarding(const std::string& type_name);
  bool discarding(const std::string& type_name) const;
  /// The address a reader takes into to drop a sample (DiscardingType::deserialize).
  void* discard_marker() { return &discard_marker_; }

 private:
  struct Source {
    std::string type_key;
    eprosima::fastrtps::rtps::InstanceHandle_t writer;
  };
  struct Topic {
    std::vector<std::shared_ptr<LocalSink>> sinks;
    std::vector<Source> sources;
  };
  mutable std::mutex mutex_;
  std::map<std::string, Topic> topics_;
  std::vector<std::string> discarding_types_;
  std::atomic<std::uint64_t> version_{1};
  char discard_marker_ = 0;
};

/// A fastddsgen type support whose deserialize() into LocalBus::discard_marker() does nothing:
/// a reader drops the DDS copy of a sample it already got locally without copying its buffers.
template <class Base>
class DiscardingType : public Base {
 public:
  explicit DiscardingType(const void* marker) : marker_(marker) {}
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    if (data == marker_) return true;
    return Base::deserialize(payload, data);
  }

 private:
  const void* marker_;
};

}  // namespace pliant::runtime
