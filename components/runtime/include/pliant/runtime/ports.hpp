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
enum class PortFault { kIncompatibleQos, kSampleLost, kSampleRejected, kDeadlineMissed, kWriteFailure, kNotPublished };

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
        case PortFault::kNotPublished: break;
      }
      if (counter) {
        first = *counter == 0;
        *counter += count;
        faults_.last_fault = detail;
      } else {
        first = !not_published_reported_;
        not_published_reported_ = true;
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
  DdsContext* dds_ = nullptr;
  const Clock* clock_ = nullptr;
  WakeSignal* wake_ = nullptr;
  const std::atomic<bool>* gate_ = nullptr;

 private:
  FaultHandler fault_handler_;
  mutable std::mutex fault_mutex_;
  PortFaultCounts faults_;
  bool not_published_reported_ = false;
};

namespace detail {
// Samples that carry a pliant::common::Header get their sequence number (and, if unset,
// their stamp) filled by the output port.
template <class T, class = void>
struct HasHeader : std::false_type {};
template <class T>
struct HasHeader<T, std::void_t<decltype(std::declval<T&>().header().seq())>> : std::true_type {};

/// Keyed types keep a history per instance; the local bus does not, so they go over DDS.
template <class T>
bool is_keyed() {
  typename pliant::idl::TypeTraits<T>::PubSubType type;
  return type.m_isGetKeyDefined;
}
inline bool finite(const eprosima::fastrtps::Duration_t& d) { return !(d == eprosima::fastrtps::c_TimeInfinite); }

/// The serialized size a bounded T's DDS writer preallocates (fastddsgen's m_typeSize); 0 for
/// an unbounded T, whose writer sizes each sample's payload to fit.
template <class T>
std::uint32_t max_serialized_size() {
  static const std::uint32_t size = [] {
    typename pliant::idl::TypeTraits<T>::PubSubType type;
    return type.is_bounded() ? type.m_typeSize : 0u;
  }();
  return size;
}
/// The sample's serialized size if it exceeds what its bounded type allows (DDS would refuse
/// the write), else nullopt.
template <class T>
std::optional<std::uint32_t> serialized_size_over_bound(const T& sample) {
  const std::uint32_t bound = max_serialized_size<T>();
  if (bound == 0) return std::nullopt;
  static typename pliant::idl::TypeTraits<T>::PubSubType type;
  const std::uint32_t size = type.getSerializedSizeProvider(const_cast<T*>(&sample))();
  if (size <= bound) return std::nullopt;
  return size;
}
}  // namespace detail

template <class T>
class OutputPort final : public PortBase, private eprosima::fastdds::dds::DataWriterListener {
 public:
  OutputPort(std::string name, std::string default_topic, std::string default_qos, std::string description)
      : PortBase(std::move(name), PortDirection::kOutput, pliant::idl::TypeTraits<T>::name, std::move(default_topic),
                 std::move(default_qos), std::move(description)) {}
  ~OutputPort() override { close(); }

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

  void open(DdsContext& dds, const Clock& clock, WakeSignal& wake) override {
    dds_ = &dds;
    clock_ = &clock;
    wake_ = &wake;
    auto* topic = dds.topic<T>(topic_);
    using eprosima::fastdds::dds::StatusMask;
    const auto qos = dds.writer_qos(qos_);
    // Local delivery needs a volatile writer: a TRANSIENT_LOCAL one's late readers get its
    // history from DDS and could not tell it from what they got locally.
    local_ = dds.local_delivery() && qos.durability().kind == eprosima::fastdds::dds::VOLATILE_DURABILITY_QOS &&
             !detail::is_keyed<T>();
    dds_always_ = detail::finite(qos.deadline().period);  // the offered deadline needs DDS writes
    bus_ = &dds.local_bus();
    type_key_ = LocalBus::type_key(pliant::idl::TypeTraits<T>::name, sizeof(T));
    writer_ = dds.create_writer(topic, qos_, this,
                                StatusMask::publication_matched() << StatusMask::offered_incompatible_qos()
                                                                  << StatusMask::offered_deadline_missed());
    if (local_) bus_->add_source(topic_, type_key_, writer_->get_instance_handle());
    sinks_version_ = 0;
    open_ = true;
  }
  void close() override {
    if (!open_) return;
    dds_->delete_writer(writer_);
    writer_ = nullptr;
    targets_.clear();
    open_ = false;
  }

