#include "tools/pliant/check.hpp"

#include <algorithm>
#include <map>
#include <optional>
#include <set>

#include "tools/pliant/qos_profiles.hpp"
#include "tools/pliant/text_util.hpp"

namespace pliant::deployment {

namespace {

std::vector<std::string> keys(const std::set<std::string>& s) { return {s.begin(), s.end()}; }

class Checker {
 public:
  Checker(const ParseResult& parsed, DescribeProvider& provider, const CheckOptions& options)
      : parsed_(parsed), d_(parsed.deployment), provider_(provider), options_(options) {}

  CheckReport run() {
    report_.errors = parsed_.errors;
    load_qos();
    for (const auto& c : d_.components) check_component(c);
    check_types();
    if (parsed_.ok() && all_described_) check_writers();
    for (auto& [name, t] : topics_) report_.topics.push_back(std::move(t));
    return std::move(report_);
  }

 private:
  void error(const SourceLocation& where, std::string message) {
    report_.errors.push_back({where, std::move(message)});
  }

  const DescribeResult& describe(const std::string& type) {
    auto it = cache_.find(type);
    if (it == cache_.end()) it = cache_.emplace(type, provider_.describe(type)).first;
    return it->second;
  }

  void load_qos() {
    qos_file_ = d_.qos_file.empty() ? options_.default_qos_file : d_.qos_file;
    if (qos_file_.empty()) return;
    std::string why;
    profiles_ = load_qos_profiles(qos_file_, &why);
    if (!profiles_) {
      // `why` starts with the file name, which is the attribute's resolved value.
      error(d_.location, std::string("<deployment> ") + (d_.qos_file.empty() ? "default QoS profiles" : "qos_file") +
                             ": " + why);
    }
  }

  /// `what` names the element the profile was written on (or where the default came from).
  void check_qos(const std::string& profile, bool writer, const SourceLocation& where, const std::string& what) {
    if (profile.empty()) return;
    if (!profiles_) {
      if (qos_file_.empty() && !reported_no_qos_file_) {
        reported_no_qos_file_ = true;
        error(where, what + ": QoS profile '" + profile +
                         "' named but there is no profiles file (set qos_file on <deployment> or $PLIANT_QOS_FILE)");
      }
      return;
    }
    const auto& names = writer ? profiles_->writers : profiles_->readers;
    if (names.count(profile)) return;
    const char* kind = writer ? "data_writer" : "data_reader";
    error(where, what + ": no " + kind + " profile '" + profile + "' in " + qos_file_ + did_you_mean(profile, keys(names)) +
                     (names.empty() ? "" : "; available: " + join(keys(names))));
  }

