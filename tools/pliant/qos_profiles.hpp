#pragma once
// The profile names a Fast DDS XML profiles file offers, read without Fast DDS so that
// `pliant check` can tell a misspelt qos="..." before any process starts.

#include <optional>
#include <set>
#include <string>

namespace pliant::deployment {

struct QosProfiles {
  std::string file;
  std::set<std::string> writers;  ///< <data_writer> (and legacy <publisher>) profile_name values
  std::set<std::string> readers;  ///< <data_reader> (and legacy <subscriber>) profile_name values
};

/// Reads `path` (a <dds><profiles>... or bare <profiles> document); nullopt with `error`
/// ("file:line: why") when it cannot be read or is not well-formed XML.
std::optional<QosProfiles> load_qos_profiles(const std::string& path, std::string* error);

}  // namespace pliant::deployment
