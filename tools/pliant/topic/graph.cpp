#include "tools/pliant/topic/graph.hpp"

#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/publisher/qos/PublisherQos.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/subscriber/qos/SubscriberQos.hpp>
#include <fastdds/rtps/builtin/data/ReaderProxyData.h>
#include <fastdds/rtps/builtin/data/WriterProxyData.h>

#include <algorithm>
#include <set>
#include <sstream>

#include <fmt/format.h>

#include "pliant/idl/registry.hpp"

namespace pliant::topic {

namespace dds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;

std::vector<TopicSummary> summarize(const std::vector<Endpoint>& endpoints) {
  std::map<std::string, TopicSummary> by_topic;
  std::map<std::string, std::set<std::string>> types;
  for (const auto& e : endpoints) {
    auto& t = by_topic[e.topic];
    t.name = e.topic;
    (e.kind == EndpointKind::kWriter ? t.writers : t.readers) += 1;
    types[e.topic].insert(e.type);
  }
  std::vector<TopicSummary> out;
  for (auto& [name, t] : by_topic) {
    t.types.assign(types[name].begin(), types[name].end());
    out.push_back(std::move(t));
  }
  return out;
}

namespace {

template <class T>
std::string text(const T& value) {
  std::ostringstream s;
  s << value;
  return s.str();
}

std::optional<std::int64_t> duration_ns(const eprosima::fastrtps::Duration_t& d) {
  if (d == eprosima::fastrtps::c_TimeInfinite) return std::nullopt;
  return static_cast<std::int64_t>(d.seconds) * 1'000'000'000 + static_cast<std::int64_t>(d.nanosec);
}

eprosima::fastrtps::Duration_t to_duration(const std::optional<std::int64_t>& ns) {
  if (!ns) return eprosima::fastrtps::c_TimeInfinite;
  return eprosima::fastrtps::Duration_t(static_cast<std::int32_t>(*ns / 1'000'000'000),
                                        static_cast<std::uint32_t>(*ns % 1'000'000'000));
}

Durability durability(dds::DurabilityQosPolicyKind k) {
  switch (k) {
    case dds::VOLATILE_DURABILITY_QOS: return Durability::kVolatile;
    case dds::TRANSIENT_LOCAL_DURABILITY_QOS: return Durability::kTransientLocal;
    case dds::TRANSIENT_DURABILITY_QOS: return Durability::kTransient;
    case dds::PERSISTENT_DURABILITY_QOS: return Durability::kPersistent;
  }
  return Durability::kVolatile;
}

Liveliness liveliness(dds::LivelinessQosPolicyKind k) {
  switch (k) {
    case dds::AUTOMATIC_LIVELINESS_QOS: return Liveliness::kAutomatic;
    case dds::MANUAL_BY_PARTICIPANT_LIVELINESS_QOS: return Liveliness::kManualByParticipant;
    case dds::MANUAL_BY_TOPIC_LIVELINESS_QOS: return Liveliness::kManualByTopic;
  }
  return Liveliness::kAutomatic;
}

// WriterQos and ReaderQos share these member names.
template <class RtpsQos>
EndpointQos common_qos(const RtpsQos& q) {
  EndpointQos out;
  out.reliability =
      q.m_reliability.kind == dds::RELIABLE_RELIABILITY_QOS ? Reliability::kReliable : Reliability::kBestEffort;
  out.durability = durability(q.m_durability.kind);
  out.deadline_ns = duration_ns(q.m_deadline.period);
  out.ownership = q.m_ownership.kind == dds::EXCLUSIVE_OWNERSHIP_QOS ? Ownership::kExclusive : Ownership::kShared;
  out.liveliness = liveliness(q.m_liveliness.kind);
  out.liveliness_lease_ns = duration_ns(q.m_liveliness.lease_duration);
  out.partitions = q.m_partition.names();
  return out;
}

}  // namespace

GraphMonitor::GraphMonitor(int domain, const std::string& participant_name, const std::string& qos_file) {
  // Fast DDS 2.9 builds a DynamicType from every complete TypeObject a remote endpoint
  // announces (PDP::check_and_notify_type_discovery), on its discovery threads. When the
  // local TypeObjectFactory does not know the type yet, that path stores new identifiers and
  // was seen to crash the process (SIGSEGV in TypeObjectFactory::get_stored_type_identifier,
  // at the first VectorStamped writer); a crashed participant also leaves the shared-memory
  // ports of its peers locked. With every project type registered before the participant
  // exists, discovery only looks types up.
  pliant::idl::link_pliant_idl();
  pliant::idl::TypeRegistry::instance().register_all_type_objects();
  runtime::DdsOptions o;
  o.domain = domain;
  o.participant_name = participant_name;
  o.profiles_file = qos_file;
  o.listener = this;
  // Discovery callbacks are not gated by the mask; data statuses must stay with the
  // entities' own listeners.
  o.listener_mask = dds::StatusMask::none();
  auto dds = std::make_unique<runtime::DdsContext>(o);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    own_prefix_ = text(dds->participant()->guid().guidPrefix);
  }
  dds_ = std::move(dds);
}

GraphMonitor::~GraphMonitor() {
  // The participant goes first so that no discovery callback runs into freed members.
  dds_.reset();
}

bool GraphMonitor::is_own(const std::string& participant_guid) const {
  return !own_prefix_.empty() && participant_guid == own_prefix_;
}

void GraphMonitor::on_participant_discovery(dds::DomainParticipant*, rtps::ParticipantDiscoveryInfo&& info) {
  const std::string prefix = text(info.info.m_guid.guidPrefix);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    switch (info.status) {
      case rtps::ParticipantDiscoveryInfo::DISCOVERED_PARTICIPANT:
      case rtps::ParticipantDiscoveryInfo::CHANGED_QOS_PARTICIPANT:
        participants_[prefix] = info.info.m_participantName.to_string();
        break;
      case rtps::ParticipantDiscoveryInfo::REMOVED_PARTICIPANT:
      case rtps::ParticipantDiscoveryInfo::DROPPED_PARTICIPANT:
        participants_.erase(prefix);
        for (auto it = endpoints_.begin(); it != endpoints_.end();) {
          it = it->second.participant_guid == prefix ? endpoints_.erase(it) : std::next(it);
        }
        break;
      default:
        break;
    }
  }
  changed_.notify_all();
}

void GraphMonitor::on_publisher_discovery(dds::DomainParticipant*, rtps::WriterDiscoveryInfo&& info) {
  const rtps::WriterProxyData& d = info.info;
  if (info.status == rtps::WriterDiscoveryInfo::REMOVED_WRITER) {
    erase(text(d.guid()));
    return;
  }
  Endpoint e;
  e.kind = EndpointKind::kWriter;
  e.guid = text(d.guid());
  e.participant_guid = text(d.guid().guidPrefix);
  e.topic = d.topicName().to_string();
  e.type = d.typeName().to_string();
  e.keyed = d.topicKind() == rtps::WITH_KEY;
  e.type_max_serialized = d.typeMaxSerialized();
  e.qos = common_qos(d.m_qos);
  e.qos.ownership_strength = static_cast<std::int32_t>(d.m_qos.m_ownershipStrength.value);
  upsert(std::move(e));
}

void GraphMonitor::on_subscriber_discovery(dds::DomainParticipant*, rtps::ReaderDiscoveryInfo&& info) {
  const rtps::ReaderProxyData& d = info.info;
  if (info.status == rtps::ReaderDiscoveryInfo::REMOVED_READER) {
    erase(text(d.guid()));
    return;
  }
  Endpoint e;
  e.kind = EndpointKind::kReader;
  e.guid = text(d.guid());
  e.participant_guid = text(d.guid().guidPrefix);
  e.topic = d.topicName().to_string();
  e.type = d.typeName().to_string();
  e.keyed = d.topicKind() == rtps::WITH_KEY;
  e.qos = common_qos(d.m_qos);
  upsert(std::move(e));
}

void GraphMonitor::upsert(Endpoint endpoint) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (is_own(endpoint.participant_guid)) return;
    endpoints_[endpoint.guid] = std::move(endpoint);
  }
  changed_.notify_all();
}

