#include "tools/pliant/topic/qos_check.hpp"

#include <algorithm>
#include <set>

#include <fmt/format.h>

namespace pliant::topic {

const char* to_string(EndpointKind v) { return v == EndpointKind::kWriter ? "writer" : "reader"; }
const char* to_string(Reliability v) { return v == Reliability::kReliable ? "RELIABLE" : "BEST_EFFORT"; }
const char* to_string(Durability v) {
  switch (v) {
    case Durability::kVolatile: return "VOLATILE";
    case Durability::kTransientLocal: return "TRANSIENT_LOCAL";
    case Durability::kTransient: return "TRANSIENT";
    case Durability::kPersistent: return "PERSISTENT";
  }
  return "?";
}
const char* to_string(Ownership v) { return v == Ownership::kExclusive ? "EXCLUSIVE" : "SHARED"; }
const char* to_string(Liveliness v) {
  switch (v) {
    case Liveliness::kAutomatic: return "AUTOMATIC";
    case Liveliness::kManualByParticipant: return "MANUAL_BY_PARTICIPANT";
    case Liveliness::kManualByTopic: return "MANUAL_BY_TOPIC";
  }
  return "?";
}

std::string duration_text(const std::optional<std::int64_t>& ns) {
  if (!ns) return "inf";
  return fmt::format("{:g} s", static_cast<double>(*ns) * 1e-9);
}

namespace {

// A missing (infinite) duration is longer than any finite one.
bool longer(const std::optional<std::int64_t>& a, const std::optional<std::int64_t>& b) {
  if (!a) return static_cast<bool>(b);
  if (!b) return false;
  return *a > *b;
}

std::string partitions_text(const std::vector<std::string>& p) {
  if (p.empty()) return "(default)";
  std::string out;
  for (const auto& s : p) out += (out.empty() ? "" : ",") + s;
  return out;
}

// DDS partitions match if any pair matches; names may be fnmatch-style patterns, which are
// compared literally here (the project uses no partitions at all).
bool partitions_match(const std::vector<std::string>& a, const std::vector<std::string>& b) {
  const std::vector<std::string> def{""};
  const auto& x = a.empty() ? def : a;
  const auto& y = b.empty() ? def : b;
  for (const auto& p : x) {
    if (std::find(y.begin(), y.end(), p) != y.end()) return true;
  }
  return false;
}

}  // namespace

std::vector<std::string> incompatibilities(const Endpoint& w, const Endpoint& r) {
  std::vector<std::string> out;
  if (w.type != r.type) {
    out.push_back(fmt::format("type name mismatch: writer has {}, reader has {}", w.type, r.type));
  }
  if (w.keyed != r.keyed) {
    out.push_back(fmt::format("topic kind mismatch: writer is {}, reader is {}", w.keyed ? "keyed" : "unkeyed",
                              r.keyed ? "keyed" : "unkeyed"));
  }
  if (w.qos.reliability == Reliability::kBestEffort && r.qos.reliability == Reliability::kReliable) {
    out.push_back("reliability: BEST_EFFORT writer cannot serve a RELIABLE reader");
  }
  if (w.qos.durability < r.qos.durability) {
    out.push_back(fmt::format("durability: {} writer cannot serve a {} reader", to_string(w.qos.durability),
                              to_string(r.qos.durability)));
  }
  if (longer(w.qos.deadline_ns, r.qos.deadline_ns)) {
    out.push_back(fmt::format("deadline: writer offers {} but reader requests {}", duration_text(w.qos.deadline_ns),
                              duration_text(r.qos.deadline_ns)));
  }
  if (w.qos.ownership != r.qos.ownership) {
    out.push_back(fmt::format("ownership: writer is {}, reader is {}", to_string(w.qos.ownership),
                              to_string(r.qos.ownership)));
  }
  if (w.qos.liveliness < r.qos.liveliness) {
    out.push_back(fmt::format("liveliness: writer offers {} but reader requests {}", to_string(w.qos.liveliness),
                              to_string(r.qos.liveliness)));
  }
  if (longer(w.qos.liveliness_lease_ns, r.qos.liveliness_lease_ns)) {
    out.push_back(fmt::format("liveliness: writer lease {} is longer than the reader's {}",
                              duration_text(w.qos.liveliness_lease_ns), duration_text(r.qos.liveliness_lease_ns)));
  }
  if (!partitions_match(w.qos.partitions, r.qos.partitions)) {
    out.push_back(fmt::format("partition: writer in {}, reader in {}", partitions_text(w.qos.partitions),
                              partitions_text(r.qos.partitions)));
  }
  return out;
}

EndpointQos matching_reader_qos(const std::vector<Endpoint>& writers) {
  EndpointQos q;
  if (writers.empty()) return q;
  q.reliability = Reliability::kReliable;
  q.durability = Durability::kTransientLocal;
  q.ownership = Ownership::kExclusive;
  std::set<std::string> partitions;
  for (const auto& w : writers) {
    if (w.qos.reliability == Reliability::kBestEffort) q.reliability = Reliability::kBestEffort;
    // TRANSIENT/PERSISTENT need a persistence service; TRANSIENT_LOCAL is the most a tool asks.
    if (w.qos.durability == Durability::kVolatile) q.durability = Durability::kVolatile;
    if (w.qos.ownership == Ownership::kShared) q.ownership = Ownership::kShared;
    partitions.insert(w.qos.partitions.begin(), w.qos.partitions.end());
  }
  q.partitions.assign(partitions.begin(), partitions.end());
  // A writer in the default partition needs the reader there too ("" is the default).
  const bool some_default = std::any_of(writers.begin(), writers.end(), [](const Endpoint& w) {
    return w.qos.partitions.empty();
  });
  if (some_default && !q.partitions.empty()) q.partitions.push_back("");
  return q;
}

}  // namespace pliant::topic
