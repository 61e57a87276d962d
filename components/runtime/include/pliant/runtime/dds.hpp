#pragma once
// One DDS participant per process, configured from the shipped QoS profiles.
// Shared by components, the launcher and the topic tools so that all of them agree on
// transports, discovery timing and QoS profile names.

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "pliant/idl/type_traits.hpp"
#include "pliant/runtime/local_delivery.hpp"

namespace pliant::runtime {

struct DdsOptions {
  int domain = 0;                     ///< DDS domain id, 0..232
  std::string profiles_file;          ///< Fast DDS XML profiles; empty: default_profiles_file()
  std::string participant_name;       ///< shows up in discovery tools
  /// Transports of the participant: "shm+udp" (shared memory on this host, UDPv4 to others;
  /// visible to every DDS tool; see same_host_user_data), "shm" (this host only: user data over
  /// shared memory alone; discovery over UDPv4 on 127.0.0.1,
  /// so pliant tools on this host see it, other hosts and Cyclone DDS do not) or "udp". Empty:
  /// $PLIANT_TRANSPORT, else "shm+udp". Selects the participant profile
  /// (participant_profile_for_transport).
  std::string transport;
  /// User data to an endpoint on this host, for a participant with shared memory and UDP
  /// (transport "shm+udp"): "shm" sends it over shared memory only, UDP carries it only to
  /// endpoints that announce no shared-memory locator of this host (other hosts, UDP-only
  /// participants here: PLIANT_TRANSPORT=udp, Cyclone DDS, Fast DDS tools); discovery keeps
  /// both transports. "shm+udp" is Fast DDS 2.9's own behaviour: its best-effort writers send
  /// every same-host sample over both and the reader drops the second copy (for comparison,
  /// tests/bench/transport_cpu_bench). Empty:
  /// $PLIANT_SAME_HOST_USER_DATA, else "shm". Applies to the transports of a profile
  /// (userTransports), not to Fast DDS's builtin ones when no profiles file is found.
  std::string same_host_user_data;
  /// Output ports hand their samples to the input ports of this participant directly
  /// (local_delivery.hpp): "on", or "off" (Fast DDS's intra-process path: serialised at the
  /// write, deserialised at each take; for comparison, container_bench). Empty:
  /// $PLIANT_LOCAL_DELIVERY, else "on".
  std::string local_delivery;
  /// Shared-memory segment of this participant, in bytes: 0 takes the profile's (segment_size
  /// of its SHM transport: 32 MiB in the shipped profiles); otherwise the smaller of this and the
  /// profile's, so a deployment's profile stays the ceiling. Fast DDS 2.9 zeroes the whole
  /// segment when the participant starts (page faults on /dev/shm: about half of a small
  /// component's start-up CPU at 32 MiB, docs/performance.md "Launch"), while only samples
  /// this participant WRITES occupy it (a reader reads from the writer's segment). The
  /// transport's maxMessageSize is cut to the segment when larger. The component runner sizes
  /// it from the outputs a component declares (shm_segment_for_outputs); at least 64 KiB.
  std::uint32_t shm_segment_size = 0;
  /// How the participant discovers its peers (README "Discovery server"):
  ///  - "" (default): $ROS_DISCOVERY_SERVER decides, the variable Fast DDS and ROS 2 read:
  ///    unset or empty -> simple discovery; a server list (parse_discovery_servers) -> a client
  ///    of those servers in the role env_discovery_role;
  ///  - "simple": simple discovery (SPDP multicast; every DDS participant of the domain, Cyclone
  ///    DDS and UDP tools included, sees every endpoint), whatever the environment says;
  ///  - "client" / "super_client": a client of discovery_servers (empty: $ROS_DISCOVERY_SERVER;
  ///    neither set is an error). A client learns only the endpoints that match its own (a
  ///    component); a super client every participant and endpoint the server knows (a tool);
  ///  - "server": the discovery server, listening on discovery_servers ("ip:port", UDPv4), with
  ///    the GUID prefix of server id 0 (as `fastdds discovery -i 0`), so ROS_DISCOVERY_SERVER
  ///    clients of any Fast DDS application reach it. Only participants that are its clients
  ///    see the server's own endpoints and its clients' ones: simple-discovery peers do not.
  /// The client announcement (sync) period is the profile's <clientAnnouncementPeriod>
  /// (deployments/profiles/pliant_qos.xml; Fast DDS 2.9 uses the same period for a server's
  /// routine). Why discovery matters: simple discovery costs each process CPU per peer
  /// participant (0.26 s at 40 processes), the server ends that N^2 (docs/performance.md).
  std::string discovery;
  /// Servers of a client ("ip[:port];..."), or a server's own "ip:port"; see `discovery`.
  std::string discovery_servers;
  /// Role a participant takes when `discovery` is empty and $ROS_DISCOVERY_SERVER is set:
  /// "super_client" (tools see the whole graph) or "client" (components and containers: the
  /// cheapest, only what they read and write).
  std::string env_discovery_role = "super_client";
  /// RTPS participant id (selects its unicast ports); -1: $PLIANT_PARTICIPANT_ID when set (the
  /// launcher gives each process it starts its own, kParticipantIdEnv), else Fast DDS takes the
  /// first id whose ports are free. Why: probing from id 0 costs every process of a 40-process
  /// start a port open, lock and bind per participant already up, all of them at once
  /// (docs/performance.md, "Launch"). Ports taken by another process: Fast DDS moves on to the
  /// next free id. The variable serves the process's first participant only (an id twice in one
  /// process fails creation).
  int participant_id = -1;
  /// Participant listener (discovery callbacks) with its mask; may be null.
  eprosima::fastdds::dds::DomainParticipantListener* listener = nullptr;
  eprosima::fastdds::dds::StatusMask listener_mask = eprosima::fastdds::dds::StatusMask::none();
  bool IsValid(std::string* why = nullptr) const;
};

/// The shipped profiles file: $PLIANT_QOS_FILE if set, else deployments/profiles/pliant_qos.xml
/// found from $PLIANT_SOURCE_DIR or relative to the running executable (build/bin/..).
std::string default_profiles_file();

/// Shared-memory segment for a participant whose largest output sample may take
/// `max_sample_bytes` serialised (the type's maximum, TopicDataType::m_typeSize; types with
/// unbounded sequences count fastddsgen's 100 elements): four such samples in flight, rounded up
/// to a power of two, at least kMinComponentShmSegment (2 MiB: 32 fragments of 64 KiB). A
/// bounded camera frame (sensing::Image, 9.4 MB) gets more than the shipped 32 MiB profile
/// segment, hence the profile's (DdsOptions::shm_segment_size is capped by it).
/// A component that writes samples of an unbounded type larger than fastddsgen's estimate
/// declares its largest (OutputPort::set_max_sample_bytes); an undeclared sample over a quarter
/// of the segment is reported once per port. $PLIANT_SHM_SEGMENT_SIZE overrides the size per
/// process (bytes, optionally with a K or M suffix, or "profile" for the profile's segment):
/// for a component whose largest sample is only known at run time (a deployment's <env>).
inline constexpr std::uint32_t kMinComponentShmSegment = 2u << 20;
std::uint32_t shm_segment_for_outputs(std::size_t max_sample_bytes);
/// Parses a $PLIANT_SHM_SEGMENT_SIZE value: "profile" -> 0 (the profile's segment), "N",
/// "NK" or "NM" -> bytes (at least 64 KiB, at most 4 GiB - 1); throws DdsError naming `what`.
std::uint32_t parse_shm_segment_size(const std::string& value, const std::string& what);

/// Fast DDS's (and ROS 2's) variable listing the discovery servers of a client.
inline constexpr const char* kDiscoveryServerEnv = "ROS_DISCOVERY_SERVER";
/// Fast DDS's default discovery server port (`fastdds discovery` without -p).
inline constexpr std::uint16_t kDefaultDiscoveryServerPort = 11811;
/// The participant id a launcher gives a process it starts (DdsOptions::participant_id).
inline constexpr const char* kParticipantIdEnv = "PLIANT_PARTICIPANT_ID";

/// One discovery server of a client: UDPv4 address, port and server id (its position in the
/// list; the id selects the server's GUID prefix 44.53.<id>.5f.45.50.52.4f.53.49.4d.41).
struct DiscoveryServerAddress {
  std::string ip;
  std::uint16_t port = kDefaultDiscoveryServerPort;
  int id = 0;
  std::string str() const;  ///< "ip:port"
};
/// Parses a server list as ROS_DISCOVERY_SERVER gives it: entries separated by ';', each an
/// IPv4 address with an optional ":port" (default 11811), or empty to skip a server id
/// (";127.0.0.1:11812" names server 1). Throws DdsError naming `what`, the value and the bad
/// entry (a host name, a port outside 1..65535, no server at all).
std::vector<DiscoveryServerAddress> parse_discovery_servers(const std::string& list, const std::string& what);
/// The one address a discovery server listens on ("ip[:port]", server id 0), as
/// parse_discovery_servers reads it; throws DdsError naming `what` for anything else.
DiscoveryServerAddress parse_discovery_server_listen_address(const std::string& value, const std::string& what);

/// The participant profile of a transport choice: "shm+udp" -> "pliant_participant",
/// "shm" -> "pliant_participant_shm", "udp" -> "pliant_participant_udp"; empty for any other.
std::string participant_profile_for_transport(const std::string& transport);

/// Thrown when DDS refuses an entity (bad profile name, type mismatch, bad domain).
class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class DdsContext {
 public:
  explicit DdsContext(const DdsOptions& options);
  ~DdsContext();
  DdsContext(const DdsContext&) = delete;
  DdsContext& operator=(const DdsContext&) = delete;

