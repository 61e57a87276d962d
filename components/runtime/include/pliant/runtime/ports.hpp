#pragma once
// Typed ports. A component declares them by logical name in its constructor; the deployment
// maps each to a topic and a QoS profile; the runtime opens them at configure.
//
// Threading: DDS delivers on its own threads. On-sample callbacks run right there (no thread
// hop: that is what keeps the runtime's latency within a few percent of raw Fast DDS), under
// the component's lock, which the executor also holds while it runs timers and lifecycle
// hooks — so component code never sees two of its callbacks at once.
//
// Faults: every port listens for the DDS events that mean data does not flow as wired —
// incompatible QoS (either side), lost and rejected samples (inputs), missed deadlines — and
// counts refused writes (outputs). Each kind is counted per port (faults()) and handed to the
// fault handler the runner installs, which logs the first of each kind and publishes a status
// at once (ComponentStatus.port_faults, `pliant ps`). None of this touches the data path: the
// counters are only written when a fault happens.
//
// Outputs are gated by the lifecycle: while the component is not active (and outside its
// lifecycle hooks) a write is not published, only counted (OutputPort::suppressed()).
//
// Local delivery (local_delivery.hpp): an output hands its sample to the matched inputs of the
// same participant (one container, one process) as one shared immutable object; DDS carries
// it only to the other readers, and not at all when there are none. write(T&&) gives the
// sample's buffers to the readers (no copy of a camera frame); write(T&) copies it once for
// all local readers. The component code does not change: inputs still see a const T&.

#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <deque>
#include <functional>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>

#include <fmt/format.h>

#include "pliant/idl/type_traits.hpp"
#include "pliant/runtime/clock.hpp"
#include "pliant/runtime/dds.hpp"
#include "pliant/runtime/local_delivery.hpp"

namespace pliant::runtime {

enum class PortDirection { kInput, kOutput };

/// What went wrong on a port. kNotPublished is not a fault of the wiring (a write while the
/// component is not active) and is not part of PortFaultCounts; it is reported once, too.
/// kNotPublished and kOversizeForSegment are reported once per port and not counted in the
/// status: the first is the lifecycle gate at work, the second a sizing hint (the sample went out).
enum class PortFault {
  kIncompatibleQos,
  kSampleLost,
  kSampleRejected,
  kDeadlineMissed,
  kWriteFailure,
  kNotPublished,
  kOversizeForSegment
};

/// "incompatible_qos", "samples_lost", ... (the ComponentStatus.PortFaults member names).
const char* to_string(PortFault fault);
/// "RELIABILITY_QOS_POLICY", "DURABILITY_QOS_POLICY", ... for a Fast DDS policy id.
std::string qos_policy_name(eprosima::fastdds::dds::QosPolicyId_t id);

/// A port's fault counters since it was constructed (see system::PortFaults).
struct PortFaultCounts {
  std::uint32_t incompatible_qos = 0;
  std::uint32_t samples_lost = 0;
  std::uint32_t samples_rejected = 0;
  std::uint32_t deadlines_missed = 0;
  std::uint32_t write_failures = 0;
  std::string last_fault;  ///< the newest fault, e.g. "incompatible QoS: RELIABILITY_QOS_POLICY ..."
  bool any() const {
    return incompatible_qos + samples_lost + samples_rejected + deadlines_missed + write_failures > 0;
  }
};

/// What the executor needs from any port, independent of its IDL type.
class PortBase {
 public:
  PortBase(std::string name, PortDirection direction, std::string type_name, std::string default_topic,
           std::string default_qos, std::string description)
      : name_(std::move(name)),
        direction_(direction),
        type_name_(std::move(type_name)),
        default_topic_(std::move(default_topic)),
        default_qos_(std::move(default_qos)),
        description_(std::move(description)),
        topic_(default_topic_),
        qos_(default_qos_) {}
  virtual ~PortBase() = default;
  PortBase(const PortBase&) = delete;
  PortBase& operator=(const PortBase&) = delete;

  const std::string& name() const { return name_; }
  PortDirection direction() const { return direction_; }
  const std::string& type_name() const { return type_name_; }
  const std::string& default_topic() const { return default_topic_; }
  const std::string& default_qos() const { return default_qos_; }
  const std::string& description() const { return description_; }
  /// Topic and QoS profile in use (the deployment's mapping, else the defaults).
  const std::string& topic() const { return topic_; }
  const std::string& qos() const { return qos_; }
  bool is_open() const { return open_; }
  /// Number of matched remote endpoints (writers for an input, readers for an output).
  int matched() const { return matched_.load(); }

