#include "tools/pliant/deployment.hpp"

#include <tinyxml2.h>

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <set>
#include <sstream>

#include "tools/pliant/text_util.hpp"

namespace pliant::deployment {

namespace fs = std::filesystem;
using tinyxml2::XMLElement;

std::string SourceLocation::str() const {
  return line > 0 ? file + ":" + std::to_string(line) : file;
}

std::string Diagnostic::str() const {
  std::string out = where.str() + ": " + message;
  for (size_t i = 0; i < where.included_from.size(); ++i) {
    const auto& site = where.included_from[i];
    out += (i == 0 ? " (included from " : ", from ") + site.file + ":" + std::to_string(site.line);
  }
  if (!where.included_from.empty()) out += ")";
  return out;
}

std::string SchedulingPolicy::to_string() const {
  switch (kind) {
    case Kind::kInherit: return "inherit";
    case Kind::kFifo: return "fifo:" + std::to_string(value);
    case Kind::kRoundRobin: return "rr:" + std::to_string(value);
    case Kind::kNice: return "nice:" + std::to_string(value);
  }
  return "inherit";
}

std::optional<SchedulingPolicy> SchedulingPolicy::parse(const std::string& text, std::string* why) {
  const std::string expected = "expected inherit, fifo:P or rr:P (priority 1..99) or nice:N (-20..19)";
  if (text == "inherit") return SchedulingPolicy{};
  const auto colon = text.find(':');
  if (colon == std::string::npos) {
    if (why) *why = "unknown scheduling; " + expected;
    return std::nullopt;
  }
  const std::string kind = text.substr(0, colon);
  SchedulingPolicy p;
  long long lo = 1, hi = 99;
  if (kind == "fifo") {
    p.kind = Kind::kFifo;
  } else if (kind == "rr") {
    p.kind = Kind::kRoundRobin;
  } else if (kind == "nice") {
    p.kind = Kind::kNice;
    lo = -20;
    hi = 19;
  } else {
    if (why) *why = "unknown policy '" + kind + "'; " + expected;
    return std::nullopt;
  }
  const auto v = parse_integer(text.substr(colon + 1));
  if (!v || *v < lo || *v > hi) {
    if (why)
      *why = "'" + text.substr(colon + 1) + "' is not " + (p.kind == Kind::kNice ? "a nice value" : "a priority") +
             " in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    return std::nullopt;
  }
  p.value = static_cast<int>(*v);
  return p;
}

double RespawnPolicy::delay_for(int consecutive) const {
  double d = delay_s;
  for (int i = 1; i < consecutive && d < max_delay_s; ++i) d *= 2;
  return std::min(d, std::max(max_delay_s, delay_s));
}

std::string repeat_text(const std::vector<RepeatIndex>& indices) {
  std::string out;
  for (const auto& r : indices) out += (out.empty() ? "" : ", ") + r.name + "=" + std::to_string(r.value);
  return out;
}

std::string RespawnPolicy::retries_text() const {
  return unlimited() ? std::string("unlimited") : std::to_string(max_retries);
}

const Param* ComponentSpec::find_param(const std::string& n) const {
  for (const auto& p : params)
    if (p.name == n) return &p;
  return nullptr;
}

const PortMapping* ComponentSpec::find_port(const std::string& n) const {
  for (const auto& p : ports)
    if (p.name == n) return &p;
  return nullptr;
}

std::string ComponentSpec::topic_for(const std::string& port, const std::string& default_topic) const {
  if (const PortMapping* m = find_port(port); m && !m->topic.empty()) return m->topic;
  if (default_topic.empty()) return {};
  return resolve_name(ns, default_topic);
}

const ContainerSpec* Deployment::find_container(const std::string& n) const {
  for (const auto& c : containers)
    if (c.name == n) return &c;
  return nullptr;
}

const ComponentSpec* Deployment::find_component(const std::string& n) const {
  for (const auto& c : components)
    if (c.name == n) return &c;
  return nullptr;
}

std::string resolve_name(const std::string& ns, const std::string& name) {
  if (!name.empty() && name[0] == '/') return name.substr(1);
  return ns + name;
}

ArgOverrides parse_arg_overrides(const std::vector<std::string>& argv) {
  ArgOverrides out;
  for (const auto& a : argv) {
    const size_t pos = a.find(":=");
    if (pos == std::string::npos) {
      out.rest.push_back(a);
      continue;
    }
    const std::string name = a.substr(0, pos);
    std::string value = a.substr(pos + 2);
    if (!is_identifier(name)) {
      out.errors.push_back("bad argument '" + a + "': expected name:=value with name made of letters, digits and '_'");
      continue;
    }
    if (value.size() >= 2 && (value.front() == '"' || value.front() == '\'') && value.back() == value.front()) {
      value = value.substr(1, value.size() - 2);
    }
    out.args[name] = value;
  }
  return out;
}

ArgOverrides parse_arg_overrides(int argc, const char* const* argv) {
  return parse_arg_overrides(std::vector<std::string>(argv, argv + argc));
}

const char* to_string(ClockMode mode) {
  switch (mode) {
    case ClockMode::lockstep: return "lockstep";
    case ClockMode::free: return "free";
    case ClockMode::ticks: return "ticks";
  }
  return "lockstep";
}

namespace {

/// An argument handed to a file: from the command line (line 0) or an <include> child.
struct GivenArg {
  std::string value;
  int line = 0;
};

/// One file being parsed: its args and where it was included from.
struct Scope {
  std::string file;  ///< as displayed in diagnostics
  std::string dir;   ///< absolute directory, the value of $(dirname)
  std::vector<FileLine> included_from;
  std::vector<std::string> file_stack;  ///< canonical paths, outermost first (include cycles)
  std::map<std::string, std::string> args;
  std::vector<std::string> arg_names;  ///< declaration order, for messages
  std::set<std::string> broken_args;   ///< their default failed: uses report nothing more
  /// Args handed to this file that it does not declare (from the command line, or forwarded
  /// by pass_all_args="true"): a pass_all_args include forwards them further.
  std::map<std::string, GivenArg> passthrough;
  /// The command line can set this file's undeclared-above args (top level, or reached only
  /// through pass_all_args includes): they are listed by `pliant check --args`.
  bool command_line_reachable = false;
  /// The <repeat>s of this file being expanded around the element parsed now, outermost
  /// first: what $(index NAME) sees.
  std::vector<RepeatIndex> indices;
  /// The includers' repeats around the <include> that led here: recorded on instances and
  /// named in errors, but invisible to $(index) (a file sees only its own names, as with args).
  std::vector<RepeatIndex> outer_indices;

