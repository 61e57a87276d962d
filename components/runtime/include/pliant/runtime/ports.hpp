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

#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include <atomic>
#include <cstdint>
#include <functional>
#include <limits>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>

#include <fmt/format.h>

#include "pliant/idl/type_traits.hpp"
#include "pliant/runtime/clock.hpp"
#include "pliant/runtime/dds.hpp"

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
  bool write(T& sample) {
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
    if (!writer_->write(&sample)) {
      record_fault(PortFault::kWriteFailure, 1, fmt::format("write failed: DDS refused a sample on '{}'", topic_));
      return false;
    }
    ++count_;
    return true;
  }
  /// Samples handed to DDS.
  std::uint64_t published() const { return count_; }
  /// Writes not published because the component was not active.
  std::uint64_t suppressed() const { return suppressed_.load(std::memory_order_relaxed); }

  void open(DdsContext& dds, const Clock& clock, WakeSignal& wake) override {
    dds_ = &dds;
    clock_ = &clock;
    wake_ = &wake;
    auto* topic = dds.topic<T>(topic_);
    using eprosima::fastdds::dds::StatusMask;
    writer_ = dds.create_writer(topic, qos_, this,
                                StatusMask::publication_matched() << StatusMask::offered_incompatible_qos()
                                                                  << StatusMask::offered_deadline_missed());
    open_ = true;
  }
  void close() override {
    if (!open_) return;
    dds_->delete_writer(writer_);
    writer_ = nullptr;
    open_ = false;
  }

 private:
  void on_publication_matched(eprosima::fastdds::dds::DataWriter*,
                              const eprosima::fastdds::dds::PublicationMatchedStatus& status) override {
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
  const T& latest() const {
    if (!received_) throw std::logic_error(fmt::format("input port '{}' has no sample yet", name_));
    return latest_;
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

  // Runtime side.
  void set_callback(Callback cb) { callback_ = std::move(cb); }
  bool has_callback() const { return static_cast<bool>(callback_); }

  void open(DdsContext& dds, const Clock& clock, WakeSignal& wake) override {
    dds_ = &dds;
    clock_ = &clock;
    wake_ = &wake;
    auto* topic = dds.topic<T>(topic_);
    using eprosima::fastdds::dds::StatusMask;
    reader_ = dds.create_reader(topic, qos_, this,
                                StatusMask::data_available() << StatusMask::subscription_matched()
                                                             << StatusMask::requested_incompatible_qos()
                                                             << StatusMask::sample_lost() << StatusMask::sample_rejected()
                                                             << StatusMask::requested_deadline_missed());
    open_ = true;
  }
  void close() override {
    if (!open_) return;
    dds_->delete_reader(reader_);
    reader_ = nullptr;
    open_ = false;
  }
  std::size_t drain(bool deliver) override {
    if (!open_) return 0;
    pending_ = false;
    std::size_t n = 0;
    eprosima::fastdds::dds::SampleInfo info;
    while (reader_->take_next_sample(&scratch_, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      std::swap(latest_, scratch_);
      ++received_;
      ++n;
      arrival_ns_ = clock_->now_ns();
      held_ = !deliver;
      if (deliver && callback_) callback_(latest_);
    }
    return n;
  }
  bool deliver_held() override {
    if (!held_) return false;
    held_ = false;
    if (!callback_) return false;
    callback_(latest_);
    return true;
  }

 private:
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
  T latest_{};
  T scratch_{};
  std::uint64_t received_ = 0;
  std::int64_t arrival_ns_ = 0;
  bool held_ = false;  // latest_ was taken without running the callback
  Callback callback_;
};

}  // namespace pliant::runtime