void GraphMonitor::erase(const std::string& guid) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    endpoints_.erase(guid);
  }
  changed_.notify_all();
}

std::vector<Endpoint> GraphMonitor::endpoints() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<Endpoint> out;
  for (const auto& [guid, e] : endpoints_) {
    if (is_own(e.participant_guid)) continue;
    out.push_back(e);
    if (auto it = participants_.find(e.participant_guid); it != participants_.end()) out.back().participant = it->second;
  }
  return out;
}

std::vector<Endpoint> GraphMonitor::endpoints(const std::string& topic) const {
  auto all = endpoints();
  all.erase(std::remove_if(all.begin(), all.end(), [&](const Endpoint& e) { return e.topic != topic; }), all.end());
  return all;
}

std::size_t GraphMonitor::participants() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::size_t n = 0;
  for (const auto& kv : participants_) n += is_own(kv.first) ? 0 : 1;
  return n;
}

bool GraphMonitor::wait_until(const std::function<bool(const std::vector<Endpoint>&)>& done,
                              std::chrono::nanoseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    if (done(endpoints())) return true;
    std::unique_lock<std::mutex> lock(mutex_);
    // Bounded waits: a notification between the check above and this wait is not lost for
    // longer than one slice.
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline) return false;
    changed_.wait_until(lock, std::min(deadline, now + std::chrono::milliseconds(50)));
  }
}