 private:
  bool publish(T& sample, bool movable) {
    if (!open_) throw std::logic_error(fmt::format("output port '{}' written before configure", name_));
    if (gate_ && !gate_->load(std::memory_order_acquire)) {
      suppressed_.fetch_add(1, std::memory_order_relaxed);
      record_fault(PortFault::kNotPublished, 1,
                   fmt::format("write while the component is not active: not published on '{}' (counted)", topic_));
      return false;
    }
    if constexpr (detail::HasHeader<T>::value) {
      sample.header().seq(count_);
      if (sample.header().stamp_ns() == 0) sample.header().stamp_ns(clock_->now_ns());
    }
    if (local_) refresh_targets();
    if (!local_ || dds_needed_) {
      if (!writer_->write(&sample)) {
        record_fault(PortFault::kWriteFailure, 1, fmt::format("write failed: DDS refused a sample on '{}'", topic_));
        return false;
      }
      dds_writes_.fetch_add(1, std::memory_order_relaxed);
    } else {
      // DDS refuses a sample over its type's bounds; the local path refuses it too, so the
      // writer learns it with or without a remote reader and a local reader never gets what a
      // remote one could not (RunnerFaults.RefusedWriteIsCountedAndReported).
      if (const auto size = detail::serialized_size_over_bound(sample)) {
        record_fault(PortFault::kWriteFailure, 1,
                     fmt::format("write failed: a sample of {} bytes exceeds the {} bytes of type {} on '{}'", *size,
                                 detail::max_serialized_size<T>(), type_name_, topic_));
        return false;
      }
      dds_skipped_.fetch_add(1, std::memory_order_relaxed);
    }
    if (local_) {
      // Again after the DDS write: a local reader that DDS reached (matched before the write)
      // is a target now, so it never drops a DDS copy it did not get locally.
      refresh_targets();
      if (!targets_.empty()) {
        std::shared_ptr<const void> shared;
        if (movable) {
          shared = std::make_shared<const T>(std::move(sample));
        } else {
          shared = std::make_shared<const T>(sample);
          local_copies_.fetch_add(1, std::memory_order_relaxed);
        }
        for (const auto& t : targets_) LocalBus::deliver(*t, shared);
        local_deliveries_.fetch_add(targets_.size(), std::memory_order_relaxed);
      }
    }
    ++count_;
    return true;
  }

  // The inputs of this participant this writer delivers to: those of the bus whose DDS reader
  // DDS matched with this writer (so QoS compatibility, partitions and the like are DDS's
  // decision), and whether DDS is needed as well (a matched reader that is not such an input,
  // or one that wants the DDS copy too). Recomputed when the bus or the matches changed.
  void refresh_targets() {
    const std::uint64_t v = bus_->version();
    const std::uint64_t m = match_version_.load(std::memory_order_acquire);
    if (v == sinks_version_ && m == seen_match_version_) return;
    sinks_version_ = v;
    seen_match_version_ = m;
    std::vector<eprosima::fastrtps::rtps::InstanceHandle_t> matched;
    {
      std::lock_guard<std::mutex> lock(match_mutex_);
      matched = matched_readers_;
    }
    targets_.clear();
    bool dds = dds_always_;
    const auto sinks = bus_->sinks(topic_, type_key_);
    for (const auto& r : matched) {
      auto it = std::find_if(sinks.begin(), sinks.end(), [&](const LocalBus::SinkRef& s) { return s.reader == r; });
      if (it == sinks.end()) {
        dds = true;  // another process, a tool, a raw DDS reader of this participant
        continue;
      }
      if (it->wants_dds) dds = true;
      targets_.push_back(it->sink);
    }
    dds_needed_ = dds;
  }

