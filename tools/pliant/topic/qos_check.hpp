#pragma once
// The discovered endpoints of the DDS graph as plain values, and the DDS request/offered
// rules that decide whether a writer and a reader match. Pure (no DDS entities), so the
// rules are unit-tested on hand-made endpoints.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace pliant::topic {

enum class EndpointKind { kWriter, kReader };
enum class Reliability { kBestEffort, kReliable };
// Ordered as DDS orders them: a writer serves readers asking for at most its own level.
enum class Durability { kVolatile, kTransientLocal, kTransient, kPersistent };
enum class Ownership { kShared, kExclusive };
enum class Liveliness { kAutomatic, kManualByParticipant, kManualByTopic };

const char* to_string(EndpointKind v);
const char* to_string(Reliability v);
const char* to_string(Durability v);
const char* to_string(Ownership v);
const char* to_string(Liveliness v);

struct EndpointQos {
  Reliability reliability = Reliability::kBestEffort;
  Durability durability = Durability::kVolatile;
  std::optional<std::int64_t> deadline_ns;  ///< nullopt: infinite
  Ownership ownership = Ownership::kShared;
  std::int32_t ownership_strength = 0;      ///< writers only
  Liveliness liveliness = Liveliness::kAutomatic;
  std::optional<std::int64_t> liveliness_lease_ns;  ///< nullopt: infinite
  std::vector<std::string> partitions;      ///< empty: the default partition
};

struct Endpoint {
  EndpointKind kind = EndpointKind::kWriter;
  std::string guid;                 ///< "01.0f.3e.d7.2b.1c.00.00.01.00.00.00|0.0.1.3"
  std::string participant_guid;     ///< the GUID prefix of its participant
  std::string participant;          ///< participant name ("" if the participant is unknown yet)
  std::string topic;
  std::string type;
  bool keyed = false;
  std::uint32_t type_max_serialized = 0;  ///< writers: announced max serialized size (0 for readers)
  EndpointQos qos;
};

/// Why `writer` and `reader` (same topic) do not match or will not work together; empty when
/// they are compatible. Each reason names the policy and both sides' values.
std::vector<std::string> incompatibilities(const Endpoint& writer, const Endpoint& reader);

/// QoS for a tool's reader that matches every writer in `writers`: reliable only if all of
/// them are, transient-local only if all of them are (so a latched topic's last samples
/// arrive), exclusive ownership only if all writers are exclusive, the writers' partitions,
/// and no deadline/liveliness requirement.
EndpointQos matching_reader_qos(const std::vector<Endpoint>& writers);

/// "inf" or a duration in s ("0.1 s").
std::string duration_text(const std::optional<std::int64_t>& ns);

}  // namespace pliant::topic