  void check_component(const ComponentSpec& c) {
    const std::string comp = "<component name=\"" + c.name + "\" type=\"" + c.type + "\">";
    const DescribeResult& r = describe(c.type);
    if (!r.description) {
      all_described_ = false;
      if (r.unknown_type) {
        error(c.location, comp + ": unknown component type '" + c.type + "'" +
                              did_you_mean(c.type, provider_.known_types()) + ": " + r.error);
      } else {
        error(c.location, comp + ": " + r.error);
      }
      return;
    }
    const ComponentDescription& desc = *r.description;

    std::vector<std::string> param_names;
    for (const auto& p : desc.parameters) param_names.push_back(p.name);
    for (const auto& p : c.params) {
      const pliant::runtime::ParameterSpec* spec = desc.find_parameter(p.name);
      std::string why;
      if (!spec) {
        error(p.location, "<param name=\"" + p.name + "\"> of " + c.name + ": " + c.type + " has no parameter '" +
                              p.name + "'" + did_you_mean(p.name, param_names) +
                              (param_names.empty() ? "; it has none" : "; it has: " + join(param_names)));
      } else if (!spec->parse(p.value, &why)) {
        error(p.location, "<param name=\"" + p.name + "\"> of " + c.name + " (" + c.type + ", " +
                              pliant::runtime::to_string(spec->type) + "): " + why);
      }
    }

    std::vector<std::string> port_names;
    for (const auto& p : desc.ports) port_names.push_back(p.name);
    for (const auto& m : c.ports) {
      if (!desc.find_port(m.name)) {
        error(m.location, "<port name=\"" + m.name + "\"> of " + c.name + ": " + c.type + " has no port '" + m.name +
                              "'" + did_you_mean(m.name, port_names) +
                              (port_names.empty() ? "; it has none" : "; it has: " + join(port_names)));
      }
    }
    for (const auto& port : desc.ports) {
      const PortMapping* m = c.find_port(port.name);
      const SourceLocation& where = m ? m->location : c.location;
      const std::string what =
          m ? "<port name=\"" + port.name + "\"> of " + c.name : comp + " port '" + port.name + "'";
      if (m && m->external && !port.input) {
        error(where, what + ": external=\"true\" only applies to input ports; '" + port.name + "' is an output");
      }
      const std::string topic = c.topic_for(port.name, port.topic);
      if (topic.empty()) {
        error(where, what + ": no topic: " + c.type + " gives no default topic for this port; map it with <port name=\"" +
                         port.name + "\" topic=\"...\"/>");
        continue;
      }
      if (!is_resource_name(topic)) {
        error(where, what + ": default topic '" + port.topic + "' declared by " + c.type + " is not a valid topic name");
        continue;
      }
      const bool explicit_qos = m && !m->qos.empty();
      const std::string qos = explicit_qos ? m->qos : port.qos;
      check_qos(qos, !port.input, where,
                explicit_qos ? "<port name=\"" + port.name + "\" qos=\"" + qos + "\"> of " + c.name
                             : what + " (default QoS of " + c.type + ")");
      TopicInfo& t = topics_[topic];
      t.name = topic;
      t.endpoints.push_back({c.name, port.name, port.type, !port.input, m && m->external, qos, where, what});
    }
  }

  static std::string endpoint_text(const Endpoint& e) {
    return e.instance + "." + e.port + (e.writer ? " writes " : " reads ") + e.type;
  }

  void check_types() {
    for (const auto& [name, t] : topics_) {
      // Writers define what a topic carries; a topic with readers only is judged by its first reader.
      const Endpoint* ref = &t.endpoints.front();
      for (const auto& e : t.endpoints) {
        if (e.writer) {
          ref = &e;
          break;
        }
      }
      for (const auto& e : t.endpoints) {
        if (e.type == ref->type) continue;
        error(e.location, e.element + ": topic '" + name + "': " + endpoint_text(e) + " but " + endpoint_text(*ref) + " (" +
                              ref->location.str() + ")");
      }
    }
  }

  void check_writers() {
    std::vector<std::string> written;
    for (const auto& [name, t] : topics_) {
      for (const auto& e : t.endpoints) {
        if (e.writer) {
          written.push_back(name);
          break;
        }
      }
    }
    for (const auto& [name, t] : topics_) {
      if (std::find(written.begin(), written.end(), name) != written.end()) continue;
      for (const auto& e : t.endpoints) {
        if (e.external) continue;
        error(e.location, e.element + ": topic '" + name + "': " + e.instance + "." + e.port + " reads " + e.type +
                              " but no component of this deployment writes it" + did_you_mean(name, written) +
                              "; if the writer is elsewhere (another host, a tool) mark the port external=\"true\"");
      }
    }
  }

  const ParseResult& parsed_;
  const Deployment& d_;
  DescribeProvider& provider_;
  const CheckOptions& options_;
  CheckReport report_;
  std::map<std::string, DescribeResult> cache_;
  std::map<std::string, TopicInfo> topics_;
  bool all_described_ = true;
  std::string qos_file_;
  std::optional<QosProfiles> profiles_;
  bool reported_no_qos_file_ = false;
};

}  // namespace

CheckReport check_deployment(const ParseResult& parsed, DescribeProvider& provider, const CheckOptions& options) {
  return Checker(parsed, provider, options).run();
}

}  // namespace pliant::deployment