ToolReader::ToolReader(runtime::DdsContext& dds, const std::string& topic_name, const std::vector<Endpoint>& writers,
                       const std::function<dds::TypeSupport()>& make_type, int history_depth,
                       dds::DataReaderListener* listener, dds::StatusMask mask)
    : dds_(dds), qos_(matching_reader_qos(writers)) {
  if (writers.empty()) throw runtime::DdsError(fmt::format("topic '{}' has no writer to read from", topic_name));
  const std::string type_name = writers.front().type;
  dds::Topic* topic = dds.topic_for(topic_name, type_name, make_type);

  dds::Subscriber* subscriber = dds.subscriber();
  if (!qos_.partitions.empty()) {
    dds::SubscriberQos sq = dds::SUBSCRIBER_QOS_DEFAULT;
    for (const auto& p : qos_.partitions) sq.partition().push_back(p.c_str());
    subscriber_ = dds.participant()->create_subscriber(sq);
    if (!subscriber_) throw runtime::DdsError(fmt::format("cannot create a subscriber for the partitions of '{}'", topic_name));
    subscriber = subscriber_;
  }

  dds::DataReaderQos q = dds::DATAREADER_QOS_DEFAULT;
  q.reliability().kind =
      qos_.reliability == Reliability::kReliable ? dds::RELIABLE_RELIABILITY_QOS : dds::BEST_EFFORT_RELIABILITY_QOS;
  q.durability().kind = qos_.durability == Durability::kTransientLocal ? dds::TRANSIENT_LOCAL_DURABILITY_QOS
                                                                        : dds::VOLATILE_DURABILITY_QOS;
  q.ownership().kind = qos_.ownership == Ownership::kExclusive ? dds::EXCLUSIVE_OWNERSHIP_QOS : dds::SHARED_OWNERSHIP_QOS;
  q.deadline().period = to_duration(std::nullopt);
  q.history().kind = dds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = history_depth;
  const bool keyed = writers.front().keyed;
  // Fast DDS 2.9 defaults to 10 instances; status-like topics have one per component.
  q.resource_limits().max_instances = keyed ? 5000 : 1;
  q.resource_limits().max_samples_per_instance = history_depth;
  q.resource_limits().max_samples = keyed ? 5000 * history_depth : history_depth;
  // Payloads are allocated on demand: a reader of 8 MB images must not reserve 100 of them.
  q.resource_limits().allocated_samples = std::min(history_depth, 4);
  q.endpoint().history_memory_policy = eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;

  reader_ = subscriber->create_datareader(topic, q, listener, mask);
  if (!reader_) {
    if (subscriber_) dds.participant()->delete_subscriber(subscriber_);
    throw runtime::DdsError(fmt::format("cannot create a reader on '{}' (type {})", topic_name, type_name));
  }
}

ToolReader::~ToolReader() {
  if (subscriber_) {
    subscriber_->delete_datareader(reader_);
    dds_.participant()->delete_subscriber(subscriber_);
  } else {
    dds_.delete_reader(reader_);
  }
}

int ToolReader::matched_writers() const {
  dds::SubscriptionMatchedStatus status;
  if (reader_->get_subscription_matched_status(status) != ReturnCode_t::RETCODE_OK) return 0;
  return status.current_count;
}