  void on_publication_matched(eprosima::fastdds::dds::DataWriter*,
                              const eprosima::fastdds::dds::PublicationMatchedStatus& status) override {
    {
      std::lock_guard<std::mutex> lock(match_mutex_);
      auto& v = matched_readers_;
      if (status.current_count_change > 0) {
        if (std::find(v.begin(), v.end(), status.last_subscription_handle) == v.end())
          v.push_back(status.last_subscription_handle);
      } else if (status.current_count_change < 0) {
        v.erase(std::remove(v.begin(), v.end(), status.last_subscription_handle), v.end());
      }
      match_version_.fetch_add(1, std::memory_order_acq_rel);
    }
    matched_ = status.current_count;
    if (wake_) wake_->notify();
  }
  void on_offered_incompatible_qos(eprosima::fastdds::dds::DataWriter*,
                                   const eprosima::fastdds::dds::OfferedIncompatibleQosStatus& status) override {
    record_fault(PortFault::kIncompatibleQos, status.total_count_change,
                 fmt::format("incompatible QoS: {} (a reader of '{}' requests more than profile '{}' offers)",
                             qos_policy_name(status.last_policy_id), topic_, qos_));
  }
  void on_offered_deadline_missed(eprosima::fastdds::dds::DataWriter*,
                                  const eprosima::fastdds::dds::OfferedDeadlineMissedStatus& status) override {
    record_fault(PortFault::kDeadlineMissed, status.total_count_change,
                 fmt::format("deadline missed: no write on '{}' within the offered deadline", topic_));
  }
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
  std::uint64_t count_ = 0;
  std::atomic<std::uint64_t> suppressed_{0};

  // Local delivery. The write path (serialised by the component's lock) owns the snapshot.
  LocalBus* bus_ = nullptr;
  std::string type_key_;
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
class InputPort final : public PortBase, private eprosima::fastdds::dds::DataReaderListener {
 public:
  using Callback = std::function<void(const T&)>;
  InputPort(std::string name, std::string default_topic, std::string default_qos, std::string description)
      : PortBase(std::move(name), PortDirection::kInput, pliant::idl::TypeTraits<T>::name, std::move(default_topic),
                 std::move(default_qos), std::move(description)) {}
  ~InputPort() override { close(); }

  bool has_sample() const { return received_ > 0; }
  /// The newest sample. Throws std::logic_error if none has arrived (check has_sample()).
  /// The reference is valid until the next sample is taken (the next drain of this port).
  const T& latest() const {
    if (!received_) throw std::logic_error(fmt::format("input port '{}' has no sample yet", name_));
    return *latest_;
  }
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

  // Runtime side.
  void set_callback(Callback cb) { callback_ = std::move(cb); }
  bool has_callback() const { return static_cast<bool>(callback_); }

