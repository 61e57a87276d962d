#include "tools/pliant/topic/options.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>

#include <fmt/format.h>

namespace pliant::topic {

ParsedArgs ParsedArgs::parse(const std::vector<std::string>& args, const std::vector<OptionSpec>& spec) {
  ParsedArgs out;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& arg = args[i];
    if (arg.size() < 2 || arg[0] != '-' || arg == "--") {
      if (arg == "--") {
        out.positionals_.insert(out.positionals_.end(), args.begin() + static_cast<long>(i) + 1, args.end());
        break;
      }
      out.positionals_.push_back(arg);
      continue;
    }
    std::string name = arg;
    std::optional<std::string> inline_value;
    if (const auto eq = arg.find('='); eq != std::string::npos) {
      name = arg.substr(0, eq);
      inline_value = arg.substr(eq + 1);
    }
    const OptionSpec* match = nullptr;
    for (const auto& s : spec) {
      if (s.name == name) match = &s;
    }
    if (!match) throw UsageError(fmt::format("unknown option '{}'", name));
    if (out.values_.count(name)) throw UsageError(fmt::format("option '{}' given twice", name));
    if (match->takes_value) {
      if (inline_value) {
        out.values_[name] = *inline_value;
      } else {
        if (i + 1 >= args.size()) throw UsageError(fmt::format("option '{}' needs a value", name));
        out.values_[name] = args[++i];
      }
    } else {
      if (inline_value) throw UsageError(fmt::format("option '{}' takes no value", name));
      out.values_[name] = "";
    }
  }
  return out;
}

std::optional<std::string> ParsedArgs::get(const std::string& name) const {
  auto it = values_.find(name);
  if (it == values_.end()) return std::nullopt;
  return it->second;
}

long long parse_int(const std::string& text, const std::string& what, long long min, long long max) {
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(text.c_str(), &end, 10);
  if (text.empty() || end != text.c_str() + text.size() || errno == ERANGE) {
    throw UsageError(fmt::format("{}: '{}' is not a whole number", what, text));
  }
  if (v < min || v > max) throw UsageError(fmt::format("{}: {} is outside {}..{}", what, v, min, max));
  return v;
}

long long ParsedArgs::get_int(const std::string& name, long long fallback, long long min, long long max) const {
  auto v = get(name);
  return v ? parse_int(*v, name, min, max) : fallback;
}

double ParsedArgs::get_double(const std::string& name, double fallback, double min, double max) const {
  auto v = get(name);
  if (!v) return fallback;
  errno = 0;
  char* end = nullptr;
  const double d = std::strtod(v->c_str(), &end);
  if (v->empty() || end != v->c_str() + v->size() || errno == ERANGE || !std::isfinite(d)) {
    throw UsageError(fmt::format("{}: '{}' is not a number", name, *v));
  }
  if (d < min || d > max) throw UsageError(fmt::format("{}: {} is outside {}..{}", name, d, min, max));
  return d;
}

std::vector<OptionSpec> common_option_specs() { return {{"--domain", true}, {"--wait", true}, {"--qos-file", true}}; }

CommonOptions common_options(const ParsedArgs& args) {
  CommonOptions o;
  if (auto d = args.get("--domain")) {
    o.domain = static_cast<int>(parse_int(*d, "--domain", 0, 232));
  } else if (const char* env = std::getenv("PLIANT_DOMAIN"); env && *env) {
    o.domain = static_cast<int>(parse_int(env, "$PLIANT_DOMAIN", 0, 232));
  }
  o.wait_s = args.get_double("--wait", o.wait_s, 0.0, 3600.0);
  if (auto f = args.get("--qos-file")) o.qos_file = *f;
  return o;
}

}  // namespace pliant::topic
