#include "pliant/runtime/ports.hpp"

namespace pliant::runtime {

const char* to_string(PortFault fault) {
  switch (fault) {
    case PortFault::kIncompatibleQos: return "incompatible_qos";
    case PortFault::kSampleLost: return "samples_lost";
    case PortFault::kSampleRejected: return "samples_rejected";
    case PortFault::kDeadlineMissed: return "deadlines_missed";
    case PortFault::kWriteFailure: return "write_failures";
    case PortFault::kNotPublished: return "not_published";
    case PortFault::kOversizeForSegment: return "oversize_for_segment";
  }
  return "?";
}

std::string qos_policy_name(eprosima::fastdds::dds::QosPolicyId_t id) {
  namespace d = eprosima::fastdds::dds;
  switch (id) {
    case d::DURABILITY_QOS_POLICY_ID: return "DURABILITY_QOS_POLICY";
    case d::PRESENTATION_QOS_POLICY_ID: return "PRESENTATION_QOS_POLICY";
    case d::DEADLINE_QOS_POLICY_ID: return "DEADLINE_QOS_POLICY";
    case d::LATENCYBUDGET_QOS_POLICY_ID: return "LATENCYBUDGET_QOS_POLICY";
    case d::OWNERSHIP_QOS_POLICY_ID: return "OWNERSHIP_QOS_POLICY";
    case d::LIVELINESS_QOS_POLICY_ID: return "LIVELINESS_QOS_POLICY";
    case d::PARTITION_QOS_POLICY_ID: return "PARTITION_QOS_POLICY";
    case d::RELIABILITY_QOS_POLICY_ID: return "RELIABILITY_QOS_POLICY";
    case d::DESTINATIONORDER_QOS_POLICY_ID: return "DESTINATIONORDER_QOS_POLICY";
    case d::DATAREPRESENTATION_QOS_POLICY_ID: return "DATAREPRESENTATION_QOS_POLICY";
    case d::TYPECONSISTENCYENFORCEMENT_QOS_POLICY_ID: return "TYPECONSISTENCYENFORCEMENT_QOS_POLICY";
    case d::DISABLEPOSITIVEACKS_QOS_POLICY_ID: return "DISABLEPOSITIVEACKS_QOS_POLICY";
    default: return "QOS_POLICY_" + std::to_string(static_cast<int>(id));
  }
}

}  // namespace pliant::runtime