  void open(DdsContext& dds, const Clock& clock, WakeSignal& wake) override {
    dds_ = &dds;
    clock_ = &clock;
    wake_ = &wake;
    auto* topic = dds.topic<T>(topic_);
    using eprosima::fastdds::dds::StatusMask;
    bus_ = &dds.local_bus();
    type_key_ = LocalBus::type_key(pliant::idl::TypeTraits<T>::name, sizeof(T));
    discard_target_ = bus_->discarding(type_name_) ? bus_->discard_marker() : static_cast<void*>(&discard_scratch_);
    bus_version_seen_ = 0;
    const auto qos = dds.reader_qos(qos_);
    if (dds.local_delivery() && !detail::is_keyed<T>()) {
      namespace fdds = eprosima::fastdds::dds;
      if (qos.history().kind == fdds::KEEP_LAST_HISTORY_QOS) {
        local_depth_ = static_cast<std::size_t>(std::max(1, qos.history().depth));
        local_keep_all_ = false;
      } else {
        const int n = qos.resource_limits().max_samples_per_instance > 0 ? qos.resource_limits().max_samples_per_instance
                                                                         : qos.resource_limits().max_samples;
        local_depth_ = n > 0 ? static_cast<std::size_t>(n) : std::numeric_limits<std::size_t>::max();
        local_keep_all_ = true;
      }
      sink_ = std::make_shared<LocalSink>();
      sink_->type_key = type_key_;
      sink_->wants_dds = detail::finite(qos.deadline().period);  // only DDS samples feed its deadline
      sink_->port = this;
      sink_->deliver = &InputPort::deliver_local;
      bus_->add_sink(topic_, sink_);
    }
    reader_ = dds.create_reader(topic, qos_, this,
                                StatusMask::data_available() << StatusMask::subscription_matched()
                                                             << StatusMask::requested_incompatible_qos()
                                                             << StatusMask::sample_lost() << StatusMask::sample_rejected()
                                                             << StatusMask::requested_deadline_missed());
    if (sink_) bus_->set_reader(sink_, reader_->get_instance_handle());
    open_ = true;
  }
  void close() override {
    if (!open_) return;
    if (sink_) {
      bus_->remove_sink(topic_, sink_);
      sink_.reset();
    }
    dds_->delete_reader(reader_);
    reader_ = nullptr;
    {
      std::lock_guard<std::mutex> lock(local_mutex_);
      local_queue_.clear();
    }
    open_ = false;
  }
  std::size_t drain(bool deliver) override {
    if (!open_) return 0;
    pending_ = false;
    std::size_t n = 0;
    namespace fdds = eprosima::fastdds::dds;
    fdds::SampleInfo info;
    if (bus_version_seen_ != bus_->version()) {
      bus_version_seen_ = bus_->version();
      local_sources_ = bus_->has_sources(topic_);
    }
    for (;;) {
      if (local_sources_) {
        // The DDS copy of a sample a writer of this participant already handed over: dropped
        // without deserialising it (DiscardingType).
        if (reader_->get_first_untaken_info(&info) != ReturnCode_t::RETCODE_OK) break;
        if (info.valid_data && bus_->is_source(topic_, type_key_, info.publication_handle)) {
          const auto from = info.publication_handle;
          if (reader_->take_next_sample(discard_target_, &info) != ReturnCode_t::RETCODE_OK) break;
          if (info.publication_handle == from) {
            ++dds_dropped_;
          } else {  // the history moved under us (KEEP_LAST overflow): that sample is gone
            record_fault(PortFault::kSampleLost, 1,
                         fmt::format("samples lost on '{}': one replaced while its local copy was dropped", topic_));
          }
          continue;
        }
      }
      std::shared_ptr<T> buffer = free_buffer();
      if (reader_->take_next_sample(buffer.get(), &info) != ReturnCode_t::RETCODE_OK) break;
      if (!info.valid_data) continue;
      ++dds_taken_;
      n += take(std::move(buffer), deliver);
    }
    // Samples handed over by writers of this participant; as many as were queued when we got
    // here (more arriving meanwhile set pending_ again).
    std::size_t queued;
    {
      std::lock_guard<std::mutex> lock(local_mutex_);
      queued = local_queue_.size();
    }
    for (; queued > 0; --queued) {
      std::shared_ptr<const T> sample;
      {
        std::lock_guard<std::mutex> lock(local_mutex_);
        if (local_queue_.empty()) break;
        sample = std::move(local_queue_.front());
        local_queue_.pop_front();
      }
      ++local_taken_;
      n += take(std::move(sample), deliver);
    }
    return n;
  }
  bool deliver_held() override {
    if (!held_) return false;
    held_ = false;
    if (!callback_) return false;
    const std::shared_ptr<const T> keep = latest_;  // alive even if the callback takes more
    callback_(*keep);
    return true;
  }