  // Runtime side.
  void remap(std::string topic, std::string qos) {
    if (!topic.empty()) topic_ = std::move(topic);
    if (!qos.empty()) qos_ = std::move(qos);
  }
  virtual void open(DdsContext& dds, const Clock& clock, WakeSignal& wake) = 0;
  virtual void close() = 0;
  /// Inputs: takes every pending sample; runs the on-sample callback for each if `deliver`.
  /// Returns the number of samples taken.
  virtual std::size_t drain(bool deliver) { return 0; }
  /// Inputs: when the newest sample was taken without delivery (it arrived while the component
  /// was not active, e.g. a latched sample published before this component's activation), runs
  /// the on-sample callback on it once. Returns whether it did. Called on activation, so a
  /// latched input is never lost to the lifecycle's timing.
  virtual bool deliver_held() { return false; }
  bool has_pending() const { return pending_.load(); }
  /// Outputs: samples published so far (the lockstep clock counts them per round); 0 for inputs.
  virtual std::uint64_t samples_published() const { return 0; }
  /// Outputs: the largest serialised sample of the port's type (TopicDataType::m_typeSize:
  /// exact for bounded types, fastddsgen's 100 elements per unbounded sequence); 0 for inputs.
  /// Sizes the participant's shared-memory segment (dds.hpp, shm_segment_for_outputs).
  virtual std::size_t max_sample_bytes() const { return 0; }
  /// When set, new data is handed to this function on the DDS thread (which serialises it
  /// with the executor); otherwise the executor is woken to take it.
  void set_dispatcher(std::function<void(PortBase&)> dispatcher) { dispatcher_ = std::move(dispatcher); }

  /// Called for every fault, on the thread that saw it (a DDS thread, or the writer's), with
  /// `first` true for the first fault of that kind on this port. Must not block. Set before open.
  using FaultHandler = std::function<void(const PortBase& port, PortFault kind, const std::string& detail, bool first)>;
  void set_fault_handler(FaultHandler handler) { fault_handler_ = std::move(handler); }
  /// Snapshot of the fault counters (thread-safe).
  PortFaultCounts faults() const {
    std::lock_guard<std::mutex> lock(fault_mutex_);
    return faults_;
  }
  /// Outputs: publish only while *gate is true (the runner: active, or inside a lifecycle hook).
  /// Null (the default, e.g. a port used without the runner): always publish. Set before open.
  void set_publish_gate(const std::atomic<bool>* gate) { gate_ = gate; }

 protected:
  /// Counts `count` faults of `kind` and tells the fault handler. Fault path only.
  void record_fault(PortFault kind, std::uint32_t count, std::string detail) {
    if (count == 0) return;
    bool first = false;
    {
      std::lock_guard<std::mutex> lock(fault_mutex_);
      std::uint32_t* counter = nullptr;
      switch (kind) {
        case PortFault::kIncompatibleQos: counter = &faults_.incompatible_qos; break;
        case PortFault::kSampleLost: counter = &faults_.samples_lost; break;
        case PortFault::kSampleRejected: counter = &faults_.samples_rejected; break;
        case PortFault::kDeadlineMissed: counter = &faults_.deadlines_missed; break;
        case PortFault::kWriteFailure: counter = &faults_.write_failures; break;
        case PortFault::kNotPublished:
        case PortFault::kOversizeForSegment: break;
      }
      if (counter) {
        first = *counter == 0;
        *counter += count;
        faults_.last_fault = detail;
      } else {
        bool& reported = kind == PortFault::kNotPublished ? not_published_reported_ : oversize_reported_;
        first = !reported;
        reported = true;
      }
    }
    if (fault_handler_) fault_handler_(*this, kind, detail, first);
  }

