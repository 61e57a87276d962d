#pragma once
// The live DDS graph as seen by one tool participant: every remote writer and reader with
// its topic, type and QoS, learnt from discovery (SEDP), plus participant names.

#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <chrono>
#include <condition_variable>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "pliant/runtime/dds.hpp"
#include "tools/pliant/topic/qos_check.hpp"

namespace pliant::topic {

struct TopicSummary {
  std::string name;
  std::vector<std::string> types;  ///< distinct type names of its endpoints, sorted (>1: a mismatch)
  int writers = 0;
  int readers = 0;
};

/// Groups endpoints by topic, sorted by topic name.
std::vector<TopicSummary> summarize(const std::vector<Endpoint>& endpoints);

class GraphMonitor : public eprosima::fastdds::dds::DomainParticipantListener {
 public:
  /// Joins `domain` with the shipped participant profile (shared memory + UDP) under
  /// `participant_name`; discovery starts at once. Throws runtime::DdsError.
  GraphMonitor(int domain, const std::string& participant_name, const std::string& qos_file = "");
  ~GraphMonitor() override;
  GraphMonitor(const GraphMonitor&) = delete;
  GraphMonitor& operator=(const GraphMonitor&) = delete;

  runtime::DdsContext& dds() { return *dds_; }

  /// Remote endpoints (this participant's own are left out), participant names filled in.
  std::vector<Endpoint> endpoints() const;
  std::vector<Endpoint> endpoints(const std::string& topic) const;
  /// Number of remote participants discovered.
  std::size_t participants() const;

  /// Blocks until `done(endpoints())` holds or `timeout` passes; re-evaluated on every
  /// discovery event. Returns whether it held.
  bool wait_until(const std::function<bool(const std::vector<Endpoint>&)>& done, std::chrono::nanoseconds timeout);

  void on_participant_discovery(eprosima::fastdds::dds::DomainParticipant* participant,
                                eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override;
  void on_publisher_discovery(eprosima::fastdds::dds::DomainParticipant* participant,
                                 eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override;
  void on_subscriber_discovery(eprosima::fastdds::dds::DomainParticipant* participant,
                                  eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override;

 private:
  void upsert(Endpoint endpoint);
  void erase(const std::string& guid);
  bool is_own(const std::string& participant_guid) const;

  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::map<std::string, Endpoint> endpoints_;       // by GUID
  std::map<std::string, std::string> participants_;  // GUID prefix -> name
  std::string own_prefix_;
  std::unique_ptr<runtime::DdsContext> dds_;
};

/// A reader on `topic` for a tool: registers `type` under the writers' type name, picks a QoS
/// that matches every writer in `writers` (matching_reader_qos) and a subscriber in their
/// partitions. Deleted with the object.
class ToolReader {
 public:
  ToolReader(runtime::DdsContext& dds, const std::string& topic, const std::vector<Endpoint>& writers,
             const std::function<eprosima::fastdds::dds::TypeSupport()>& make_type, int history_depth,
             eprosima::fastdds::dds::DataReaderListener* listener, eprosima::fastdds::dds::StatusMask mask);
  ~ToolReader();
  ToolReader(const ToolReader&) = delete;
  ToolReader& operator=(const ToolReader&) = delete;

  eprosima::fastdds::dds::DataReader* reader() const { return reader_; }
  const EndpointQos& qos() const { return qos_; }
  /// Writers currently matched with this reader.
  int matched_writers() const;

 private:
  runtime::DdsContext& dds_;
  EndpointQos qos_;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;  // own one only for partitions
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
};

/// QoS for a tool's writer that every reader in `readers` accepts: reliable and
/// transient-local (a writer offering more serves readers asking for less, and a latched
/// reader gets the sample), the shortest deadline and liveliness lease any reader requests
/// with the strongest liveliness kind, exclusive ownership only if every reader is exclusive
/// (mixed readers cannot all match one writer: the shared ones win), the readers' partitions.
EndpointQos matching_writer_qos(const std::vector<Endpoint>& readers);

/// A writer on `topic` for a tool (`pliant topic pub`): `make_type` gives the type support
/// registered under `type_name`; the QoS is `profile` from the profiles file, or, if
/// `profile` is empty, matching_writer_qos(readers) with a publisher in their partitions,
/// keeping the last `history_depth` samples for repairs to readers that match late.
/// Deleted with the object.
class ToolWriter {
 public:
  ToolWriter(runtime::DdsContext& dds, const std::string& topic, const std::string& type_name,
             const std::function<eprosima::fastdds::dds::TypeSupport()>& make_type,
             const std::vector<Endpoint>& readers, const std::string& profile, int history_depth = 8);
  ~ToolWriter();
  ToolWriter(const ToolWriter&) = delete;
  ToolWriter& operator=(const ToolWriter&) = delete;

  eprosima::fastdds::dds::DataWriter* writer() const { return writer_; }
  /// Readers currently matched with this writer.
  int matched_readers() const;

 private:
  runtime::DdsContext& dds_;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;  // own one only for partitions
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
};

}  // namespace pliant::topic