 private:
  std::size_t take(std::shared_ptr<const T> sample, bool deliver) {
    latest_ = std::move(sample);
    ++received_;
    arrival_ns_ = clock_->now_ns();
    held_ = !deliver;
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
  static void deliver_local(void* self, const std::shared_ptr<const void>& sample) {
    auto* port = static_cast<InputPort*>(self);
    bool rejected = false;
    {
      std::lock_guard<std::mutex> lock(port->local_mutex_);
      if (port->local_queue_.size() >= port->local_depth_) {
        if (port->local_keep_all_) {
          rejected = true;
        } else {
          port->local_queue_.pop_front();  // KEEP_LAST: the oldest goes, as in the DDS history
          port->local_overwritten_.fetch_add(1, std::memory_order_relaxed);
        }
      }
      if (!rejected) port->local_queue_.push_back(std::shared_ptr<const T>(sample, static_cast<const T*>(sample.get())));
    }
    if (rejected) {
      port->record_fault(PortFault::kSampleRejected, 1,
                         fmt::format("samples rejected on '{}': resource limit max_samples of profile '{}'",
                                     port->topic_, port->qos_));
    }
    port->on_data_available(nullptr);
  }

  void on_data_available(eprosima::fastdds::dds::DataReader*) override {
    pending_ = true;
    if (dispatcher_) dispatcher_(*this);
    else if (wake_) wake_->notify();
  }
  void on_subscription_matched(eprosima::fastdds::dds::DataReader*,
                               const eprosima::fastdds::dds::SubscriptionMatchedStatus& status) override {
    matched_ = status.current_count;
    if (wake_) wake_->notify();
  }
  void on_requested_incompatible_qos(eprosima::fastdds::dds::DataReader*,
                                     const eprosima::fastdds::dds::RequestedIncompatibleQosStatus& status) override {
    record_fault(PortFault::kIncompatibleQos, status.total_count_change,
                 fmt::format("incompatible QoS: {} (a writer of '{}' offers less than profile '{}' requests)",
                             qos_policy_name(status.last_policy_id), topic_, qos_));
  }
  void on_sample_lost(eprosima::fastdds::dds::DataReader*, const eprosima::fastdds::dds::SampleLostStatus& status) override {
    record_fault(PortFault::kSampleLost, status.total_count_change,
                 fmt::format("samples lost on '{}': {} in total", topic_, status.total_count));
  }
  void on_sample_rejected(eprosima::fastdds::dds::DataReader*,
                          const eprosima::fastdds::dds::SampleRejectedStatus& status) override {
    namespace fdds = eprosima::fastdds::dds;
    const char* why = status.last_reason == fdds::REJECTED_BY_INSTANCES_LIMIT ? "max_instances"
                      : status.last_reason == fdds::REJECTED_BY_SAMPLES_LIMIT ? "max_samples"
                                                                              : "max_samples_per_instance";
    record_fault(PortFault::kSampleRejected, status.total_count_change,
                 fmt::format("samples rejected on '{}': resource limit {} of profile '{}'", topic_, why, qos_));
  }
  void on_requested_deadline_missed(eprosima::fastdds::dds::DataReader*,
                                    const eprosima::fastdds::dds::RequestedDeadlineMissedStatus& status) override {
    record_fault(PortFault::kDeadlineMissed, status.total_count_change,
                 fmt::format("deadline missed: no sample on '{}' within the requested deadline", topic_));
  }

  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
  std::shared_ptr<const T> latest_;
  std::shared_ptr<T> buffers_[2];
  std::uint64_t received_ = 0;
  std::int64_t arrival_ns_ = 0;
  bool held_ = false;  // latest_ was taken without running the callback
  Callback callback_;

  // Local delivery (local_delivery.hpp).
  LocalBus* bus_ = nullptr;
  std::string type_key_;
  std::shared_ptr<LocalSink> sink_;  // null: keyed type, DDS only
  std::mutex local_mutex_;           // the queue: writers' threads push, the drain pops
  std::deque<std::shared_ptr<const T>> local_queue_;
  std::size_t local_depth_ = 1;
  bool local_keep_all_ = false;
  std::atomic<std::uint64_t> local_overwritten_{0};
  std::uint64_t bus_version_seen_ = 0;
  bool local_sources_ = false;
  void* discard_target_ = nullptr;
  T discard_scratch_{};  // the drop target when the registered type support is not a DiscardingType
  std::uint64_t dds_taken_ = 0, local_taken_ = 0, dds_dropped_ = 0;
};

}  // namespace pliant::runtime