  std::string name_;
  PortDirection direction_;
  std::string type_name_;
  std::string default_topic_;
  std::string default_qos_;
  std::string description_;
  std::string topic_;
  std::string qos_;
  bool open_ = false;
  std::atomic<int> matched_{0};
  std::atomic<bool> pending_{false};
  std::function<void(PortBase&)> dispatcher_;
  /// The common start of open(): the participant, clock and wake signal, and the port's local
  /// bus key ("<IDL name>/<sizeof>", LocalBus::type_key) for a type of `type_size` bytes.
  void attach(DdsContext& dds, const Clock& clock, WakeSignal& wake, std::size_t type_size) {
    dds_ = &dds;
    clock_ = &clock;
    wake_ = &wake;
    bus_ = &dds.local_bus();
    type_key_ = LocalBus::type_key(type_name_.c_str(), type_size);
  }

  DdsContext* dds_ = nullptr;
  const Clock* clock_ = nullptr;
  WakeSignal* wake_ = nullptr;
  LocalBus* bus_ = nullptr;
  std::string type_key_;
  const std::atomic<bool>* gate_ = nullptr;

 private:
  FaultHandler fault_handler_;
  mutable std::mutex fault_mutex_;
  PortFaultCounts faults_;
  bool not_published_reported_ = false, oversize_reported_ = false;
};

namespace detail {
// Samples that carry a pliant::common::Header get their sequence number (and, if unset,
// their stamp) filled by the output port.
template <class T, class = void>
struct HasHeader : std::false_type {};
template <class T>
struct HasHeader<T, std::void_t<decltype(std::declval<T&>().header().seq())>> : std::true_type {};

/// T's generated type support, made once per process: the ports ask it for T's key flag and
/// size bounds.
template <class T>
typename pliant::idl::TypeTraits<T>::PubSubType& type_support() {
  static typename pliant::idl::TypeTraits<T>::PubSubType type;
  return type;
}
/// Keyed types keep a history per instance; the local bus does not, so they go over DDS.
template <class T>
bool is_keyed() {
  return type_support<T>().m_isGetKeyDefined;
}
/// The serialized size a bounded T's DDS writer preallocates (fastddsgen's m_typeSize); 0 for
/// an unbounded T, whose writer sizes each sample's payload to fit.
template <class T>
std::uint32_t max_serialized_size() {
  const auto& type = type_support<T>();
  return type.is_bounded() ? type.m_typeSize : 0u;
}
/// The sample's serialized size (what DDS writes, encapsulation included).
template <class T>
std::uint32_t serialized_size(const T& sample) {
  // Fast DDS 2.9 takes a void*; the provider only reads the sample.
  return type_support<T>().getSerializedSizeProvider(const_cast<T*>(&sample))();
}
/// The sample's serialized size if it exceeds what its bounded type allows (DDS would refuse
/// the write), else nullopt.
template <class T>
std::optional<std::uint32_t> serialized_size_over_bound(const T& sample) {
  const std::uint32_t bound = max_serialized_size<T>();
  if (bound == 0) return std::nullopt;
  const std::uint32_t size = serialized_size(sample);
  if (size <= bound) return std::nullopt;
  return size;
}
}  // namespace detail

/// The part of an output port that does not depend on its IDL type (ports.cpp): the DDS
/// writer and its listener, the lifecycle gate, the local-delivery targets, the counters and
/// the fault reports. OutputPort<T> adds the typed write; keeping the rest out of the
/// template is what keeps a component's compile time from growing with its port types.
class OutputPortBase : public PortBase, private eprosima::fastdds::dds::DataWriterListener {
 public:
  ~OutputPortBase() override { close(); }
  /// Samples handed to DDS or to this participant's inputs.
  std::uint64_t published() const { return count_; }
  std::uint64_t samples_published() const override { return count_; }
  /// Writes not published because the component was not active.
  std::uint64_t suppressed() const { return suppressed_.load(std::memory_order_relaxed); }
  /// Data path counters: samples written to DDS (serialised), samples handed to inputs of
  /// this participant, copies made for them (write(T&) with such an input), writes that
  /// skipped DDS because every matched reader had it locally.
  std::uint64_t dds_writes() const { return dds_writes_.load(std::memory_order_relaxed); }
  std::uint64_t local_deliveries() const { return local_deliveries_.load(std::memory_order_relaxed); }
  std::uint64_t local_copies() const { return local_copies_.load(std::memory_order_relaxed); }
  std::uint64_t dds_skipped() const { return dds_skipped_.load(std::memory_order_relaxed); }
  void close() override;