namespace pliant::runtime {

namespace fdds = eprosima::fastdds::dds;

namespace {
bool finite(const eprosima::fastrtps::Duration_t& d) { return !(d == eprosima::fastrtps::c_TimeInfinite); }
}  // namespace

// ---------------------------------------------------------------------------------------
// OutputPortBase

void OutputPortBase::open_writer(DdsContext& dds, const Clock& clock, WakeSignal& wake, fdds::Topic* topic, bool keyed,
                                 std::size_t type_size) {
  attach(dds, clock, wake, type_size);
  const auto qos = dds.writer_qos(qos_);
  // Local delivery needs a volatile writer: a TRANSIENT_LOCAL one's late readers get its
  // history from DDS and could not tell it from what they got locally.
  local_ = dds.local_delivery() && qos.durability().kind == fdds::VOLATILE_DURABILITY_QOS && !keyed;
  dds_always_ = finite(qos.deadline().period);  // the offered deadline needs DDS writes
  writer_ = dds.create_writer(topic, qos_, this,
                              fdds::StatusMask::publication_matched() << fdds::StatusMask::offered_incompatible_qos()
                                                                      << fdds::StatusMask::offered_deadline_missed());
  if (local_) bus_->add_source(topic_, type_key_, writer_->get_instance_handle());
  sinks_version_ = 0;
  open_ = true;
}

void OutputPortBase::close() {
  if (!open_) return;
  dds_->delete_writer(writer_);
  writer_ = nullptr;
  targets_.clear();
  open_ = false;
}

bool OutputPortBase::admit_write() {
  if (!open_) throw std::logic_error(fmt::format("output port '{}' written before configure", name_));
  if (gate_ && !gate_->load(std::memory_order_acquire)) {
    suppressed_.fetch_add(1, std::memory_order_relaxed);
    record_fault(PortFault::kNotPublished, 1,
                 fmt::format("write while the component is not active: not published on '{}' (counted)", topic_));
    return false;
  }
  return true;
}

bool OutputPortBase::write_dds(void* sample) {
  if (!writer_->write(sample)) {
    record_fault(PortFault::kWriteFailure, 1, fmt::format("write failed: DDS refused a sample on '{}'", topic_));
    return false;
  }
  dds_writes_.fetch_add(1, std::memory_order_relaxed);
  return true;
}

void OutputPortBase::refuse_over_bound(std::uint32_t size, std::uint32_t bound) {
  record_fault(PortFault::kWriteFailure, 1,
               fmt::format("write failed: a sample of {} bytes exceeds the {} bytes of type {} on '{}'", size, bound,
                           type_name_, topic_));
}

void OutputPortBase::arm_segment_fit_check(bool unbounded) {
  // The segment is sized for four of the largest samples in flight (shm_segment_for_outputs).
  segment_fit_limit_ = unbounded ? dds_->shm_segment_size() / 4 : 0;
}

void OutputPortBase::report_oversize_for_segment(std::uint32_t size) {
  segment_fit_limit_ = 0;
  record_fault(PortFault::kOversizeForSegment, 1,
               fmt::format("a sample of {} bytes (type {}, topic '{}') exceeds a quarter of this process's {} KiB "
                           "shared-memory segment, sized from its outputs' largest samples: same-host readers may "
                           "lose its fragments and wait for repairs. Declare the port's largest sample "
                           "(OutputPort::set_max_sample_bytes) or set PLIANT_SHM_SEGMENT_SIZE for this process",
                           size, type_name_, topic_, dds_->shm_segment_size() / 1024));
}

void OutputPortBase::refresh_targets() {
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

void OutputPortBase::deliver_to_targets(const std::shared_ptr<const void>& sample, bool copied) {
  if (copied) local_copies_.fetch_add(1, std::memory_order_relaxed);
  for (const auto& t : targets_) LocalBus::deliver(*t, sample);
  local_deliveries_.fetch_add(targets_.size(), std::memory_order_relaxed);
}

void OutputPortBase::on_publication_matched(fdds::DataWriter*, const fdds::PublicationMatchedStatus& status) {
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

void OutputPortBase::on_offered_incompatible_qos(fdds::DataWriter*, const fdds::OfferedIncompatibleQosStatus& status) {
  record_fault(PortFault::kIncompatibleQos, status.total_count_change,
               fmt::format("incompatible QoS: {} (a reader of '{}' requests more than profile '{}' offers)",
                           qos_policy_name(status.last_policy_id), topic_, qos_));
}

void OutputPortBase::on_offered_deadline_missed(fdds::DataWriter*, const fdds::OfferedDeadlineMissedStatus& status) {
  record_fault(PortFault::kDeadlineMissed, status.total_count_change,
               fmt::format("deadline missed: no write on '{}' within the offered deadline", topic_));
}

// ---------------------------------------------------------------------------------------
// InputPortBase

void InputPortBase::open_reader(DdsContext& dds, const Clock& clock, WakeSignal& wake, fdds::Topic* topic, bool keyed,
                                std::size_t type_size, void* scratch) {
  attach(dds, clock, wake, type_size);
  discard_target_ = bus_->discarding(type_name_) ? bus_->discard_marker() : scratch;
  bus_version_seen_ = 0;
  const auto qos = dds.reader_qos(qos_);
  if (dds.local_delivery() && !keyed) {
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
    sink_->wants_dds = finite(qos.deadline().period);  // only DDS samples feed its deadline
    sink_->port = this;
    sink_->deliver = &InputPortBase::deliver_local;
    bus_->add_sink(topic_, sink_);
  }
  reader_ = dds.create_reader(topic, qos_, this,
                              fdds::StatusMask::data_available()
                                  << fdds::StatusMask::subscription_matched()
                                  << fdds::StatusMask::requested_incompatible_qos() << fdds::StatusMask::sample_lost()
                                  << fdds::StatusMask::sample_rejected()
                                  << fdds::StatusMask::requested_deadline_missed());
  if (sink_) bus_->set_reader(sink_, reader_->get_instance_handle());
  open_ = true;
}

void InputPortBase::close() {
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

bool InputPortBase::begin_drain() {
  if (!open_) return false;
  pending_ = false;
  if (bus_version_seen_ != bus_->version()) {
    bus_version_seen_ = bus_->version();
    local_sources_ = bus_->has_sources(topic_);
  }
  return true;
}

InputPortBase::LocalCopy InputPortBase::drop_local_copy(fdds::SampleInfo& info) {
  if (!local_sources_) return LocalCopy::kNone;
  // The DDS copy of a sample a writer of this participant already handed over: dropped
  // without deserialising it (DiscardingType).
  if (reader_->get_first_untaken_info(&info) != ReturnCode_t::RETCODE_OK) return LocalCopy::kEnd;
  if (!info.valid_data || !bus_->is_source(topic_, type_key_, info.publication_handle)) return LocalCopy::kNone;
  const auto from = info.publication_handle;
  if (reader_->take_next_sample(discard_target_, &info) != ReturnCode_t::RETCODE_OK) return LocalCopy::kEnd;
  if (info.publication_handle == from) {
    ++dds_dropped_;
  } else {  // the history moved under us (KEEP_LAST overflow): that sample is gone
    record_fault(PortFault::kSampleLost, 1,
                 fmt::format("samples lost on '{}': one replaced while its local copy was dropped", topic_));
  }
  return LocalCopy::kDropped;
}

std::size_t InputPortBase::local_queued() {
  std::lock_guard<std::mutex> lock(local_mutex_);
  return local_queue_.size();
}

std::shared_ptr<const void> InputPortBase::pop_local() {
  std::shared_ptr<const void> sample;
  {
    std::lock_guard<std::mutex> lock(local_mutex_);
    if (local_queue_.empty()) return sample;
    sample = std::move(local_queue_.front());
    local_queue_.pop_front();
  }
  ++local_taken_;
  return sample;
}

void InputPortBase::throw_no_sample() const {
  throw std::logic_error(fmt::format("input port '{}' has no sample yet", name_));
}

void InputPortBase::deliver_local(void* self, const std::shared_ptr<const void>& sample) {
  auto* port = static_cast<InputPortBase*>(self);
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
    if (!rejected) port->local_queue_.push_back(sample);
  }
  if (rejected) {
    port->record_fault(PortFault::kSampleRejected, 1,
                       fmt::format("samples rejected on '{}': resource limit max_samples of profile '{}'", port->topic_,
                                   port->qos_));
  }
  port->on_data_available(nullptr);
}

void InputPortBase::on_data_available(fdds::DataReader*) {
  pending_ = true;
  if (dispatcher_) dispatcher_(*this);
  else if (wake_) wake_->notify();
}

void InputPortBase::on_subscription_matched(fdds::DataReader*, const fdds::SubscriptionMatchedStatus& status) {
  matched_ = status.current_count;
  if (wake_) wake_->notify();
}

void InputPortBase::on_requested_incompatible_qos(fdds::DataReader*, const fdds::RequestedIncompatibleQosStatus& status) {
  record_fault(PortFault::kIncompatibleQos, status.total_count_change,
               fmt::format("incompatible QoS: {} (a writer of '{}' offers less than profile '{}' requests)",
                           qos_policy_name(status.last_policy_id), topic_, qos_));
}

void InputPortBase::on_sample_lost(fdds::DataReader*, const fdds::SampleLostStatus& status) {
  record_fault(PortFault::kSampleLost, status.total_count_change,
               fmt::format("samples lost on '{}': {} in total", topic_, status.total_count));
}

void InputPortBase::on_sample_rejected(fdds::DataReader*, const fdds::SampleRejectedStatus& status) {
  const char* why = status.last_reason == fdds::REJECTED_BY_INSTANCES_LIMIT ? "max_instances"
                    : status.last_reason == fdds::REJECTED_BY_SAMPLES_LIMIT ? "max_samples"
                                                                            : "max_samples_per_instance";
  record_fault(PortFault::kSampleRejected, status.total_count_change,
               fmt::format("samples rejected on '{}': resource limit {} of profile '{}'", topic_, why, qos_));
}

void InputPortBase::on_requested_deadline_missed(fdds::DataReader*, const fdds::RequestedDeadlineMissedStatus& status) {
  record_fault(PortFault::kDeadlineMissed, status.total_count_change,
               fmt::format("deadline missed: no sample on '{}' within the requested deadline", topic_));
}

}  // namespace pliant::runtime