  std::vector<RepeatIndex> all_indices() const {
    std::vector<RepeatIndex> all = outer_indices;
    all.insert(all.end(), indices.begin(), indices.end());
    return all;
  }
};

/// Result of reading one attribute. `failed` means an error has been reported already.
struct Attr {
  enum State { absent, failed, ok } state = absent;
  std::string value;
  bool present() const { return state != absent; }
  explicit operator bool() const { return state == ok; }
};

std::string display_path(const fs::path& p) {
  std::error_code ec;
  const fs::path cwd = fs::current_path(ec);
  if (!ec && p.is_absolute()) {
    const fs::path rel = p.lexically_proximate(cwd);
    if (!rel.empty() && *rel.begin() != "..") return rel.string();
  }
  return p.lexically_normal().string();
}

std::string absolute_dir_of(const fs::path& file) {
  std::error_code ec;
  fs::path abs = fs::absolute(file, ec);
  if (ec) abs = file;
  return abs.lexically_normal().parent_path().string();
}

std::string real_text(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

std::string trim(std::string_view s) {
  const size_t b = s.find_first_not_of(" \t\r\n");
  if (b == std::string_view::npos) return {};
  const size_t e = s.find_last_not_of(" \t\r\n");
  return std::string(s.substr(b, e - b + 1));
}

/// xmlns, xmlns:* and xsi:* (e.g. xsi:noNamespaceSchemaLocation="deployment.xsd" for editors)
/// belong to XML itself, not to the format.
bool is_schema_attribute(const std::string& name) {
  return name == "xmlns" || name.rfind("xmlns:", 0) == 0 || name.rfind("xsi:", 0) == 0;
}

/// `<component name="talker">`: how diagnostics name an element, with the attribute
/// that identifies it as written in the file.
std::string describe(const XMLElement* e) {
  std::string out = "<" + std::string(e->Name());
  for (const char* key : {"name", "ns", "file", "index"}) {
    if (const char* v = e->Attribute(key)) {
      out += " " + std::string(key) + "=\"" + v + "\"";
      break;
    }
  }
  return out + ">";
}

class Parser {
 public:
  ParseResult run(const std::string& path, const std::map<std::string, std::string>& overrides);

 private:
  void error(const Scope& s, int line, std::string message) {
    Diagnostic d{location(s, line), std::move(message)};
    if (!s.indices.empty() || !s.outer_indices.empty()) {
      // A repeat's children are parsed once per iteration: an error every iteration makes
      // is reported once, for the first one.
      if (!reported_in_repeat_.insert(d.str()).second) return;
      d.message += " (in <repeat> iteration " + repeat_text(s.all_indices()) + ")";
    }
    result_.errors.push_back(std::move(d));
  }
  static SourceLocation location(const Scope& s, int line) { return {s.file, line, s.included_from}; }

  /// `include` is the <include> element when `path` is an included file (errors reading it
  /// belong to the include), else null.
  bool load(const Scope& s, const fs::path& path, tinyxml2::XMLDocument& doc, const Scope* includer,
            const XMLElement* include);
  void check_attributes(const Scope& s, const XMLElement* e, const std::vector<std::string>& allowed);
  void check_no_text(const Scope& s, const XMLElement* e);
  std::optional<std::string> substitute(const Scope& s, const XMLElement* e, const char* attr, const std::string& raw);
  Attr get(const Scope& s, const XMLElement* e, const char* attr, bool required = false);
  // Numbers may carry surrounding whitespace, as XML Schema's numeric types allow.
  std::optional<double> get_real(const Scope& s, const XMLElement* e, const char* attr, double min, bool min_inclusive);
  std::optional<long long> get_integer(const Scope& s, const XMLElement* e, const char* attr, long long min, long long max);
  std::optional<bool> get_bool(const Scope& s, const XMLElement* e, const char* attr);
  /// if="..." / unless="...": whether `e` takes part. Only true/false/1/0 are conditions;
  /// anything else is an error at e's line and leaves the element out.
  bool enabled(const Scope& s, const XMLElement* e);

  /// `explicit_given`: set by the command line or by <arg> children of the include (an arg
  /// the file does not declare is an error there); `forwarded`: handed on by
  /// pass_all_args="true" (args the file does not declare pass through to its includes).
  void declare_args(Scope& s, const XMLElement* root, const std::map<std::string, GivenArg>& explicit_given,
                    const std::map<std::string, GivenArg>& forwarded, const Scope* includer,
                    const XMLElement* include);
  void top_level_attributes(Scope& s, const XMLElement* root);
  void children(Scope& s, const XMLElement* parent, const std::string& ns, bool is_root);
  void include(Scope& s, const XMLElement* e, const std::string& ns);
  void group(Scope& s, const XMLElement* e, const std::string& ns);
  void repeat(Scope& s, const XMLElement* e, const std::string& ns);
  void component(Scope& s, const XMLElement* e, const std::string& ns);
  void container(Scope& s, const XMLElement* e, const std::string& ns);
  /// host="..." of a component or container; nullopt when absent or bad (reported).
  std::optional<std::string> host_attribute(const Scope& s, const XMLElement* e);
  /// respawn, respawn_delay, respawn_max_delay, max_retries of a component or container.
  void respawn_attributes(const Scope& s, const XMLElement* e, RespawnPolicy& policy);
  void resolve_references();
  void resolve_containers();
  void check_container_start_order();

  ParseResult result_;
  std::map<std::string, SourceLocation> instances_;
  /// `after` as written, parallel to result_.deployment.components, for messages.
  std::vector<std::vector<std::string>> after_written_;
  std::optional<std::pair<std::string, int>> clock_master_;  ///< resolved name, line
  /// Command-line args the top-level file does not declare, and whether some file reached
  /// through pass_all_args declared them (else they are reported at the end).
  std::map<std::string, bool> undeclared_overrides_;
  /// Errors met inside a repeat so far (Diagnostic::str() before the iteration tag).
  std::set<std::string> reported_in_repeat_;
  bool instance_cap_reported_ = false;
  /// The <container> being parsed (resolved name, line), across includes; empty outside one.
  std::optional<std::pair<std::string, int>> current_container_;
  /// process="..." as written, parallel to result_.deployment.components, with its line (0: none).
  std::vector<std::pair<std::string, int>> process_written_;
};

bool Parser::load(const Scope& s, const fs::path& path, tinyxml2::XMLDocument& doc, const Scope* includer,
                  const XMLElement* include) {
  std::error_code ec;
  const bool regular = fs::is_regular_file(path, ec);
  std::ifstream in;
  if (regular) in.open(path, std::ios::binary);
  std::ostringstream text;
  if (in) text << in.rdbuf();
  if (!regular || !in) {
    const std::string reason = !fs::exists(path, ec) ? "no such file" : !regular ? "not a regular file" : "unreadable";
    const std::string why = "cannot read file '" + path.string() + "' (" + reason + ")";
    if (includer) {
      error(*includer, include->GetLineNum(), describe(include) + ": " + why);
    } else {
      error(s, 0, why);
    }
    return false;
  }
  const std::string content = text.str();
  if (doc.Parse(content.data(), content.size()) != tinyxml2::XML_SUCCESS) {
    // ErrorStr() is "Error=NAME ErrorID=.. Line number=N: detail"; keep name and detail only.
    std::string detail = doc.ErrorStr() ? doc.ErrorStr() : "";
    const size_t colon = detail.find(": ");
    detail = colon == std::string::npos ? std::string() : ": " + detail.substr(colon + 2);
    error(s, doc.ErrorLineNum(), std::string("malformed XML (") + doc.ErrorName() + ")" + detail);
    return false;
  }
  return true;
}

void Parser::check_attributes(const Scope& s, const XMLElement* e, const std::vector<std::string>& allowed) {
  for (const tinyxml2::XMLAttribute* a = e->FirstAttribute(); a; a = a->Next()) {
    if (is_schema_attribute(a->Name())) continue;
    if (std::find(allowed.begin(), allowed.end(), a->Name()) == allowed.end()) {
      error(s, e->GetLineNum(),
            describe(e) + ": unknown attribute '" + a->Name() + "'" + did_you_mean(a->Name(), allowed) +
                "; allowed: " + join(allowed));
    }
  }
}

void Parser::check_no_text(const Scope& s, const XMLElement* e) {
  for (const tinyxml2::XMLNode* n = e->FirstChild(); n; n = n->NextSibling()) {
    if (const auto* t = n->ToText(); t && !trim(t->Value()).empty()) {
      error(s, t->GetLineNum(), describe(e) + ": unexpected text '" + trim(t->Value()) + "'; values go into attributes");
    }
  }
}

std::optional<std::string> Parser::substitute(const Scope& s, const XMLElement* e, const char* attr,
                                              const std::string& raw) {
  const int line = e->GetLineNum();
  const std::string where = describe(e) + " " + attr + "=\"" + raw + "\"";
  std::string out;
  size_t pos = 0;
  while (true) {
    const size_t start = raw.find("$(", pos);
    if (start == std::string::npos) break;
    out += raw.substr(pos, start - pos);
    const size_t close = raw.find(')', start + 2);
    if (close == std::string::npos) {
      error(s, line, where + ": unterminated substitution '" + raw.substr(start) + "' (missing ')')");
      return std::nullopt;
    }
    const std::string inner = raw.substr(start + 2, close - start - 2);
    const std::vector<std::string> words = split_any(inner, " \t\r\n");
    // The keyword must follow "$(" directly, as deployment.xsd recognises substitutions.
    const std::string keyword = words.empty() || std::isspace(static_cast<unsigned char>(inner[0])) ? std::string() : words[0];
    if (keyword == "arg" && words.size() == 2) {
      const std::string& name = words[1];
      if (s.broken_args.count(name)) return std::nullopt;
      const auto it = s.args.find(name);
      if (it == s.args.end()) {
        error(s, line,
              where + ": unknown arg '" + name + "' in $(arg " + name + ")" + did_you_mean(name, s.arg_names) +
                  (s.arg_names.empty() ? "; this file declares no args" : "; declared: " + join(s.arg_names)));
        return std::nullopt;
      }
      out += it->second;
    } else if (keyword == "env" && words.size() >= 2) {
      const std::string& name = words[1];
      const char* value = std::getenv(name.c_str());
      if (value) {
        out += value;
      } else if (words.size() >= 3) {
        // The default is everything after the name, inner spacing kept: $(env X a  b) -> "a  b".
        const size_t name_at = inner.find(name, inner.find("env") + 3);
        out += trim(inner.substr(name_at + name.size()));
      } else {
        error(s, line,
              where + ": environment variable '" + name + "' is not set (give a default: $(env " + name +
                  " VALUE))");
        return std::nullopt;
      }
    } else if (keyword == "dirname" && words.size() == 1) {
      out += s.dir;
    } else if (keyword == "index" && words.size() == 2) {
      const std::string& name = words[1];
      const auto it = std::find_if(s.indices.rbegin(), s.indices.rend(),
                                   [&](const RepeatIndex& r) { return r.name == name; });
      if (it == s.indices.rend()) {
        std::string msg = where + ": $(index " + name + ") outside a <repeat index=\"" + name + "\">";
        if (!s.indices.empty()) {
          std::vector<std::string> names;
          for (const auto& r : s.indices) names.push_back(r.name);
          msg += did_you_mean(name, names) + "; indices of the enclosing repeats: " + join(names);
        } else if (!s.outer_indices.empty()) {
          msg += "; an included file does not see its includer's indices: pass one as an arg (<arg name=\"" + name +
                 "\" value=\"$(index " + name + ")\"/> in the <include>) and use $(arg " + name + ")";
        }
        error(s, line, msg);
        return std::nullopt;
      }
      out += std::to_string(it->value);
    } else {
      error(s, line,
            where + ": bad substitution '$(" + inner +
                ")'; expected $(arg NAME), $(env NAME), $(env NAME DEFAULT), $(dirname) or $(index NAME)");
      return std::nullopt;
    }
    pos = close + 1;
  }
  out += raw.substr(pos);
  return out;
}

Attr Parser::get(const Scope& s, const XMLElement* e, const char* attr, bool required) {
  const char* raw = e->Attribute(attr);
  if (!raw) {
    if (required) {
      error(s, e->GetLineNum(), describe(e) + ": missing required attribute '" + attr + "'");
      return {Attr::failed, {}};
    }
    return {Attr::absent, {}};
  }
  auto value = substitute(s, e, attr, raw);
  if (!value) return {Attr::failed, {}};
  return {Attr::ok, *value};
}

std::optional<double> Parser::get_real(const Scope& s, const XMLElement* e, const char* attr, double min,
                                       bool min_inclusive) {
  const Attr a = get(s, e, attr);
  if (!a) return std::nullopt;
  const auto v = parse_real(trim(a.value));
  const std::string where = describe(e) + " " + attr + "=\"" + a.value + "\"";
  if (!v) {
    error(s, e->GetLineNum(), where + ": not a number (expected a real such as 0.5)");
    return std::nullopt;
  }
  if (min_inclusive ? *v < min : *v <= min) {
    std::ostringstream bound;
    bound << min;
    error(s, e->GetLineNum(), where + ": must be " + (min_inclusive ? ">= " : "> ") + bound.str());
    return std::nullopt;
  }
  return v;
}

std::optional<long long> Parser::get_integer(const Scope& s, const XMLElement* e, const char* attr, long long min,
                                             long long max) {
  const Attr a = get(s, e, attr);
  if (!a) return std::nullopt;
  const auto v = parse_integer(trim(a.value));
  const std::string where = describe(e) + " " + attr + "=\"" + a.value + "\"";
  if (!v) {
    error(s, e->GetLineNum(), where + ": not an integer");
    return std::nullopt;
  }
  if (*v < min || *v > max) {
    error(s, e->GetLineNum(),
          where + (max >= std::numeric_limits<int>::max()
                       ? ": must be >= " + std::to_string(min)
                       : ": out of range [" + std::to_string(min) + ", " + std::to_string(max) + "]"));
    return std::nullopt;
  }
  return v;
}

std::optional<bool> Parser::get_bool(const Scope& s, const XMLElement* e, const char* attr) {
  const Attr a = get(s, e, attr);
  if (!a) return std::nullopt;
  const auto v = parse_bool(a.value);
  if (!v) {
    error(s, e->GetLineNum(),
          describe(e) + " " + attr + "=\"" + a.value + "\": not a boolean (true, false, 1, 0, yes, no)");
  }
  return v;
}

bool Parser::enabled(const Scope& s, const XMLElement* e) {
  bool on = true;
  for (const char* attr : {"if", "unless"}) {
    const Attr a = get(s, e, attr);
    if (!a.present()) continue;
    if (!a) return false;
    const std::string v = trim(a.value);
    bool truth;
    if (v == "true" || v == "1") {
      truth = true;
    } else if (v == "false" || v == "0") {
      truth = false;
    } else {
      error(s, e->GetLineNum(),
            describe(e) + " " + attr + "=\"" + a.value + "\": not a condition (expected true, false, 1 or 0" +
                ", typically $(arg NAME))");
      return false;
    }
    if (truth == (std::string(attr) == "unless")) on = false;
  }
  return on;
}

void Parser::declare_args(Scope& s, const XMLElement* root, const std::map<std::string, GivenArg>& explicit_given,
                          const std::map<std::string, GivenArg>& forwarded, const Scope* includer,
                          const XMLElement* include) {
  std::map<std::string, GivenArg> given = forwarded;
  for (const auto& [k, v] : explicit_given) given[k] = v;
  std::map<std::string, int> declared_at;
  for (const XMLElement* a = root->FirstChildElement("arg"); a; a = a->NextSiblingElement("arg")) {
    check_attributes(s, a, {"name", "default", "doc"});
    check_no_text(s, a);
    // An arg's own name is never substituted: it is the identifier substitutions refer to.
    const char* name_raw = a->Attribute("name");
    if (!name_raw) {
      error(s, a->GetLineNum(), describe(a) + ": missing required attribute 'name'");
      continue;
    }
    const std::string name = name_raw;
    if (!is_identifier(name)) {
      error(s, a->GetLineNum(), describe(a) + ": bad arg name '" + name + "' (letters, digits, '_'; not starting with a digit)");
      continue;
    }
    if (const auto it = declared_at.find(name); it != declared_at.end()) {
      error(s, a->GetLineNum(),
            describe(a) + ": arg '" + name + "' declared twice (first at line " + std::to_string(it->second) + ")");
      continue;
    }
    declared_at[name] = a->GetLineNum();
    s.arg_names.push_back(name);
    if (auto it = undeclared_overrides_.find(name); it != undeclared_overrides_.end() && s.command_line_reachable &&
                                                    !explicit_given.count(name)) {
      it->second = true;
    }
    const bool listed = s.command_line_reachable && !explicit_given.count(name) &&
                        (!includer || !includer->args.count(name)) &&
                        std::none_of(result_.deployment.arg_specs.begin(), result_.deployment.arg_specs.end(),
                                     [&](const ArgSpec& spec) { return spec.name == name; });
    if (listed) {
      ArgSpec spec;
      spec.name = name;
      if (const char* d = a->Attribute("default")) spec.default_value = d;
      if (const char* doc = a->Attribute("doc")) spec.doc = doc;
      spec.location = location(s, a->GetLineNum());
      result_.deployment.arg_specs.push_back(std::move(spec));
    }
    // Filled in once the value is known (below), while `listed` still names this spec.
    ArgSpec* spec = listed ? &result_.deployment.arg_specs.back() : nullptr;
    if (const auto it = given.find(name); it != given.end()) {
      s.args[name] = it->second.value;
    } else if (a->Attribute("default")) {
      // Defaults may use args declared above them, $(env) and $(dirname).
      const Attr d = get(s, a, "default");
      if (d) {
        s.args[name] = d.value;
      } else {
        s.broken_args.insert(name);
      }
    } else {
      s.broken_args.insert(name);
      if (includer) {
        error(*includer, include->GetLineNum(),
              describe(include) + ": does not set arg '" + name + "', which " + s.file + ":" +
                  std::to_string(a->GetLineNum()) + " declares without default (add <arg name=\"" + name +
                  "\" value=\"...\"/>)");
      } else {
        error(s, a->GetLineNum(),
              describe(a) + ": has no default and was not given on the command line (add " + name + ":=VALUE)");
      }
    }
    if (spec && s.args.count(name)) spec->value = s.args[name];
  }
  for (const auto& [name, g] : given) {
    if (declared_at.count(name)) continue;
    if (!explicit_given.count(name) || !includer) {
      // Forwarded by pass_all_args (or an override for a file reached that way): not an
      // error here, handed on to this file's pass_all_args includes.
      s.passthrough[name] = g;
      if (!includer) undeclared_overrides_.emplace(name, false);
      continue;
    }
    const std::string hint =
        did_you_mean(name, s.arg_names) + (s.arg_names.empty() ? "; it declares no args" : "; declared: " + join(s.arg_names));
    if (includer) {
      error(*includer, g.line, "<arg name=\"" + name + "\"> of " + describe(include) + ": " + s.file +
                                   " declares no arg '" + name + "'" + hint);
    }
  }
}

void Parser::top_level_attributes(Scope& s, const XMLElement* root) {
  Deployment& d = result_.deployment;
  check_attributes(s, root,
                   {"name", "domain", "clock", "real_time_factor", "sim_step", "clock_mode", "clock_master", "qos_file",
                    "heartbeat_timeout"});
  if (const Attr a = get(s, root, "name", true)) {
    if (a.value.empty()) {
      error(s, root->GetLineNum(), describe(root) + ": name must not be empty");
    }
    d.name = a.value;
  }
  if (const auto v = get_integer(s, root, "domain", 0, 232)) d.domain = static_cast<int>(*v);
  if (const Attr a = get(s, root, "clock")) {
    if (a.value == "wall") {
      d.clock.kind = ClockKind::wall;
    } else if (a.value == "sim") {
      d.clock.kind = ClockKind::sim;
    } else {
      error(s, root->GetLineNum(), describe(root) + " clock=\"" + a.value + "\": expected 'wall' or 'sim'");
    }
  }
  // With clock="wall" the sim settings are validated but unused, so one file can switch
  // clocks through an arg (clock="$(arg clock)") without editing the other attributes.
  if (const auto v = get_real(s, root, "real_time_factor", 0.0, false)) d.clock.real_time_factor = *v;
  if (const auto v = get_real(s, root, "sim_step", 0.0, false)) d.clock.sim_step = *v;
  if (const Attr a = get(s, root, "clock_mode")) {
    if (a.value == "lockstep") d.clock.mode = ClockMode::lockstep;
    else if (a.value == "free") d.clock.mode = ClockMode::free;
    else if (a.value == "ticks") d.clock.mode = ClockMode::ticks;
    else error(s, root->GetLineNum(), describe(root) + " clock_mode=\"" + a.value + "\": expected 'lockstep', 'free' or 'ticks'");
  }
  const Attr master = get(s, root, "clock_master");
  if (master) {
    if (!is_resource_name(master.value)) {
      error(s, root->GetLineNum(), describe(root) + " clock_master=\"" + master.value + "\": not an instance name");
    } else {
      d.clock.master = resolve_name("", master.value);
      clock_master_ = std::make_pair(d.clock.master, root->GetLineNum());
    }
  } else if (!master.present() && d.clock.kind == ClockKind::sim) {
    error(s, root->GetLineNum(),
          describe(root) + ": clock=\"sim\" needs clock_master (the instance that publishes pliant/clock)");
  }
  if (const auto v = get_real(s, root, "heartbeat_timeout", 0.0, false)) d.heartbeat_timeout_s = *v;
  if (const Attr a = get(s, root, "qos_file")) {
    fs::path p(a.value);
    if (!a.value.empty() && p.is_relative()) p = fs::path(s.dir) / p;
    d.qos_file = a.value.empty() ? std::string() : p.lexically_normal().string();
  }
}

void Parser::children(Scope& s, const XMLElement* parent, const std::string& ns, bool is_root) {
  for (const XMLElement* e = parent->FirstChildElement(); e; e = e->NextSiblingElement()) {
    const std::string tag = e->Name();
    if (tag == "arg" && is_root) continue;  // handled by declare_args
    const bool conditional =
        tag == "component" || tag == "group" || tag == "include" || tag == "repeat" || tag == "container";
    if (conditional && !enabled(s, e)) continue;
    if (tag == "component") {
      component(s, e, ns);
    } else if (tag == "container") {
      container(s, e, ns);
    } else if (tag == "group") {
      group(s, e, ns);
    } else if (tag == "include") {
      include(s, e, ns);
    } else if (tag == "repeat") {
      repeat(s, e, ns);
    } else {
      std::vector<std::string> expected = {"component", "container", "group", "include", "repeat"};
      if (is_root) expected.push_back("arg");
      std::string msg = "unknown element <" + tag + "> in " + describe(parent) + did_you_mean(tag, expected) +
                        "; expected " + join(expected);
      if (tag == "arg") msg += " (<arg> is only allowed directly inside <deployment>)";
      error(s, e->GetLineNum(), msg);
    }
  }
  check_no_text(s, parent);
}

void Parser::group(Scope& s, const XMLElement* e, const std::string& ns) {
  check_attributes(s, e, {"ns", "if", "unless"});
  const Attr a = get(s, e, "ns", true);
  if (!a) return;
  if (!is_resource_name(a.value) || a.value[0] == '/') {
    error(s, e->GetLineNum(),
          describe(e) + " ns=\"" + a.value + "\": not a relative name (segments of letters, digits, '_', separated by '/')");
    // Members would get wrong names and every reference to them would fail again: skip them.
    return;
  }
  children(s, e, ns + a.value + "/", false);
}

void Parser::repeat(Scope& s, const XMLElement* e, const std::string& ns) {
  check_attributes(s, e, {"count", "index", "if", "unless"});
  bool ok = true;
  // Like an arg's name, the index's name is what substitutions refer to: never substituted.
  const char* index_raw = e->Attribute("index");
  if (!index_raw) {
    error(s, e->GetLineNum(), describe(e) + ": missing required attribute 'index' (the name $(index NAME) refers to)");
    ok = false;
  } else if (!is_identifier(index_raw)) {
    error(s, e->GetLineNum(),
          describe(e) + ": bad index name '" + index_raw + "' (letters, digits, '_'; not starting with a digit)");
    ok = false;
  } else if (const auto it = std::find_if(s.indices.begin(), s.indices.end(),
                                          [&](const RepeatIndex& r) { return r.name == index_raw; });
             it != s.indices.end()) {
    error(s, e->GetLineNum(),
          describe(e) + ": index '" + index_raw + "' is already the index of the enclosing <repeat> at line " +
              std::to_string(it->line) + "; give the inner repeat another index name");
    ok = false;
  }
  // The count is read outside the repeat's own iterations: $(index) of this repeat is not
  // defined in it, an enclosing one's is.
  std::optional<long long> count;
  if (const Attr a = get(s, e, "count", true)) {
    const std::string where = describe(e) + " count=\"" + a.value + "\"";
    const auto v = parse_integer(trim(a.value));
    if (!v) {
      error(s, e->GetLineNum(), where + ": not an integer (expected a count 0.." + std::to_string(kMaxRepeatCount) + ")");
    } else if (*v < 0 || *v > kMaxRepeatCount) {
      error(s, e->GetLineNum(),
            where + ": " + (*v < 0 ? "negative" : "too large") + "; a repeat count is 0.." +
                std::to_string(kMaxRepeatCount));
    } else {
      count = v;
    }
  }
  if (!ok || !count) {
    check_no_text(s, e);
    return;
  }
  if (*count == 0) {
    // Like a left-out element: nothing below is instantiated, nor parsed.
    check_no_text(s, e);
    return;
  }
  for (long long k = 0; k < *count; ++k) {
    if (result_.deployment.components.size() >= kMaxInstances) {
      if (!instance_cap_reported_) {
        instance_cap_reported_ = true;
        error(s, e->GetLineNum(),
              describe(e) + ": the deployment expands to more than " + std::to_string(kMaxInstances) +
                  " instances; expansion stopped here");
      }
      break;
    }
    s.indices.push_back({index_raw, k, e->GetLineNum()});
    children(s, e, ns, false);
    s.indices.pop_back();
  }
}

void Parser::include(Scope& s, const XMLElement* e, const std::string& ns) {
  check_attributes(s, e, {"file", "pass_all_args", "if", "unless"});
  bool pass_all = false;
  if (const Attr a = get(s, e, "pass_all_args"); a.present()) {
    const auto v = get_bool(s, e, "pass_all_args");
    if (!v) return;
    pass_all = *v;
  }
  std::map<std::string, GivenArg> given;
  bool args_ok = true;
  for (const XMLElement* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) {
    if (std::string(c->Name()) != "arg") {
      error(s, c->GetLineNum(),
            "unknown element <" + std::string(c->Name()) + "> in " + describe(e) + "; expected arg");
      continue;
    }
    check_attributes(s, c, {"name", "value"});
    check_no_text(s, c);
    const char* name = c->Attribute("name");
    if (!name) {
      error(s, c->GetLineNum(), describe(c) + ": missing required attribute 'name'");
      continue;
    }
    if (given.count(name)) {
      error(s, c->GetLineNum(), describe(c) + ": arg '" + name + "' set twice in " + describe(e));
      continue;
    }
    const Attr v = get(s, c, "value", true);
    if (!v) {
      args_ok = false;
      continue;
    }
    given[name] = {v.value, c->GetLineNum()};
  }
  check_no_text(s, e);
  const Attr file = get(s, e, "file", true);
  if (!file) return;
  // An include whose args could not be computed would only report "arg not set" again.
  if (!args_ok) return;

  fs::path path(file.value);
  if (path.is_relative()) path = fs::path(s.dir) / path;
  path = path.lexically_normal();
  std::error_code ec;
  const fs::path canonical = fs::weakly_canonical(path, ec);
  const std::string key = ec ? path.string() : canonical.string();
  if (std::find(s.file_stack.begin(), s.file_stack.end(), key) != s.file_stack.end()) {
    std::vector<std::string> chain;
    for (const auto& f : s.file_stack) chain.push_back(display_path(f));
    chain.push_back(display_path(key));
    error(s, e->GetLineNum(), describe(e) + ": include cycle: " + join(chain, " -> "));
    return;
  }

  Scope inner;
  inner.file = display_path(path);
  inner.dir = path.parent_path().string();
  inner.included_from.push_back({s.file, e->GetLineNum()});
  inner.included_from.insert(inner.included_from.end(), s.included_from.begin(), s.included_from.end());
  inner.file_stack = s.file_stack;
  inner.file_stack.push_back(key);
  inner.outer_indices = s.all_indices();
  inner.command_line_reachable = pass_all && s.command_line_reachable;
  // pass_all_args: every arg of the includer (declared, and handed to it undeclared), with
  // this include's own <arg> children taking precedence.
  std::map<std::string, GivenArg> forwarded;
  if (pass_all) {
    for (const auto& [k, g] : s.passthrough) forwarded[k] = {g.value, e->GetLineNum()};
    for (const auto& [k, v] : s.args) forwarded[k] = {v, e->GetLineNum()};
  }

  tinyxml2::XMLDocument doc;
  if (!load(inner, path, doc, &s, e)) return;
  const XMLElement* root = doc.RootElement();
  if (!root || std::string(root->Name()) != "deployment") {
    error(inner, root ? root->GetLineNum() : 0,
          "root element must be <deployment>, not <" + std::string(root ? root->Name() : "") + ">");
    return;
  }
  // Domain, clock and QoS belong to the whole run; letting an included file change them would
  // make the result depend on include order.
  for (const tinyxml2::XMLAttribute* a = root->FirstAttribute(); a; a = a->Next()) {
    const std::string n = a->Name();
    if (n == "name" || is_schema_attribute(n)) continue;
    const bool top_only = n == "domain" || n == "clock" || n == "real_time_factor" || n == "sim_step" ||
                          n == "clock_mode" || n == "clock_master" || n == "qos_file";
    error(inner, root->GetLineNum(),
          describe(root) + ": " +
              (top_only ? "attribute '" + n + "' is only allowed in the top-level deployment file"
                        : "unknown attribute '" + n + "'" + did_you_mean(n, {"name"}) + "; allowed: name"));
  }
  get(inner, root, "name", true);
  declare_args(inner, root, given, forwarded, &s, e);
  children(inner, root, ns, true);
}

void Parser::component(Scope& s, const XMLElement* e, const std::string& ns) {
  check_attributes(s, e,
                   {"name", "type", "host", "after", "respawn", "respawn_delay", "respawn_max_delay", "max_retries",
                    "heartbeat_timeout", "scheduling", "process", "if", "unless"});
  ComponentSpec c;
  c.ns = ns;
  c.location = location(s, e->GetLineNum());
  c.repeat = s.all_indices();
  bool identified = true;

  if (const Attr a = get(s, e, "name", true)) {
    if (!is_identifier(a.value)) {
      error(s, e->GetLineNum(),
            describe(e) + " name=\"" + a.value +
                "\": not an instance name (letters, digits, '_'; use <group ns> for prefixes)");
      identified = false;
    }
    c.name = ns + a.value;
  } else {
    identified = false;
  }
  if (const Attr a = get(s, e, "type", true)) {
    if (!is_identifier(a.value)) {
      error(s, e->GetLineNum(), describe(e) + " type=\"" + a.value + "\": not a component type (an executable name)");
      identified = false;
    }
    c.type = a.value;
  } else {
    identified = false;
  }
  if (const auto host = host_attribute(s, e)) c.host = *host;
  // The process it runs in: the enclosing <container>, or process="name" (resolved like after).
  std::pair<std::string, int> process_written{"", 0};
  if (const Attr a = get(s, e, "process")) {
    if (!is_resource_name(a.value)) {
      error(s, e->GetLineNum(), describe(e) + " process=\"" + a.value + "\": not a container name");
    } else {
      const std::string resolved = resolve_name(ns, a.value);
      if (current_container_ && current_container_->first != resolved) {
        error(s, e->GetLineNum(),
              describe(e) + " process=\"" + a.value + "\": it is written inside <container name=\"" +
                  current_container_->first + "\"> (line " + std::to_string(current_container_->second) +
                  "); a component runs in one container");
      } else {
        c.container = resolved;
        process_written = {a.value, e->GetLineNum()};
      }
    }
  }
  if (current_container_ && c.container.empty()) c.container = current_container_->first;
  if (!c.container.empty()) {
    for (const char* attr : {"respawn", "respawn_delay", "respawn_max_delay", "max_retries", "scheduling"}) {
      if (!e->Attribute(attr)) continue;
      error(s, e->GetLineNum(),
            describe(e) + " " + attr + "=\"" + e->Attribute(attr) + "\": the component runs in container '" +
                c.container + "', whose process is shared" +
                (std::string(attr) == "scheduling" ? std::string(": scheduling is not supported in a container")
                                                   : std::string(": the respawn policy is the container's; set it on "
                                                                 "the <container>")));
    }
  }
  std::vector<std::string> after_written;
  if (const Attr a = get(s, e, "after")) {
    for (const auto& ref : split_any(a.value, " \t\r\n")) {
      if (!is_resource_name(ref)) {
        error(s, e->GetLineNum(), describe(e) + " after=\"" + a.value + "\": '" + ref + "' is not an instance name");
        continue;
      }
      const std::string resolved = resolve_name(ns, ref);
      if (std::find(c.after.begin(), c.after.end(), resolved) != c.after.end()) continue;
      c.after.push_back(resolved);
      after_written.push_back(ref);
    }
  }
  respawn_attributes(s, e, c.respawn);
  if (const auto v = get_real(s, e, "heartbeat_timeout", 0.0, false))
    c.heartbeat_timeout_s = *v;
  else
    c.heartbeat_timeout_s = result_.deployment.heartbeat_timeout_s;
  if (const Attr a = get(s, e, "scheduling")) {
    std::string why;
    if (const auto policy = SchedulingPolicy::parse(trim(a.value), &why))
      c.scheduling = *policy;
    else
      error(s, e->GetLineNum(), describe(e) + " scheduling=\"" + a.value + "\": " + why);
  }

  auto duplicate = [&](const char* what, const std::string& name, int first_line, const XMLElement* child) {
    error(s, child->GetLineNum(),
          describe(child) + ": " + what + " '" + name + "' given twice in " + describe(e) + " (first at line " +
              std::to_string(first_line) + ")");
  };
  auto name_of = [&](const XMLElement* child) -> std::optional<std::string> {
    const Attr n = get(s, child, "name", true);
    if (!n) return std::nullopt;
    if (n.value.empty() || n.value.find_first_of(" \t\r\n") != std::string::npos) {
      error(s, child->GetLineNum(), describe(child) + " name=\"" + n.value + "\": not a name");
      return std::nullopt;
    }
    return n.value;
  };
  for (const XMLElement* child = e->FirstChildElement(); child; child = child->NextSiblingElement()) {
    const std::string tag = child->Name();
    check_no_text(s, child);
    if (tag == "param") {
      check_attributes(s, child, {"name", "value", "if", "unless"});
      if (!enabled(s, child)) continue;
      const auto name = name_of(child);
      const Attr value = get(s, child, "value", true);
      if (!name || !value) continue;
      if (const Param* p = c.find_param(*name)) {
        duplicate("param", *name, p->location.line, child);
        continue;
      }
      c.params.push_back({*name, value.value, location(s, child->GetLineNum())});
    } else if (tag == "port") {
      check_attributes(s, child, {"name", "topic", "qos", "external"});
      const auto name = name_of(child);
      PortMapping m;
      bool ok = name.has_value();
      if (const Attr t = get(s, child, "topic")) {
        // An empty topic means "the port's default", which lets a file pass topics through args.
        if (!t.value.empty() && !is_resource_name(t.value)) {
          error(s, child->GetLineNum(),
                describe(child) + " topic=\"" + t.value +
                    "\": not a topic name (segments of letters, digits, '_', separated by '/')");
          ok = false;
        } else if (!t.value.empty()) {
          m.topic = resolve_name(ns, t.value);
        }
      } else if (t.state == Attr::failed) {
        ok = false;
      }
      if (const Attr q = get(s, child, "qos")) {
        if (q.value.find_first_of(" \t\r\n") != std::string::npos) {
          error(s, child->GetLineNum(), describe(child) + " qos=\"" + q.value + "\": not a profile name");
          ok = false;
        }
        m.qos = q.value;
      }
      if (const auto x = get_bool(s, child, "external")) m.external = *x;
      if (!ok) continue;
      if (const PortMapping* p = c.find_port(*name)) {
        duplicate("port", *name, p->location.line, child);
        continue;
      }
      m.name = *name;
      m.location = location(s, child->GetLineNum());
      c.ports.push_back(std::move(m));
    } else if (tag == "env") {
      check_attributes(s, child, {"name", "value"});
      const auto name = name_of(child);
      const Attr value = get(s, child, "value", true);
      if (!name || !value) continue;
      if (!is_identifier(*name)) {
        error(s, child->GetLineNum(), describe(child) + ": '" + *name + "' is not an environment variable name");
        continue;
      }
      const auto it = std::find_if(c.env.begin(), c.env.end(), [&](const EnvVar& v) { return v.name == *name; });
      if (it != c.env.end()) {
        duplicate("env", *name, it->location.line, child);
        continue;
      }
      c.env.push_back({*name, value.value, location(s, child->GetLineNum())});
    } else {
      const std::vector<std::string> expected = {"param", "port", "env"};
      error(s, child->GetLineNum(),
            "unknown element <" + tag + "> in " + describe(e) + did_you_mean(tag, expected) + "; expected " +
                join(expected));
    }
  }

  check_no_text(s, e);

  if (!identified) return;
  if (const auto it = instances_.find(c.name); it != instances_.end()) {
    std::string msg = describe(e) + ": duplicate instance name '" + c.name + "' (first defined at " + it->second.str();
    const ComponentSpec* first = result_.deployment.find_component(c.name);
    if (first && !first->repeat.empty()) msg += ", repeat iteration " + repeat_text(first->repeat);
    msg += ")";
    const std::string written = e->Attribute("name");
    if (!s.indices.empty() && written.find("$(index") == std::string::npos) {
      msg += "; inside a <repeat> an instance needs the index in its name or in an enclosing group's ns, e.g. name=\"" +
             written + "_$(index " + s.indices.back().name + ")\"";
    } else if (!s.outer_indices.empty()) {
      msg += "; this file is included inside a <repeat>: pass the index to it as an arg and use it in the name";
    }
    error(s, e->GetLineNum(), msg);
    return;
  }
  instances_[c.name] = c.location;
  after_written_.push_back(std::move(after_written));
  process_written_.push_back(process_written);
  result_.deployment.components.push_back(std::move(c));
}

std::optional<std::string> Parser::host_attribute(const Scope& s, const XMLElement* e) {
  const Attr a = get(s, e, "host");
  if (!a) return std::nullopt;
  const bool ok = std::all_of(a.value.begin(), a.value.end(), [](char ch) {
    return std::isalnum(static_cast<unsigned char>(ch)) || ch == '.' || ch == '-' || ch == '_';
  });
  if (!ok) {
    error(s, e->GetLineNum(), describe(e) + " host=\"" + a.value + "\": not a host name");
    return std::nullopt;
  }
  return a.value == "localhost" ? std::string() : a.value;
}

void Parser::respawn_attributes(const Scope& s, const XMLElement* e, RespawnPolicy& policy) {
  if (const auto v = get_bool(s, e, "respawn")) policy.enabled = *v;
  const auto delay = get_real(s, e, "respawn_delay", 0.0, true);
  if (delay) policy.delay_s = *delay;
  if (const auto v = get_real(s, e, "respawn_max_delay", 0.0, true)) {
    if (*v < policy.delay_s) {
      error(s, e->GetLineNum(),
            describe(e) + " respawn_max_delay=\"" + e->Attribute("respawn_max_delay") +
                "\": must be >= respawn_delay (" + real_text(policy.delay_s) + " s)");
    }
    policy.max_delay_s = *v;
  } else {
    policy.max_delay_s = std::max(policy.max_delay_s, policy.delay_s);
  }
  if (const Attr a = get(s, e, "max_retries"); a && trim(a.value) == "unlimited") {
    policy.max_retries = RespawnPolicy::kUnlimited;
  } else if (const auto v = get_integer(s, e, "max_retries", 0, std::numeric_limits<int>::max())) {
    policy.max_retries = static_cast<int>(*v);
  }
  // A process that cannot start would be restarted in a tight loop for ever.
  if (policy.enabled && policy.unlimited() && policy.delay_s == 0) {
    error(s, e->GetLineNum(),
          describe(e) + ": respawn_delay=\"0\" with max_retries=\"unlimited\" restarts a failing " + e->Name() +
              " in a tight loop for ever; give a respawn_delay > 0 or a finite max_retries");
  }
}

void Parser::container(Scope& s, const XMLElement* e, const std::string& ns) {
  check_attributes(s, e,
                   {"name", "host", "respawn", "respawn_delay", "respawn_max_delay", "max_retries", "if", "unless"});
  if (current_container_) {
    error(s, e->GetLineNum(),
          describe(e) + ": inside <container name=\"" + current_container_->first + "\"> (line " +
              std::to_string(current_container_->second) + "); containers do not nest");
    return;
  }
  ContainerSpec c;
  c.location = location(s, e->GetLineNum());
  c.repeat = s.all_indices();
  const Attr a = get(s, e, "name", true);
  if (!a) return;
  if (!is_identifier(a.value)) {
    error(s, e->GetLineNum(),
          describe(e) + " name=\"" + a.value + "\": not a container name (letters, digits, '_')");
    return;
  }
  c.name = ns + a.value;
  if (const ContainerSpec* first = result_.deployment.find_container(c.name)) {
    std::string msg = describe(e) + ": duplicate container name '" + c.name + "' (first defined at " +
                      first->location.str() + ")";
    if (!s.indices.empty() && std::string(e->Attribute("name")).find("$(index") == std::string::npos) {
      msg += "; inside a <repeat> a container needs the index in its name, e.g. name=\"" +
             std::string(e->Attribute("name")) + "_$(index " + s.indices.back().name + ")\"";
    }
    error(s, e->GetLineNum(), msg);
    return;
  }
  if (instances_.count(c.name)) {
    error(s, e->GetLineNum(),
          describe(e) + ": '" + c.name + "' is already an instance name (at " + instances_.at(c.name).str() +
              "); a container needs a name of its own");
    return;
  }
  if (const auto host = host_attribute(s, e)) c.host = *host;
  respawn_attributes(s, e, c.respawn);
  result_.deployment.containers.push_back(c);
  current_container_ = std::make_pair(c.name, e->GetLineNum());
  children(s, e, ns, false);
  current_container_.reset();
}

void Parser::resolve_containers() {
  auto& d = result_.deployment;
  std::vector<std::string> names;
  for (const auto& c : d.containers) names.push_back(c.name);
  for (size_t i = 0; i < d.components.size(); ++i) {
    auto& c = d.components[i];
    if (c.container.empty()) continue;
    auto it = std::find_if(d.containers.begin(), d.containers.end(),
                           [&](const ContainerSpec& k) { return k.name == c.container; });
    if (it == d.containers.end()) {
      const auto& [written, line] = process_written_[i];
      SourceLocation loc = c.location;
      if (line > 0) loc.line = line;
      result_.errors.push_back({loc, "<component name=\"" + c.name + "\"> process=\"" + written +
                                         "\": unknown container '" + c.container + "'" +
                                         did_you_mean(c.container, names) +
                                         (names.empty() ? "; the deployment declares no <container>" : "")});
      c.container.clear();
      continue;
    }
    if (c.host.empty()) {
      c.host = it->host;
    } else if (c.host != it->host) {
      result_.errors.push_back(
          {c.location, "<component name=\"" + c.name + "\"> host=\"" + c.host + "\": it runs in container '" +
                           it->name + "' (" + it->location.str() + "), whose host is " +
                           (it->host.empty() ? std::string("the launching host") : "'" + it->host + "'") +
                           "; a container's components run on its host"});
    }
    it->members.push_back(c.name);
  }
  for (const auto& k : d.containers) {
    if (!k.members.empty()) {
      // One process, one environment: members may not set one variable to different values.
      std::map<std::string, std::pair<std::string, const ComponentSpec*>> env;
      for (const auto& m : k.members) {
        const ComponentSpec* c = d.find_component(m);
        for (const auto& v : c->env) {
          auto [pos, fresh] = env.emplace(v.name, std::make_pair(v.value, c));
          if (fresh || pos->second.first == v.value) continue;
          result_.errors.push_back({v.location, "<env name=\"" + v.name + "\"> of " + c->name + ": '" + v.value +
                                                    "', but " + pos->second.second->name + " in the same container '" +
                                                    k.name + "' sets '" + pos->second.first +
                                                    "'; the components of a container share one environment"});
        }
      }
      continue;
    }
    result_.errors.push_back({k.location, "<container name=\"" + k.name +
                                              "\">: no components (write them inside it, or give them process=\"" +
                                              k.name + "\")"});
  }
}

// A container starts once the `after` gates of its members that lead out of it are open (its
// members wait for each other inside it). An `after` chain that leaves a container and comes
// back into it would hold the container forever: refuse it with the chain.
void Parser::check_container_start_order() {
  const auto& d = result_.deployment;
  if (d.containers.empty()) return;
  std::map<std::string, size_t> index;
  for (size_t i = 0; i < d.components.size(); ++i) index[d.components[i].name] = i;
  auto process_of = [&](size_t i) {
    return d.components[i].container.empty() ? "component " + d.components[i].name : d.components[i].container;
  };
  // Edges between processes, each labelled by the member and the dependency that make it.
  struct Edge {
    std::string to;
    size_t member, dependency;
  };
  std::map<std::string, std::vector<Edge>> edges;
  for (size_t i = 0; i < d.components.size(); ++i) {
    for (const auto& a : d.components[i].after) {
      const auto it = index.find(a);
      if (it == index.end()) continue;
      if (process_of(i) != process_of(it->second)) edges[process_of(i)].push_back({process_of(it->second), i, it->second});
    }
  }
  for (const auto& k : d.containers) {
    // Breadth-first from the container; the first edge back into it closes the shortest cycle.
    std::map<std::string, std::pair<std::string, const Edge*>> came_from;  // process -> (previous, edge)
    std::vector<std::string> queue{k.name};
    const Edge* closing = nullptr;
    std::string closing_from;
    for (size_t q = 0; q < queue.size() && !closing; ++q) {
      const auto out = edges.find(queue[q]);
      if (out == edges.end()) continue;
      for (const auto& e : out->second) {
        if (e.to == k.name) {
          closing = &e;
          closing_from = queue[q];
          break;
        }
        if (came_from.count(e.to)) continue;
        came_from[e.to] = {queue[q], &e};
        queue.push_back(e.to);
      }
    }
    if (!closing) continue;
    std::vector<const Edge*> chain{closing};
    for (std::string p = closing_from; p != k.name; p = came_from.at(p).first) chain.push_back(came_from.at(p).second);
    std::reverse(chain.begin(), chain.end());
    std::vector<std::string> steps;
    for (const Edge* e : chain) {
      auto where = [&](size_t i) {
        return d.components[i].container.empty() ? d.components[i].name
                                                 : d.components[i].name + " (in " + d.components[i].container + ")";
      };
      steps.push_back(where(e->member) + " after " + where(e->dependency));
    }
    result_.errors.push_back({k.location, "<container name=\"" + k.name +
                                              "\">: cannot start: its start waits for itself: " + join(steps, ", ") +
                                              " (move these components into the container or out of it)"});
  }
}

void Parser::resolve_references() {
  auto& comps = result_.deployment.components;
  std::vector<std::string> names;
  for (const auto& c : comps) names.push_back(c.name);

  std::map<std::string, size_t> index;
  for (size_t i = 0; i < comps.size(); ++i) index[comps[i].name] = i;

  for (size_t i = 0; i < comps.size(); ++i) {
    auto& c = comps[i];
    std::vector<std::string> known;
    for (size_t k = 0; k < c.after.size(); ++k) {
      if (index.count(c.after[k])) {
        known.push_back(c.after[k]);
        continue;
      }
      const std::string& written = after_written_[i][k];
      std::string msg = "<component name=\"" + c.name + "\"> after: unknown instance '" + c.after[k] + "'";
      if (written != c.after[k]) msg += " (written '" + written + "' in group '" + c.ns + "')";
      msg += did_you_mean(c.after[k], names);
      if (written[0] != '/' && !c.ns.empty() && index.count(written)) {
        msg += "; to refer to the top-level '" + written + "' write '/" + written + "'";
      }
      result_.errors.push_back({c.location, msg});
    }
    // Unknown names are reported once; keeping them would only make the launcher wait forever.
    c.after = std::move(known);
  }

  // Cycles: depth-first search, reporting each back edge with the path that closes it.
  enum Color { white, grey, black };
  std::vector<Color> color(comps.size(), white);
  std::vector<size_t> path;
  std::function<void(size_t)> visit = [&](size_t i) {
    color[i] = grey;
    path.push_back(i);
    for (const auto& dep : comps[i].after) {
      const size_t j = index.at(dep);
      if (color[j] == grey) {
        std::vector<std::string> cycle;
        auto from = std::find(path.begin(), path.end(), j);
        for (auto it = from; it != path.end(); ++it) cycle.push_back(comps[*it].name);
        cycle.push_back(comps[j].name);
        result_.errors.push_back({comps[i].location, "<component name=\"" + comps[i].name +
                                                         "\"> after: start-order cycle " + join(cycle, " -> ")});
      } else if (color[j] == white) {
        visit(j);
      }
    }
    path.pop_back();
    color[i] = black;
  };
  for (size_t i = 0; i < comps.size(); ++i)
    if (color[i] == white) visit(i);

  if (clock_master_ && !index.count(clock_master_->first)) {
    SourceLocation loc = result_.deployment.location;
    loc.line = clock_master_->second;
    result_.errors.push_back({loc, "<deployment> clock_master=\"" + clock_master_->first + "\": unknown instance" +
                                       did_you_mean(clock_master_->first, names)});
  }
}

ParseResult Parser::run(const std::string& path, const std::map<std::string, std::string>& overrides) {
  Scope s;
  s.file = path;
  s.dir = absolute_dir_of(path);
  s.command_line_reachable = true;
  std::error_code ec;
  const fs::path canonical = fs::weakly_canonical(fs::path(path), ec);
  s.file_stack.push_back(ec ? path : canonical.string());
  result_.deployment.source_file = path;
  result_.deployment.location = location(s, 0);

  tinyxml2::XMLDocument doc;
  if (!load(s, path, doc, nullptr, nullptr)) return std::move(result_);
  const XMLElement* root = doc.RootElement();
  if (!root || std::string(root->Name()) != "deployment") {
    error(s, root ? root->GetLineNum() : 0,
          "root element must be <deployment>, not <" + std::string(root ? root->Name() : "") + ">");
    return std::move(result_);
  }
  result_.deployment.location.line = root->GetLineNum();
  std::map<std::string, GivenArg> given;
  for (const auto& [k, v] : overrides) given[k] = {v, 0};
  declare_args(s, root, given, {}, nullptr, nullptr);
  result_.deployment.args = s.args;
  top_level_attributes(s, root);
  children(s, root, "", true);
  resolve_references();
  resolve_containers();
  check_container_start_order();
  // Overrides the top level does not declare are fine when a file it includes with
  // pass_all_args="true" declares them; the others are typos.
  std::vector<std::string> settable;
  for (const auto& spec : result_.deployment.arg_specs) settable.push_back(spec.name);
  for (const auto& [name, used] : undeclared_overrides_) {
    if (used) continue;
    const std::string hint =
        did_you_mean(name, settable) + (settable.empty() ? "; it declares no args" : "; declared: " + join(settable));
    error(s, root->GetLineNum(),
          "arg " + name + ":=" + overrides.at(name) + " given on the command line is not declared by " + describe(root) +
              hint);
  }
  return std::move(result_);
}

}  // namespace

ParseResult load_deployment(const std::string& path, const std::map<std::string, std::string>& args) {
  return Parser().run(path, args);
}

}  // namespace pliant::deployment