 protected:
  OutputPortBase(std::string name, const char* type_name, std::string default_topic, std::string default_qos,
                 std::string description)
      : PortBase(std::move(name), PortDirection::kOutput, type_name, std::move(default_topic), std::move(default_qos),
                 std::move(description)) {}
  /// open() of a port of a type whose topic is `topic`; `keyed`, `type_size`: of that type.
  void open_writer(DdsContext& dds, const Clock& clock, WakeSignal& wake, eprosima::fastdds::dds::Topic* topic,
                   bool keyed, std::size_t type_size);
  /// Before a write: throws std::logic_error when the port is not open; false (counted and
  /// reported) while the lifecycle gate is closed.
  bool admit_write();
  /// Hands the sample to DDS; false (a write failure fault) when DDS refuses it.
  bool write_dds(void* sample);
  /// A sample of `size` bytes over the type's `bound` the local path refuses (as DDS would).
  void refuse_over_bound(std::uint32_t size, std::uint32_t bound);
  /// For a type with unbounded sequences: arms the check that a sample fits this participant's
  /// shared-memory segment (segment_fit_limit()); call after open_writer().
  void arm_segment_fit_check(bool unbounded);
  /// Serialised bytes above which a sample of an unbounded type is reported once
  /// (kOversizeForSegment); 0: nothing to check (bounded type, no SHM, or reported already).
  std::uint32_t segment_fit_limit() const { return segment_fit_limit_; }
  /// A sample of `size` bytes over segment_fit_limit(): reports it once, then stops checking.
  void report_oversize_for_segment(std::uint32_t size);
  // The inputs of this participant this writer delivers to: those of the bus whose DDS reader
  // DDS matched with this writer (so QoS compatibility, partitions and the like are DDS's
  // decision), and whether DDS is needed as well (a matched reader that is not such an input,
  // or one that wants the DDS copy too). Recomputed when the bus or the matches changed.
  void refresh_targets();
  /// Gives `sample` to every local target; `copied`: it is a copy made for them.
  void deliver_to_targets(const std::shared_ptr<const void>& sample, bool copied);
  bool needs_dds() const { return !local_ || dds_needed_; }
  bool delivers_locally() const { return local_; }
  bool has_targets() const { return !targets_.empty(); }
  void count_dds_skipped() { dds_skipped_.fetch_add(1, std::memory_order_relaxed); }
  void count_published() { ++count_; }
  std::int64_t now_ns() const { return clock_->now_ns(); }

 private:
  void on_publication_matched(eprosima::fastdds::dds::DataWriter*,
                              const eprosima::fastdds::dds::PublicationMatchedStatus& status) override;
  void on_offered_incompatible_qos(eprosima::fastdds::dds::DataWriter*,
                                   const eprosima::fastdds::dds::OfferedIncompatibleQosStatus& status) override;
  void on_offered_deadline_missed(eprosima::fastdds::dds::DataWriter*,
                                  const eprosima::fastdds::dds::OfferedDeadlineMissedStatus& status) override;

  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
  std::uint64_t count_ = 0;
  std::uint32_t segment_fit_limit_ = 0;
  std::atomic<std::uint64_t> suppressed_{0};

  // Local delivery. The write path (serialised by the component's lock) owns the snapshot.
  bool local_ = false;       // volatile, unkeyed: delivers to this participant's inputs
  bool dds_always_ = false;  // finite offered deadline
  bool dds_needed_ = true;
  std::vector<std::shared_ptr<LocalSink>> targets_;
  std::uint64_t sinks_version_ = 0, seen_match_version_ = 0;
  std::mutex match_mutex_;
  std::vector<eprosima::fastrtps::rtps::InstanceHandle_t> matched_readers_;
  std::atomic<std::uint64_t> match_version_{1};
  std::atomic<std::uint64_t> dds_writes_{0}, local_deliveries_{0}, local_copies_{0}, dds_skipped_{0};
};

template <class T>
class OutputPort final : public OutputPortBase {
 public:
  OutputPort(std::string name, std::string default_topic, std::string default_qos, std::string description)
      : OutputPortBase(std::move(name), pliant::idl::TypeTraits<T>::name, std::move(default_topic),
                       std::move(default_qos), std::move(description)) {}

