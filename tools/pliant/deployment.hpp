#pragma once
// The deployment model: what a deployment XML file (deployments/README.md, deployment.xsd)
// resolves to once args, includes, groups and substitutions are applied.
//
// This library has no DDS dependency on purpose: `pliant check`, the launcher and tests all
// parse deployments the same way, and parsing must work on machines without a DDS setup.
//
// Contract of load_deployment():
//  - it never throws for bad input; every problem becomes a Diagnostic "file:line: message"
//    and parsing goes on so that one run reports all problems;
//  - ParseResult::deployment is always filled with what could be resolved, but it is only
//    trustworthy when ok() is true;
//  - instance names, port topics and `after` lists in the model are fully resolved
//    (group prefixes applied, leading '/' of absolute names removed).
//  - elements whose if="..." is false or whose unless="..." is true (component, group,
//    include, param) are left out as if they were not written;
//  - command-line args may name args of files included with pass_all_args="true"; one
//    that no reached file declares is an error at the <deployment> element.
//  - <container name="c"> groups components into one process (ContainerSpec); a component
//    joins by being inside it or by process="c". Errors: nested containers, a component
//    inside one container naming another with process=, process= naming no container, a
//    container without components, a duplicate container name, respawn or scheduling
//    attributes on a member (the container's policy applies), a member host other than the
//    container's, and members whose <env> give one variable different values.
//  - <repeat count="N" index="i"> is expanded: its children are parsed N times, with
//    $(index i) standing for 0, 1, ..., N-1 in every attribute below it in the same file
//    (deployments/README.md, "<repeat>"); each resulting instance records the iterations it
//    came from (ComponentSpec::repeat). An error inside a repeat is reported once, for the
//    first iteration that produced it, tagged with that iteration.

#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace pliant::deployment {

struct FileLine {
  std::string file;
  int line = 0;
};

/// Where an element was written. `included_from` lists the <include> elements that led to
/// `file`, innermost first, so an error inside common.xml also says which include pulled it in.
struct SourceLocation {
  std::string file;
  int line = 0;  ///< 1-based; 0 when the problem concerns the file as a whole
  std::vector<FileLine> included_from;

  /// "file:line" (or "file" when line is 0).
  std::string str() const;
};

struct Diagnostic {
  SourceLocation where;
  std::string message;

  /// "file:line: message (included from a.xml:5, from b.xml:2)"
  std::string str() const;
};

enum class ClockKind { wall, sim };
/// How the clock master drives sim time (components/runtime/include/pliant/runtime/clock.hpp).
enum class ClockMode { lockstep, free, ticks };
/// "lockstep", "free", "ticks".
const char* to_string(ClockMode mode);

struct ClockSpec {
  ClockKind kind = ClockKind::wall;
  double real_time_factor = 1.0;  ///< sim seconds per wall second, > 0 (sim only)
  double sim_step = 0.005;        ///< s, clock tick of the master, > 0 (sim only; ticks mode)
  ClockMode mode = ClockMode::free;  ///< clock_mode="free|lockstep|ticks" (sim only)
  std::string master;             ///< resolved instance name publishing pliant/clock (sim only)
};

struct Param {
  std::string name;
  std::string value;  ///< substituted text, validated against the type's --describe later
  SourceLocation location;
};

struct PortMapping {
  std::string name;
  std::string topic;  ///< resolved DDS topic name; empty: the port's default topic (see topic_for)
  std::string qos;    ///< profile name; empty: the port's default QoS from --describe
  bool external = false;  ///< input whose writer lives outside this deployment
  SourceLocation location;
};

struct EnvVar {
  std::string name;
  std::string value;
  SourceLocation location;
};

/// Restart policy of a component (attributes respawn, respawn_delay, respawn_max_delay,
/// max_retries). Restarts back off exponentially: the n-th restart in a row waits
/// delay_s * 2^(n-1), capped at max_delay_s; a process that stayed up kBackoffReset before it
/// exited starts the sequence again at delay_s (the count toward max_retries is not reset).
struct RespawnPolicy {
  static constexpr int kUnlimited = -1;      ///< max_retries="unlimited"
  static constexpr double kBackoffReset = 10.0;  ///< s of uptime after which the delay is delay_s again

  bool enabled = false;
  double delay_s = 1.0;       ///< s between the first exit and its restart, >= 0
  double max_delay_s = 30.0;  ///< s, cap of the backed-off delay, >= delay_s
  int max_retries = 3;        ///< restarts before the launcher gives up, >= 0, or kUnlimited

  bool unlimited() const { return max_retries == kUnlimited; }
  /// Delay before restart number `consecutive` (1-based) of an uninterrupted series.
  double delay_for(int consecutive) const;
  /// "3" or "unlimited", for messages.
  std::string retries_text() const;
};

/// How the component's process is scheduled (attribute scheduling="..."), applied by the
/// launcher to the process before it executes the component, so every thread it starts
/// inherits it. Real-time policies need CAP_SYS_NICE or an RLIMIT_RTPRIO allowance: without
/// them the component starts with the default policy and a warning in its log.
struct SchedulingPolicy {
  enum class Kind { kInherit, kFifo, kRoundRobin, kNice };
  Kind kind = Kind::kInherit;
  int value = 0;  ///< priority 1..99 for kFifo/kRoundRobin; nice -20..19 for kNice

  /// "inherit", "fifo:P", "rr:P" or "nice:N" (the attribute's syntax).
  std::string to_string() const;
  /// Parses the attribute's syntax; nullopt and `why` set when it is not one of those forms.
  static std::optional<SchedulingPolicy> parse(const std::string& text, std::string* why);
};