  eprosima::fastdds::dds::DomainParticipant* participant() const { return participant_; }
  eprosima::fastdds::dds::Publisher* publisher() const { return publisher_; }
  eprosima::fastdds::dds::Subscriber* subscriber() const { return subscriber_; }
  int domain() const { return options_.domain; }
  /// The discovery this participant got: "simple", "client", "super_client" or "server",
  /// followed for the last three by " <servers>" (e.g. "client 127.0.0.1:11811").
  const std::string& discovery() const { return discovery_; }
  /// Segment size of the participant's shared-memory transport in bytes (0: it has none).
  std::uint32_t shm_segment_size() const { return shm_segment_size_; }

  /// Registers T's type (and its type object, so tools can decode it) and returns the topic,
  /// creating it on first use. Throws DdsError if the name is taken by another type.
  /// The type support registered is PubSub (T's generated one unless a test counts its calls)
  /// wrapped in a DiscardingType, so that ports can drop DDS copies of samples they got
  /// through the local bus without deserialising them (local_delivery.hpp).
  template <class T, class PubSub = typename pliant::idl::TypeTraits<T>::PubSubType>
  eprosima::fastdds::dds::Topic* topic(const std::string& name) {
    using Traits = pliant::idl::TypeTraits<T>;
    Traits::register_type_objects();
    void* marker = local_bus_->discard_marker();
    LocalBus* bus = local_bus_.get();
    return topic_for(name, Traits::name, [marker, bus] {
      bus->mark_discarding(Traits::name);
      return eprosima::fastdds::dds::TypeSupport(new DiscardingType<PubSub>(marker));
    });
  }
  /// Same, by run-time type support (used by tools that see types by name).
  eprosima::fastdds::dds::Topic* topic_for(const std::string& name, const std::string& type_name,
                                           const std::function<eprosima::fastdds::dds::TypeSupport()>& make);