  /// Publishes `sample`. If T has a Header, its seq is set to this port's count and a zero
  /// stamp is set to now. Throws std::logic_error when the port is not open (before
  /// configure): that is a bug in the component, not a run-time condition.
  /// Returns whether the sample went out. Not published, counted and reported once: a write
  /// while the component is not active (outside its lifecycle hooks: on_activate,
  /// on_deactivate, on_stop and on_finalize may still command a hold), and a write DDS
  /// refuses (a write failure fault: sample over the type's bounds, resource limits).
  /// Inputs of this participant get one shared copy of the sample (local_copies()).
  bool write(T& sample) { return publish(sample, false); }
  /// The same, but the sample's buffers go to this participant's inputs without a copy (a
  /// camera frame: 0 copies in a container). `sample` is left valid but unspecified (moved
  /// from when an input of this participant took it; else as it was).
  bool write(T&& sample) { return publish(sample, true); }
  /// The same for a sample the caller may not modify, for a type without a Header (nothing to
  /// stamp): a relay or filter republishes the sample its on-sample callback got without copying
  /// it first (a 64 KiB payload: one memcpy less per hop, docs/performance.md). DDS only reads
  /// it; inputs of this participant get a copy.
  template <class U = T, std::enable_if_t<std::is_same_v<U, T> && !detail::HasHeader<U>::value, int> = 0>
  bool write(const U& sample) {
    return publish(const_cast<T&>(sample), false);  // not modified: no header, not movable
  }

  /// For a type with unbounded sequences: the largest serialised sample this port may write,
  /// in bytes. The process's shared-memory segment is sized from it as from a bounded type's
  /// maximum (max_sample_bytes(), dds.hpp shm_segment_for_outputs); without it the segment
  /// counts fastddsgen's 100 elements per sequence, and a sample larger than a quarter of the
  /// segment is reported once (a warning naming the port and the sizes) and goes out in
  /// fragments that same-host readers may lose and wait to have repaired (p99 latency;
  /// docs/performance.md). Call in the component's constructor; ignored below the type's own
  /// estimate.
  OutputPort& set_max_sample_bytes(std::size_t bytes) {
    declared_max_sample_bytes_ = bytes;
    return *this;
  }

  void open(DdsContext& dds, const Clock& clock, WakeSignal& wake) override {
    open_writer(dds, clock, wake, dds.topic<T>(topic_), detail::is_keyed<T>(), sizeof(T));
    arm_segment_fit_check(detail::max_serialized_size<T>() == 0);
  }
  std::size_t max_sample_bytes() const override {
    return std::max<std::size_t>(detail::type_support<T>().m_typeSize, declared_max_sample_bytes_);
  }

 private:
  bool publish(T& sample, bool movable) {
    if (!admit_write()) return false;
    if constexpr (detail::HasHeader<T>::value) {
      sample.header().seq(published());
      if (sample.header().stamp_ns() == 0) sample.header().stamp_ns(now_ns());
    }
    if (delivers_locally()) refresh_targets();
    if (needs_dds()) {
      if (segment_fit_limit() != 0) {
        const std::uint32_t size = detail::serialized_size(sample);
        if (size > segment_fit_limit()) report_oversize_for_segment(size);
      }
      if (!write_dds(&sample)) return false;
    } else {
      // DDS refuses a sample over its type's bounds; the local path refuses it too, so the
      // writer learns it with or without a remote reader and a local reader never gets what a
      // remote one could not (RunnerFaults.RefusedWriteIsCountedAndReported).
      if (const auto size = detail::serialized_size_over_bound(sample)) {
        refuse_over_bound(*size, detail::max_serialized_size<T>());
        return false;
      }
      count_dds_skipped();
    }
    if (delivers_locally()) {
      // Again after the DDS write: a local reader that DDS reached (matched before the write)
      // is a target now, so it never drops a DDS copy it did not get locally.
      refresh_targets();
      if (has_targets()) {
        if (movable) deliver_to_targets(std::make_shared<const T>(std::move(sample)), false);
        else deliver_to_targets(std::make_shared<const T>(sample), true);
      }
    }
    count_published();
    return true;
  }

