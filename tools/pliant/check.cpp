#include "tools/pliant/check.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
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
    check_container_modules();
    check_types();
    if (parsed_.ok() && all_described_) check_writers();
    if (all_described_ && profiles_) check_qos_pairs();
    for (auto& [name, t] : topics_) report_.topics.push_back(std::move(t));
    return std::move(report_);
  }

 private:
  void error(const SourceLocation& where, std::string message) {
    report_.errors.push_back({where, std::move(message)});
  }

  /// pliant_container runs a type from its module: a member type without one cannot start.
  void check_container_modules() {
    if (options_.module_dirs.empty()) return;
    std::map<std::string, bool> found;
    for (const auto& c : d_.components) {
      if (c.container.empty()) continue;
      const DescribeResult& r = describe(c.type);
      if (!r.description) continue;  // unknown or broken type: reported already
      auto it = found.find(c.type);
      if (it == found.end()) it = found.emplace(c.type, !find_container_module(c.type, options_.module_dirs).empty()).first;
      if (it->second) continue;
      error(c.location, "<component name=\"" + c.name + "\">: it runs in container '" + c.container +
                            "', but component type '" + c.type + "' has no container module '" + c.type +
                            ".component.so' in " + join(options_.module_dirs) +
                            " (built by pliant_add_component; rebuild the type, or run it as a process of its own)");
    }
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
      // Only scorers may read the bench's truth (README "Benches and truth"): a chain that sees
      // truth/* no longer has to earn its result.
      if (port.input && topic.rfind("truth/", 0) == 0 && desc.role != "scorer") {
        error(where, what + ": reads '" + topic + "', but only components whose role is scorer may read truth/* topics (" +
                         c.type + " declares role " + desc.role + ")");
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

  /// Every writer/reader pair of a topic through the DDS request/offered rules, with the
  /// profiles' policies: a pair that would never match (or never deliver) is an error at the
  /// reader, naming the writer's element and line too.
  void check_qos_pairs() {
    for (const auto& [name, t] : topics_) {
      for (const auto& w : t.endpoints) {
        if (!w.writer) continue;
        const auto wq = profiles_->writer_qos.find(w.qos);
        if (wq == profiles_->writer_qos.end()) continue;  // unknown profile: reported already
        for (const auto& r : t.endpoints) {
          if (r.writer || r.type != w.type) continue;     // a type mismatch is reported already
          const auto rq = profiles_->reader_qos.find(r.qos);
          if (rq == profiles_->reader_qos.end()) continue;
          pliant::topic::Endpoint we, re;
          we.kind = pliant::topic::EndpointKind::kWriter;
          re.kind = pliant::topic::EndpointKind::kReader;
          we.topic = re.topic = name;
          we.type = re.type = w.type;
          we.qos = wq->second.qos;
          re.qos = rq->second.qos;
          const auto why = pliant::topic::incompatibilities(we, re);
          if (why.empty()) continue;
          error(r.location, r.element + ": topic '" + name + "': QoS of reader profile '" + r.qos + "' (" + qos_file_ +
                                ":" + std::to_string(rq->second.line) + ") is incompatible with " + w.element +
                                " (" + w.location.str() + ", writer profile '" + w.qos + "', " + qos_file_ + ":" +
                                std::to_string(wq->second.line) + "): " + join(why, "; "));
        }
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
  std::vector<std::string> types;
  for (const auto& c : parsed.deployment.components) types.push_back(c.type);
  provider.prefetch(types);  // every describe at once, not one after the other
  return Checker(parsed, provider, options).run();
}

std::vector<std::string> container_module_dirs(const std::vector<std::string>& component_dirs) {
  std::vector<std::string> out;
  for (const auto& d : component_dirs) {
    out.push_back(d);
    out.push_back((std::filesystem::path(d) / ".." / "lib" / "pliant" / "components").lexically_normal().string());
  }
  return out;
}

std::string find_container_module(const std::string& type, const std::vector<std::string>& module_dirs) {
  for (const auto& d : module_dirs) {
    const std::string p = d + "/" + type + ".component.so";
    std::error_code ec;
    if (std::filesystem::is_regular_file(p, ec)) return p;
  }
  return {};
}

std::string diagnostic_element(const Diagnostic& d) {
  const std::string& m = d.message;
  if (!m.empty() && m[0] == '<') {
    const auto colon = m.find(": ");
    return colon == std::string::npos ? std::string() : m.substr(0, colon);
  }
  const auto open = m.find('<');
  const auto close = open == std::string::npos ? open : m.find('>', open);
  return close == std::string::npos ? std::string() : m.substr(open, close - open + 1);
}

namespace {

nlohmann::json location_json(const SourceLocation& where) {
  nlohmann::json from = nlohmann::json::array();
  for (const auto& f : where.included_from) from.push_back(f.file + ":" + std::to_string(f.line));
  return from;
}

nlohmann::json respawn_json(const RespawnPolicy& r) {
  nlohmann::json j{{"enabled", r.enabled}, {"delay_s", r.delay_s}, {"max_delay_s", r.max_delay_s}};
  if (r.unlimited())
    j["max_retries"] = "unlimited";
  else
    j["max_retries"] = r.max_retries;
  return j;
}

}  // namespace

std::string report_json(const std::string& file, const ParseResult& parsed, const CheckReport& report) {
  using nlohmann::json;
  const Deployment& d = parsed.deployment;
  json errors = json::array();
  for (const auto& e : report.errors) {
    errors.push_back({{"file", e.where.file},
                      {"line", e.where.line},
                      {"element", diagnostic_element(e)},
                      {"message", e.message},
                      {"included_from", location_json(e.where)},
                      {"text", e.str()}});
  }
  // Ports as wired: the checker resolved every declared port to its topic and profile.
  std::map<std::string, std::vector<json>> ports;
  json topics = json::array();
  for (const auto& t : report.topics) {
    json endpoints = json::array();
    for (const auto& e : t.endpoints) {
      ports[e.instance].push_back({{"name", e.port},
                                   {"direction", e.writer ? "output" : "input"},
                                   {"type", e.type},
                                   {"topic", t.name},
                                   {"qos", e.qos},
                                   {"external", e.external}});
      endpoints.push_back({{"instance", e.instance}, {"port", e.port}, {"writer", e.writer}, {"qos", e.qos}});
    }
    topics.push_back({{"name", t.name}, {"type", t.endpoints.empty() ? "" : t.endpoints.front().type},
                      {"endpoints", endpoints}});
  }
  json components = json::array();
  for (const auto& c : d.components) {
    json params = json::object(), env = json::object();
    for (const auto& p : c.params) params[p.name] = p.value;
    for (const auto& e : c.env) env[e.name] = e.value;
    auto& mine = ports[c.name];
    std::sort(mine.begin(), mine.end(), [](const json& a, const json& b) { return a["name"] < b["name"]; });
    // The iterations of the <repeat>s the instance was expanded from: {"i": 2, "j": 0}.
    json repeat = json::object();
    for (const auto& r : c.repeat) repeat[r.name] = r.value;
    components.push_back({{"name", c.name},
                          {"type", c.type},
                          {"host", c.host},
                          {"params", params},
                          {"ports", mine},
                          {"env", env},
                          {"respawn", respawn_json(c.respawn)},
                          {"heartbeat_timeout_s", c.heartbeat_timeout_s},
                          {"scheduling", c.scheduling.to_string()},
                          {"after", c.after},
                          {"repeat", repeat},
                          {"container", c.container},
                          {"location", c.location.str()}});
  }
  json containers = json::array();
  for (const auto& k : d.containers) {
    containers.push_back({{"name", k.name},
                          {"host", k.host},
                          {"respawn", respawn_json(k.respawn)},
                          {"components", k.members},
                          {"location", k.location.str()}});
  }
  json deployment{{"name", d.name},
                  {"domain", d.domain},
                  {"clock", d.clock.kind == ClockKind::sim ? "sim" : "wall"},
                  {"qos_file", d.qos_file},
                  {"heartbeat_timeout_s", d.heartbeat_timeout_s}};
  if (d.clock.kind == ClockKind::sim) {
    deployment["real_time_factor"] = d.clock.real_time_factor;
    deployment["sim_step"] = d.clock.sim_step;
    deployment["clock_master"] = d.clock.master;
  }
  json out{{"file", file},     {"valid", report.ok()},       {"errors", errors},
           {"deployment", deployment}, {"components", components}, {"containers", containers},
           {"topics", topics}};
  return out.dump(2);
}

std::string args_text(const Deployment& d) {
  std::string out;
  for (const auto& a : d.arg_specs) {
    out += a.name + (a.default_value ? " (default: \"" + *a.default_value + "\")" : std::string(" (required)"));
    if (a.default_value && a.value != *a.default_value) out += " = \"" + a.value + "\"";
    out += "\n";
    if (!a.doc.empty()) out += "    " + a.doc + "\n";
    out += "    declared at " + a.location.str() + "\n";
  }
  return out;
}

std::string args_json(const std::string& file, const Deployment& d) {
  using nlohmann::json;
  json args = json::array();
  for (const auto& a : d.arg_specs) {
    args.push_back({{"name", a.name},
                    {"default", a.default_value ? json(*a.default_value) : json(nullptr)},
                    {"doc", a.doc},
                    {"value", a.value},
                    {"declared_at", a.location.str()}});
  }
  return json{{"file", file}, {"args", args}}.dump(2);
}

}  // namespace pliant::deployment
