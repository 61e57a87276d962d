#pragma once
// `pliant check` without the command line: validates a parsed deployment against the
// components' own descriptions (--describe) and the QoS profiles, starting nothing.

#include <string>
#include <vector>

#include "tools/pliant/deployment.hpp"
#include "tools/pliant/describe.hpp"

namespace pliant::deployment {

struct CheckOptions {
  /// Profiles file used when the deployment has no qos_file (the runtime's default); empty:
  /// none, which is then an error only if some port names a QoS profile.
  std::string default_qos_file;
  /// Where container modules (<type>.component.so) are looked up (container_module_dirs);
  /// empty: the check that every component in a <container> has one is skipped.
  std::vector<std::string> module_dirs;
};

/// The directories pliant_container searches for component modules, for component
/// executable directories `component_dirs`: each directory itself, then its
/// ../lib/pliant/components (the build tree's and an installed tree's module directory).
std::vector<std::string> container_module_dirs(const std::vector<std::string>& component_dirs);
/// `<dir>/<type>.component.so` of the first directory holding it; empty when none does.
std::string find_container_module(const std::string& type, const std::vector<std::string>& module_dirs);

/// One port of one instance, wired to a topic.
struct Endpoint {
  std::string instance;
  std::string port;
  std::string type;  ///< IDL type of the port
  bool writer = false;
  bool external = false;  ///< input marked external="true"
  std::string qos;        ///< effective profile name; empty: the file's default profile
  SourceLocation location;  ///< the <port> mapping, else the <component>
  std::string element;      ///< how diagnostics name it: `<port name="in"> of left/listener`
};

struct TopicInfo {
  std::string name;
  std::vector<Endpoint> endpoints;  ///< deployment order
};

struct CheckReport {
  std::vector<Diagnostic> errors;  ///< parse errors first, then check errors
  std::vector<TopicInfo> topics;   ///< sorted by name; complete only when ok()
  bool ok() const { return errors.empty(); }
};

/// Runs every check on `parsed` (including its parse errors in the report). Each type is
/// described once per call. The topic-graph checks (missing writers) only run when the
/// deployment parsed cleanly and every type could be described: with a hole in the graph
/// they would only report consequences of errors already listed.
CheckReport check_deployment(const ParseResult& parsed, DescribeProvider& provider, const CheckOptions& options);

/// The element a diagnostic is about, as its message names it (`<port name="in"> of l`),
/// or "" when the message names none.
std::string diagnostic_element(const Diagnostic& d);

/// `pliant check --json`: one JSON object
///   {"file", "valid", "errors": [{"file", "line", "element", "message", "included_from":
///    ["a.xml:3", ...], "text"}], "deployment": {"name", "domain", "clock", ...},
///    "components": [{"name", "type", "host", "params": {..}, "ports": [{"name",
///    "direction", "type", "topic", "qos", "external"}], "env": {..}, "respawn": {..},
///    "heartbeat_timeout_s", "scheduling", "after": [..], "repeat": {"i": 2, ..}, "container",
///    "location"}], "containers": [{"name", "host", "respawn": {..}, "components": [..],
///    "location"}], "topics": [..]}
/// "components" lists every instance after <repeat> expansion; "repeat" holds the iterations
/// of the repeats an instance came from (empty for an instance written once).
/// "components" and "topics" are what could be resolved; trust them only when "valid".
std::string report_json(const std::string& file, const ParseResult& parsed, const CheckReport& report);

/// `pliant check --args`: every arg the command line can set (Deployment::arg_specs), one
/// block each: "name (default: x | required)", the doc indented below, and where it is declared.
std::string args_text(const Deployment& d);
/// The same as JSON: {"file", "args": [{"name", "default" (null if required), "doc",
/// "value" (this run's, after overrides), "declared_at"}]}.
std::string args_json(const std::string& file, const Deployment& d);

}  // namespace pliant::deployment