  std::size_t declared_max_sample_bytes_ = 0;
};

/// The part of an input port that does not depend on its IDL type (ports.cpp): the DDS reader
/// and its listener, the queue of samples handed over by this participant's writers (type
/// erased), arrival bookkeeping, counters and fault reports. InputPort<T> adds the typed take
/// and the callback.
class InputPortBase : public PortBase, private eprosima::fastdds::dds::DataReaderListener {
 public:
  ~InputPortBase() override { close(); }
  bool has_sample() const { return received_ > 0; }
  std::uint64_t received() const { return received_; }
  /// Deployment-clock time (ns) at which the newest sample was taken.
  std::int64_t latest_arrival_ns() const { return arrival_ns_; }
  /// Seconds since the newest sample arrived, on the deployment clock; +inf before any.
  double age_s() const {
    if (!received_) return std::numeric_limits<double>::infinity();
    return static_cast<double>(clock_->now_ns() - arrival_ns_) * 1e-9;
  }
  /// Stale: no sample yet, or the newest is older than max_age_s (deployment clock). This is
  /// the runtime's deadline: it holds in sim time too, where DDS deadlines (wall) would not.
  bool stale(double max_age_s) const { return age_s() > max_age_s; }
  /// Data path counters: samples taken from DDS (deserialised), samples an output of this
  /// participant handed over (local_delivery.hpp), DDS copies of those dropped unread, local
  /// samples overwritten in the queue before they were taken (KEEP_LAST depth, as DDS does).
  std::uint64_t dds_taken() const { return dds_taken_; }
  std::uint64_t local_taken() const { return local_taken_; }
  std::uint64_t dds_dropped() const { return dds_dropped_; }
  std::uint64_t local_overwritten() const { return local_overwritten_.load(std::memory_order_relaxed); }
  void close() override;

 protected:
  InputPortBase(std::string name, const char* type_name, std::string default_topic, std::string default_qos,
                std::string description)
      : PortBase(std::move(name), PortDirection::kInput, type_name, std::move(default_topic), std::move(default_qos),
                 std::move(description)) {}
  /// open() of a port of a type whose topic is `topic`; `keyed`, `type_size`: of that type;
  /// `scratch`: a T the DDS copies of local samples are dropped into when the registered type
  /// support cannot discard them.
  void open_reader(DdsContext& dds, const Clock& clock, WakeSignal& wake, eprosima::fastdds::dds::Topic* topic,
                   bool keyed, std::size_t type_size, void* scratch);
  /// Start of a drain (false: the port is not open).
  bool begin_drain();
  enum class LocalCopy { kNone, kDropped, kEnd };
  /// When the next untaken DDS sample is the DDS copy of one a writer of this participant
  /// handed over, drops it unread (kDropped); kEnd: no sample is left; kNone: take it.
  LocalCopy drop_local_copy(eprosima::fastdds::dds::SampleInfo& info);
  eprosima::fastdds::dds::DataReader* reader() const { return reader_; }
  void count_dds_taken() { ++dds_taken_; }
  /// Local samples queued now (a drain takes that many, no more).
  std::size_t local_queued();
  /// The oldest local sample, counted as taken; null when the queue is empty.
  std::shared_ptr<const void> pop_local();
  /// Bookkeeping of a sample taken now; `deliver`: its callback runs (else it is held).
  void note_taken(bool deliver) {
    ++received_;
    arrival_ns_ = clock_->now_ns();
    held_ = !deliver;
  }
  /// Clears and returns whether the newest sample was held (taken without its callback).
  bool release_held() {
    const bool was = held_;
    held_ = false;
    return was;
  }
  void throw_no_sample() const;

 private:
  static void deliver_local(void* self, const std::shared_ptr<const void>& sample);
  void on_data_available(eprosima::fastdds::dds::DataReader*) override;
  void on_subscription_matched(eprosima::fastdds::dds::DataReader*,
                               const eprosima::fastdds::dds::SubscriptionMatchedStatus& status) override;
  void on_requested_incompatible_qos(eprosima::fastdds::dds::DataReader*,
                                     const eprosima::fastdds::dds::RequestedIncompatibleQosStatus& status) override;
  void on_sample_lost(eprosima::fastdds::dds::DataReader*, const eprosima::fastdds::dds::SampleLostStatus& status) override;
  void on_sample_rejected(eprosima::fastdds::dds::DataReader*,
                          const eprosima::fastdds::dds::SampleRejectedStatus& status) override;
  void on_requested_deadline_missed(eprosima::fastdds::dds::DataReader*,
                                    const eprosima::fastdds::dds::RequestedDeadlineMissedStatus& status) override;

  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
  std::uint64_t received_ = 0;
  std::int64_t arrival_ns_ = 0;
  bool held_ = false;  // the newest sample was taken without running the callback