  /// A writer/reader with QoS from the named profile (see deployments/profiles/pliant_qos.xml).
  eprosima::fastdds::dds::DataWriter* create_writer(eprosima::fastdds::dds::Topic* topic, const std::string& profile,
                                                    eprosima::fastdds::dds::DataWriterListener* listener = nullptr,
                                                    eprosima::fastdds::dds::StatusMask mask =
                                                        eprosima::fastdds::dds::StatusMask::all());
  eprosima::fastdds::dds::DataReader* create_reader(eprosima::fastdds::dds::Topic* topic, const std::string& profile,
                                                    eprosima::fastdds::dds::DataReaderListener* listener = nullptr,
                                                    eprosima::fastdds::dds::StatusMask mask =
                                                        eprosima::fastdds::dds::StatusMask::all());
  void delete_writer(eprosima::fastdds::dds::DataWriter* writer);
  void delete_reader(eprosima::fastdds::dds::DataReader* reader);
  /// The QoS a writer/reader of `profile` gets (throws DdsError for an unknown profile).
  eprosima::fastdds::dds::DataWriterQos writer_qos(const std::string& profile) const;
  eprosima::fastdds::dds::DataReaderQos reader_qos(const std::string& profile) const;

  /// Ports of this participant deliver to each other through this bus (local_delivery.hpp),
  /// unless DdsOptions::local_delivery is "off".
  LocalBus& local_bus() { return *local_bus_; }
  bool local_delivery() const { return options_.local_delivery == "on"; }

 private:
  DdsOptions options_;
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  std::uint32_t shm_segment_size_ = 0;
  std::string discovery_;
  std::mutex mutex_;
  std::map<std::string, eprosima::fastdds::dds::Topic*> topics_;
  std::unique_ptr<LocalBus> local_bus_ = std::make_unique<LocalBus>();
};

}  // namespace pliant::runtime
