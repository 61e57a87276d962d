#include "tools/pliant/qos_profiles.hpp"

#include <tinyxml2.h>

#include <cstdint>
#include <functional>
#include <string_view>

#include "tools/pliant/text_util.hpp"

namespace pliant::deployment {

namespace {

using tinyxml2::XMLElement;
namespace topic = pliant::topic;

std::string text_of(const XMLElement* e) {
  if (!e || !e->GetText()) return {};
  std::string t = e->GetText();
  const auto b = t.find_first_not_of(" \t\r\n");
  const auto end = t.find_last_not_of(" \t\r\n");
  return b == std::string::npos ? std::string() : t.substr(b, end - b + 1);
}

/// Reads one profile's <qos> policies into `out`; returns false with `why` on a value
/// Fast DDS would not accept.
class PolicyReader {
 public:
  PolicyReader(const std::string& file, std::string* why) : file_(file), why_(why) {}

  bool read(const XMLElement* qos, topic::EndpointQos& out) {
    if (!qos) return true;
    if (const auto* k = kind(qos, "reliability")) {
      const std::string v = text_of(k);
      if (v == "RELIABLE") out.reliability = topic::Reliability::kReliable;
      else if (v == "BEST_EFFORT") out.reliability = topic::Reliability::kBestEffort;
      else return bad(k, "reliability kind '" + v + "' (expected RELIABLE or BEST_EFFORT)");
    }
    if (const auto* k = kind(qos, "durability")) {
      const std::string v = text_of(k);
      if (v == "VOLATILE") out.durability = topic::Durability::kVolatile;
      else if (v == "TRANSIENT_LOCAL") out.durability = topic::Durability::kTransientLocal;
      else if (v == "TRANSIENT") out.durability = topic::Durability::kTransient;
      else if (v == "PERSISTENT") out.durability = topic::Durability::kPersistent;
      else return bad(k, "durability kind '" + v + "'");
    }
    if (const auto* k = kind(qos, "ownership")) {
      const std::string v = text_of(k);
      if (v == "SHARED") out.ownership = topic::Ownership::kShared;
      else if (v == "EXCLUSIVE") out.ownership = topic::Ownership::kExclusive;
      else return bad(k, "ownership kind '" + v + "'");
    }
    if (const auto* k = kind(qos, "liveliness")) {
      const std::string v = text_of(k);
      if (v == "AUTOMATIC") out.liveliness = topic::Liveliness::kAutomatic;
      else if (v == "MANUAL_BY_PARTICIPANT") out.liveliness = topic::Liveliness::kManualByParticipant;
      else if (v == "MANUAL_BY_TOPIC") out.liveliness = topic::Liveliness::kManualByTopic;
      else return bad(k, "liveliness kind '" + v + "'");
    }
    if (const auto* d = qos->FirstChildElement("deadline")) {
      if (!duration(d->FirstChildElement("period"), out.deadline_ns)) return false;
    }
    if (const auto* l = qos->FirstChildElement("liveliness")) {
      if (!duration(l->FirstChildElement("lease_duration"), out.liveliness_lease_ns)) return false;
    }
    if (const auto* s = qos->FirstChildElement("ownershipStrength")) {
      const auto v = parse_integer(text_of(s->FirstChildElement("value")));
      if (!v) return bad(s, "ownershipStrength value is not an integer");
      out.ownership_strength = static_cast<std::int32_t>(*v);
    }
    if (const auto* p = qos->FirstChildElement("partition")) {
      if (const auto* names = p->FirstChildElement("names")) {
        for (const auto* n = names->FirstChildElement("name"); n; n = n->NextSiblingElement("name"))
          out.partitions.push_back(text_of(n));
      }
    }
    return true;
  }

 private:
  static const XMLElement* kind(const XMLElement* qos, const char* policy) {
    const auto* p = qos->FirstChildElement(policy);
    return p ? p->FirstChildElement("kind") : nullptr;
  }
  bool bad(const XMLElement* e, const std::string& what) {
    if (why_) *why_ = file_ + ":" + std::to_string(e->GetLineNum()) + ": " + what;
    return false;
  }
  /// <sec>S|DURATION_INFINITY</sec><nanosec>N|DURATION_INFINITY</nanosec>; absent: unchanged.
  bool duration(const XMLElement* d, std::optional<std::int64_t>& out) {
    if (!d) return true;
    const std::string sec = text_of(d->FirstChildElement("sec"));
    const std::string nsec = text_of(d->FirstChildElement("nanosec"));
    if (sec == "DURATION_INFINITY" || nsec == "DURATION_INFINITY" || sec == "DURATION_INFINITE_SEC") {
      out.reset();
      return true;
    }
    const auto s = sec.empty() ? std::optional<long long>(0) : parse_integer(sec);
    const auto n = nsec.empty() ? std::optional<long long>(0) : parse_integer(nsec);
    if (!s || !n || *s < 0 || *n < 0) return bad(d, "duration is not <sec>S</sec><nanosec>N</nanosec>");
    out = *s * 1000000000LL + *n;
    return true;
  }

  std::string file_;
  std::string* why_;
};

}  // namespace

std::optional<QosProfiles> load_qos_profiles(const std::string& path, std::string* error) {
  tinyxml2::XMLDocument doc;
  const tinyxml2::XMLError rc = doc.LoadFile(path.c_str());
  if (rc == tinyxml2::XML_ERROR_FILE_NOT_FOUND || rc == tinyxml2::XML_ERROR_FILE_COULD_NOT_BE_OPENED ||
      rc == tinyxml2::XML_ERROR_FILE_READ_ERROR) {
    if (error) *error = path + ": cannot read QoS profiles file";
    return std::nullopt;
  }
  if (rc != tinyxml2::XML_SUCCESS) {
    if (error) *error = path + ":" + std::to_string(doc.ErrorLineNum()) + ": malformed XML (" + doc.ErrorName() + ")";
    return std::nullopt;
  }
  QosProfiles profiles;
  profiles.file = path;
  PolicyReader policies(path, error);
  bool ok = true;
  // Profiles may sit under <dds><profiles> or a bare <profiles>; walking the whole tree
  // accepts both without caring about the wrapper.
  std::function<void(const XMLElement*)> walk = [&](const XMLElement* e) {
    const std::string tag = e->Name();
    if (const char* name = e->Attribute("profile_name")) {
      const bool writer = tag == "data_writer" || tag == "publisher";
      const bool reader = tag == "data_reader" || tag == "subscriber";
      if (writer || reader) {
        ProfileQos p;
        p.line = e->GetLineNum();
        if (writer) {
          p.qos.reliability = topic::Reliability::kReliable;
          p.qos.durability = topic::Durability::kTransientLocal;
        }
        if (ok && !policies.read(e->FirstChildElement("qos"), p.qos)) ok = false;
        (writer ? profiles.writers : profiles.readers).insert(name);
        (writer ? profiles.writer_qos : profiles.reader_qos)[name] = p;
      }
    }
    for (const auto* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) walk(c);
  };
  if (const auto* root = doc.RootElement()) walk(root);
  if (!ok) return std::nullopt;
  return profiles;
}

}  // namespace pliant::deployment