  // Local delivery (local_delivery.hpp).
  std::shared_ptr<LocalSink> sink_;  // null: keyed type, DDS only
  std::mutex local_mutex_;           // the queue: writers' threads push, the drain pops
  std::deque<std::shared_ptr<const void>> local_queue_;
  std::size_t local_depth_ = 1;
  bool local_keep_all_ = false;
  std::atomic<std::uint64_t> local_overwritten_{0};
  std::uint64_t bus_version_seen_ = 0;
  bool local_sources_ = false;
  void* discard_target_ = nullptr;
  std::uint64_t dds_taken_ = 0, local_taken_ = 0, dds_dropped_ = 0;
};

template <class T>
class InputPort final : public InputPortBase {
 public:
  using Callback = std::function<void(const T&)>;
  InputPort(std::string name, std::string default_topic, std::string default_qos, std::string description)
      : InputPortBase(std::move(name), pliant::idl::TypeTraits<T>::name, std::move(default_topic),
                      std::move(default_qos), std::move(description)) {}
  // The reader goes before this class's members (its listener may be running a drain).
  ~InputPort() override { close(); }

  /// The newest sample. Throws std::logic_error if none has arrived (check has_sample()).
  /// The reference is valid until the next sample is taken (the next drain of this port).
  const T& latest() const {
    if (!has_sample()) throw_no_sample();
    return *latest_;
  }

  // Runtime side.
  void set_callback(Callback cb) { callback_ = std::move(cb); }
  bool has_callback() const { return static_cast<bool>(callback_); }

  void open(DdsContext& dds, const Clock& clock, WakeSignal& wake) override {
    open_reader(dds, clock, wake, dds.topic<T>(topic_), detail::is_keyed<T>(), sizeof(T), &discard_scratch_);
  }
  std::size_t drain(bool deliver) override {
    if (!begin_drain()) return 0;
    std::size_t n = 0;
    eprosima::fastdds::dds::SampleInfo info;
    for (;;) {
      const LocalCopy copy = drop_local_copy(info);
      if (copy == LocalCopy::kEnd) break;
      if (copy == LocalCopy::kDropped) continue;
      std::shared_ptr<T> buffer = free_buffer();
      if (reader()->take_next_sample(buffer.get(), &info) != ReturnCode_t::RETCODE_OK) break;
      if (!info.valid_data) continue;
      count_dds_taken();
      n += take(std::move(buffer), deliver);
    }
    // Samples handed over by writers of this participant; as many as were queued when we got
    // here (more arriving meanwhile set pending_ again).
    for (std::size_t queued = local_queued(); queued > 0; --queued) {
      std::shared_ptr<const void> sample = pop_local();
      if (!sample) break;
      const T* typed = static_cast<const T*>(sample.get());
      n += take(std::shared_ptr<const T>(std::move(sample), typed), deliver);
    }
    return n;
  }
  bool deliver_held() override {
    if (!release_held() || !callback_) return false;
    const std::shared_ptr<const T> keep = latest_;  // alive even if the callback takes more
    callback_(*keep);
    return true;
  }

 private:
  std::size_t take(std::shared_ptr<const T> sample, bool deliver) {
    latest_ = std::move(sample);
    note_taken(deliver);
    if (deliver && callback_) {
      const std::shared_ptr<const T> keep = latest_;  // a nested drain may replace latest_
      callback_(*keep);
    }
    return 1;
  }
  // A sample to take from DDS into: one of two reused buffers (their sequences keep their
  // capacity, as the single scratch sample did), not the one latest_ holds.
  std::shared_ptr<T> free_buffer() {
    for (auto& b : buffers_) {
      if (!b) b = std::make_shared<T>();
      if (b.use_count() == 1) return b;
    }
    return std::make_shared<T>();  // both in use (a callback nested in a drain): a fresh one
  }

  std::shared_ptr<const T> latest_;
  std::shared_ptr<T> buffers_[2];
  Callback callback_;
  T discard_scratch_{};  // the drop target when the registered type support is not a DiscardingType
};

}  // namespace pliant::runtime