/// One enclosing <repeat> of an instance: the index name and this instance's value of it.
struct RepeatIndex {
  std::string name;
  long long value = 0;
  int line = 0;  ///< the <repeat> element's line (in the file that declares it)
};

/// A <repeat>'s count is at most this, and a deployment expands to at most kMaxInstances
/// instances: a typo (count="1000000") must be an error, not a parse that never ends.
inline constexpr long long kMaxRepeatCount = 1000;
inline constexpr std::size_t kMaxInstances = 10000;

/// "i=2, j=0": how messages and `pliant check` name an iteration.
std::string repeat_text(const std::vector<RepeatIndex>& indices);

struct ComponentSpec {
  std::string name;  ///< resolved instance name, e.g. "left/talker"
  std::string type;  ///< component type = executable name
  std::string ns;    ///< group prefix the instance was declared in, "" or "a/b/"
  /// Host to run on; empty (and "localhost") means the host `pliant launch` runs on.
  std::string host;
  std::vector<Param> params;        ///< document order, unique names
  std::vector<PortMapping> ports;   ///< document order, unique names; unmapped ports use defaults
  std::vector<EnvVar> env;          ///< document order, unique names
  RespawnPolicy respawn;
  /// s without a status sample after which the launcher declares the running process hung
  /// (attribute heartbeat_timeout on the component, else on <deployment>, else 5 s).
  double heartbeat_timeout_s = 5.0;
  SchedulingPolicy scheduling;
  std::vector<std::string> after;   ///< resolved instance names to start before this one
  /// Resolved name of the <container> it runs in (written inside it, or process="name");
  /// empty: a process of its own. A container's components share its host and respawn policy.
  std::string container;
  /// The <repeat>s this instance was expanded from, outermost first (through includes too);
  /// empty for an instance written once.
  std::vector<RepeatIndex> repeat;
  SourceLocation location;

  const Param* find_param(const std::string& name) const;
  const PortMapping* find_port(const std::string& name) const;
  /// The DDS topic of port `port`: its mapping if one gives a topic, else `default_topic`
  /// (from --describe) resolved in this instance's group, exactly as the launcher wires it.
  std::string topic_for(const std::string& port, const std::string& default_topic) const;
};

/// <container name="c"> (deployments/README.md, "<container>"): its components run in one
/// process, pliant_container, on one DDS participant. Components join it by being written
/// inside it or by process="c"; the launcher starts, supervises and restarts it as one.
struct ContainerSpec {
  std::string name;  ///< resolved (group prefix applied)
  std::string host;  ///< host of its components; empty: the host `pliant launch` runs on
  RespawnPolicy respawn;  ///< of the whole container (a member's own respawn attributes are errors)
  std::vector<std::string> members;  ///< resolved instance names, deployment order
  std::vector<RepeatIndex> repeat;   ///< the <repeat>s it was expanded from
  SourceLocation location;
};

/// A deployment argument as declared (for `pliant check --args`).
struct ArgSpec {
  std::string name;
  std::optional<std::string> default_value;  ///< the default as written (unsubstituted); nullopt: required
  std::string doc;
  std::string value;  ///< the resolved value of this run ("" when it could not be resolved)
  /// Where it is declared: the top-level file, or a file included with pass_all_args="true"
  /// (whose args the command line may set too when the including files do not declare them).
  SourceLocation location;
};

struct Deployment {
  std::string name;
  int domain = 0;  ///< DDS domain id, 0..232
  ClockSpec clock;
  /// Fast DDS XML profiles; empty: the runtime's default (pliant::runtime::default_profiles_file).
  std::string qos_file;
  std::vector<ComponentSpec> components;  ///< document order, depth first through includes
  std::vector<ContainerSpec> containers;  ///< document order
  std::map<std::string, std::string> args;  ///< resolved values of the top-level file's args
  /// Every arg the command line can set, in declaration order: the top-level file's, then
  /// those of files included with pass_all_args="true" that no including file declares.
  std::vector<ArgSpec> arg_specs;
  /// Default heartbeat timeout of its components (attribute heartbeat_timeout), s.
  double heartbeat_timeout_s = 5.0;
  std::string source_file;  ///< the top-level file as given
  SourceLocation location;  ///< the <deployment> element

  const ComponentSpec* find_component(const std::string& name) const;
  const ContainerSpec* find_container(const std::string& name) const;
};

struct ParseResult {
  Deployment deployment;
  std::vector<Diagnostic> errors;
  bool ok() const { return errors.empty(); }
};

/// Parses and resolves `path` with command-line `args` (name -> value) overriding the
/// top-level file's <arg> defaults. Reads included files from disk; nothing else.
ParseResult load_deployment(const std::string& path, const std::map<std::string, std::string>& args);

struct ArgOverrides {
  std::map<std::string, std::string> args;  ///< name -> value; a later name:=value wins
  std::vector<std::string> rest;            ///< arguments that are not name:=value, in order
  std::vector<std::string> errors;          ///< e.g. ":=x" (no name) or a name that is no identifier
};

/// Splits command-line arguments into `name:=value` overrides and the rest. The value is
/// everything after the first ":=", so `name:="a b c"` (one argv element "name:=a b c" after
/// the shell removed the quotes) gives "a b c"; one pair of quotes that survived the shell
/// (e.g. from a script that quoted twice) is removed as well.
ArgOverrides parse_arg_overrides(const std::vector<std::string>& argv);
ArgOverrides parse_arg_overrides(int argc, const char* const* argv);

/// Resolves `name` in group prefix `ns` ("" or "a/b/"): "/x" -> "x" (absolute),
/// "x" -> ns + "x". Used for instance names, topics and `after` references alike.
std::string resolve_name(const std::string& ns, const std::string& name);

}  // namespace pliant::deployment
