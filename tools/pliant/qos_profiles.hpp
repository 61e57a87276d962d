#pragma once
// The profiles a Fast DDS XML profiles file offers, read without Fast DDS so that
// `pliant check` can tell a misspelt qos="..." and a writer/reader pair that will never
// match before any process starts.

#include <map>
#include <optional>
#include <set>
#include <string>

#include "tools/pliant/topic/qos_check.hpp"

namespace pliant::deployment {

/// The request/offered policies of one <data_writer> or <data_reader> profile, in the terms
/// of the DDS-free matcher (tools/pliant/topic/qos_check.hpp). A policy the profile does not
/// set has Fast DDS 2.9's default: writers RELIABLE + TRANSIENT_LOCAL, readers BEST_EFFORT +
/// VOLATILE, infinite deadline and lease, SHARED ownership, AUTOMATIC liveliness.
struct ProfileQos {
  pliant::topic::EndpointQos qos;
  int line = 0;  ///< of the profile element in the profiles file
};

struct QosProfiles {
  std::string file;
  std::set<std::string> writers;  ///< <data_writer> (and legacy <publisher>) profile_name values
  std::set<std::string> readers;  ///< <data_reader> (and legacy <subscriber>) profile_name values
  std::map<std::string, ProfileQos> writer_qos;  ///< same names as `writers`
  std::map<std::string, ProfileQos> reader_qos;  ///< same names as `readers`
};

/// Reads `path` (a <dds><profiles>... or bare <profiles> document); nullopt with `error`
/// ("file:line: why") when it cannot be read, is not well-formed XML, or a policy of a
/// profile has a value Fast DDS would refuse (e.g. <kind>RELIABEL</kind>).
std::optional<QosProfiles> load_qos_profiles(const std::string& path, std::string* error);

}  // namespace pliant::deployment