EndpointQos matching_writer_qos(const std::vector<Endpoint>& readers) {
  EndpointQos q;
  q.reliability = Reliability::kReliable;
  q.durability = Durability::kTransientLocal;
  q.ownership = readers.empty() ? Ownership::kShared : Ownership::kExclusive;
  std::set<std::string> partitions;
  bool some_default = false;
  for (const auto& r : readers) {
    if (r.qos.deadline_ns && (!q.deadline_ns || *r.qos.deadline_ns < *q.deadline_ns)) q.deadline_ns = r.qos.deadline_ns;
    if (r.qos.liveliness_lease_ns &&
        (!q.liveliness_lease_ns || *r.qos.liveliness_lease_ns < *q.liveliness_lease_ns)) {
      q.liveliness_lease_ns = r.qos.liveliness_lease_ns;
    }
    q.liveliness = std::max(q.liveliness, r.qos.liveliness);
    if (r.qos.ownership == Ownership::kShared) q.ownership = Ownership::kShared;
    partitions.insert(r.qos.partitions.begin(), r.qos.partitions.end());
    some_default = some_default || r.qos.partitions.empty();
  }
  q.partitions.assign(partitions.begin(), partitions.end());
  if (some_default && !q.partitions.empty()) q.partitions.push_back("");
  return q;
}

ToolWriter::ToolWriter(runtime::DdsContext& dds, const std::string& topic_name, const std::string& type_name,
                       const std::function<dds::TypeSupport()>& make_type, const std::vector<Endpoint>& readers,
                       const std::string& profile, int history_depth)
    : dds_(dds) {
  dds::Topic* topic = dds.topic_for(topic_name, type_name, make_type);
  if (!profile.empty()) {
    writer_ = dds.create_writer(topic, profile, nullptr, dds::StatusMask::none());
    return;
  }
  const EndpointQos qos = matching_writer_qos(readers);
  dds::Publisher* publisher = dds.publisher();
  if (!qos.partitions.empty()) {
    dds::PublisherQos pq = dds::PUBLISHER_QOS_DEFAULT;
    for (const auto& p : qos.partitions) pq.partition().push_back(p.c_str());
    publisher_ = dds.participant()->create_publisher(pq);
    if (!publisher_) throw runtime::DdsError(fmt::format("cannot create a publisher for the partitions of '{}'", topic_name));
    publisher = publisher_;
  }
  dds::DataWriterQos q = dds::DATAWRITER_QOS_DEFAULT;
  q.reliability().kind = dds::RELIABLE_RELIABILITY_QOS;
  q.durability().kind = dds::TRANSIENT_LOCAL_DURABILITY_QOS;
  q.deadline().period = to_duration(qos.deadline_ns);
  q.ownership().kind = qos.ownership == Ownership::kExclusive ? dds::EXCLUSIVE_OWNERSHIP_QOS : dds::SHARED_OWNERSHIP_QOS;
  q.liveliness().kind = qos.liveliness == Liveliness::kAutomatic            ? dds::AUTOMATIC_LIVELINESS_QOS
                        : qos.liveliness == Liveliness::kManualByParticipant ? dds::MANUAL_BY_PARTICIPANT_LIVELINESS_QOS
                                                                             : dds::MANUAL_BY_TOPIC_LIVELINESS_QOS;
  q.liveliness().lease_duration = to_duration(qos.liveliness_lease_ns);
  if (qos.liveliness_lease_ns) {
    // Fast DDS asserts automatic liveliness at this period; it must be below the lease.
    q.liveliness().announcement_period = to_duration(*qos.liveliness_lease_ns / 2);
  }
  // A latched reader gets the newest sample; a stream keeps the last few for repairs.
  q.history().kind = dds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = std::max(1, history_depth);
  q.endpoint().history_memory_policy = eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
  writer_ = publisher->create_datawriter(topic, q, nullptr, dds::StatusMask::none());
  if (!writer_) {
    if (publisher_) dds.participant()->delete_publisher(publisher_);
    throw runtime::DdsError(fmt::format("cannot create a writer on '{}' (type {})", topic_name, type_name));
  }
}

ToolWriter::~ToolWriter() {
  if (publisher_) {
    publisher_->delete_datawriter(writer_);
    dds_.participant()->delete_publisher(publisher_);
  } else {
    dds_.delete_writer(writer_);
  }
}

int ToolWriter::matched_readers() const {
  dds::PublicationMatchedStatus status;
  if (writer_->get_publication_matched_status(status) != ReturnCode_t::RETCODE_OK) return 0;
  return status.current_count;
}

}  // namespace pliant::topic
