#include "pliant/runtime/parameters.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <cerrno>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <sstream>

#include "pliant/runtime/errors.hpp"

namespace pliant::runtime {

const char* to_string(ParameterType type) {
  switch (type) {
    case ParameterType::kBool: return "bool";
    case ParameterType::kInteger: return "integer";
    case ParameterType::kReal: return "real";
    case ParameterType::kString: return "string";
    case ParameterType::kPath: return "path";
    case ParameterType::kRealVector: return "real_vector";
  }
  return "?";
}

std::optional<ParameterType> parameter_type_from_string(const std::string& text) {
  for (auto t : {ParameterType::kBool, ParameterType::kInteger, ParameterType::kReal, ParameterType::kString,
                 ParameterType::kPath, ParameterType::kRealVector}) {
    if (text == to_string(t)) return t;
  }
  return std::nullopt;
}

namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

// strtod/strtoll honour the C locale only; deployments are always written with '.' decimals.
std::optional<double> parse_real(const std::string& text) {
  const std::string t = trim(text);
  if (t.empty()) return std::nullopt;
  std::istringstream in(t);
  in.imbue(std::locale::classic());
  double v = 0;
  in >> v;
  if (in.fail() || !in.eof()) {
    // istringstream rejects "inf"/"nan"; accept them explicitly so range checks can name them.
    if (t == "inf" || t == "+inf") return INFINITY;
    if (t == "-inf") return -INFINITY;
    if (t == "nan") return NAN;
    return std::nullopt;
  }
  return v;
}

std::optional<std::int64_t> parse_integer(const std::string& text) {
  const std::string t = trim(text);
  if (t.empty()) return std::nullopt;
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(t.c_str(), &end, 10);
  if (errno != 0 || end != t.c_str() + t.size()) return std::nullopt;
  return static_cast<std::int64_t>(v);
}

std::string interval_text(const ParameterSpec& s) {
  return fmt::format("[{}, {}]", s.min ? fmt::format("{}", *s.min) : "-inf", s.max ? fmt::format("{}", *s.max) : "inf");
}

bool in_range(const ParameterSpec& s, double v) {
  if (std::isnan(v)) return false;
  if (s.min && v < *s.min) return false;
  if (s.max && v > *s.max) return false;
  return true;
}

}  // namespace

std::string format_value(const ParameterValue& value) {
  return std::visit(
      [](const auto& v) -> std::string {
        using V = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<V, bool>) return v ? "true" : "false";
        else if constexpr (std::is_same_v<V, std::string>) return v;
        else if constexpr (std::is_same_v<V, std::vector<double>>) return fmt::format("{}", fmt::join(v, " "));
        else return fmt::format("{}", v);
      },
      value);
}

std::optional<ParameterValue> ParameterSpec::parse(const std::string& text, std::string* error) const {
  auto fail = [&](const std::string& why) -> std::optional<ParameterValue> {
    if (error) *error = fmt::format("parameter '{}' = '{}': {}", name, text, why);
    return std::nullopt;
  };
  ParameterValue value;
  switch (type) {
    case ParameterType::kBool: {
      const std::string t = trim(text);
      if (t == "true" || t == "1" || t == "yes" || t == "on") value = true;
      else if (t == "false" || t == "0" || t == "no" || t == "off") value = false;
      else return fail("not a bool (true/false)");
      break;
    }
    case ParameterType::kInteger: {
      auto v = parse_integer(text);
      if (!v) return fail("not an integer");
      value = *v;
      break;
    }
    case ParameterType::kReal: {
      auto v = parse_real(text);
      if (!v) return fail("not a real number");
      value = *v;
      break;
    }
    case ParameterType::kString:
    case ParameterType::kPath: value = text; break;
    case ParameterType::kRealVector: {
      std::string t = text;
      for (char& c : t) if (c == ',' || c == ';') c = ' ';
      std::istringstream in(t);
      std::vector<double> v;
      std::string word;
      while (in >> word) {
        auto x = parse_real(word);
        if (!x) return fail(fmt::format("element '{}' is not a real number", word));
        v.push_back(*x);
      }
      value = std::move(v);
      break;
    }
  }
  if (!validate(value, error)) return std::nullopt;
  return value;
}

bool ParameterSpec::validate(const ParameterValue& value, std::string* error) const {
  auto fail = [&](const std::string& why) {
    if (error) *error = fmt::format("parameter '{}' = '{}': {}", name, format_value(value), why);
    return false;
  };
  switch (type) {
    case ParameterType::kBool:
      if (!std::holds_alternative<bool>(value)) return fail("expected a bool");
      return true;
    case ParameterType::kInteger: {
      if (!std::holds_alternative<std::int64_t>(value)) return fail("expected an integer");
      if (!in_range(*this, static_cast<double>(std::get<std::int64_t>(value))))
        return fail(fmt::format("outside the range {}", interval_text(*this)));
      return true;
    }
    case ParameterType::kReal: {
      if (!std::holds_alternative<double>(value)) return fail("expected a real number");
      const double v = std::get<double>(value);
      if (!std::isfinite(v)) return fail("not a finite number");
      if (!in_range(*this, v)) return fail(fmt::format("outside the range {}", interval_text(*this)));
      return true;
    }
    case ParameterType::kString: {
      if (!std::holds_alternative<std::string>(value)) return fail("expected a string");
      const auto& s = std::get<std::string>(value);
      if (!choices.empty() && std::find(choices.begin(), choices.end(), s) == choices.end())
        return fail(fmt::format("not one of {}", fmt::join(choices, ", ")));
      return true;
    }
    case ParameterType::kPath: {
      if (!std::holds_alternative<std::string>(value)) return fail("expected a path");
      const auto& s = std::get<std::string>(value);
      if (must_exist && !std::filesystem::exists(s)) return fail("no such file or directory");
      return true;
    }
    case ParameterType::kRealVector: {
      if (!std::holds_alternative<std::vector<double>>(value)) return fail("expected a real vector");
      const auto& v = std::get<std::vector<double>>(value);
      if (size != 0 && v.size() != size) return fail(fmt::format("expected {} numbers, got {}", size, v.size()));
      for (std::size_t i = 0; i < v.size(); ++i) {
        if (!std::isfinite(v[i])) return fail(fmt::format("element {} is not finite", i));
        if (!in_range(*this, v[i])) return fail(fmt::format("element {} outside the range {}", i, interval_text(*this)));
      }
      return true;
    }
  }
  return fail("unknown type");
}

std::string ParameterSpec::range_text() const {
  if (!choices.empty()) return fmt::format("one of: {}", fmt::join(choices, ", "));
  if (min || max) return interval_text(*this);
  return {};
}

nlohmann::json ParameterSpec::to_json() const {
  nlohmann::json j;
  j["name"] = name;
  j["type"] = to_string(type);
  std::visit([&](const auto& v) { j["default"] = v; }, default_value);
  if (min) j["min"] = *min;
  if (max) j["max"] = *max;
  if (!choices.empty()) j["choices"] = choices;
  if (type == ParameterType::kRealVector) j["size"] = size;
  if (type == ParameterType::kPath) j["must_exist"] = must_exist;
  if (!unit.empty()) j["unit"] = unit;
  j["description"] = description;
  j["dynamic"] = dynamic;
  return j;
}

ParameterSpec ParameterSpec::from_json(const nlohmann::json& j) {
  try {
    ParameterSpec s;
    s.name = j.at("name").get<std::string>();
    auto type = parameter_type_from_string(j.at("type").get<std::string>());
    if (!type) throw ParameterError(fmt::format("parameter '{}': unknown type '{}'", s.name, j.at("type").dump()));
    s.type = *type;
    const auto& d = j.at("default");
    switch (s.type) {
      case ParameterType::kBool: s.default_value = d.get<bool>(); break;
      case ParameterType::kInteger: s.default_value = d.get<std::int64_t>(); break;
      case ParameterType::kReal: s.default_value = d.get<double>(); break;
      case ParameterType::kString:
      case ParameterType::kPath: s.default_value = d.get<std::string>(); break;
      case ParameterType::kRealVector: s.default_value = d.get<std::vector<double>>(); break;
    }
    if (j.contains("min")) s.min = j["min"].get<double>();
    if (j.contains("max")) s.max = j["max"].get<double>();
    if (j.contains("choices")) s.choices = j["choices"].get<std::vector<std::string>>();
    if (j.contains("size")) s.size = j["size"].get<std::size_t>();
    if (j.contains("must_exist")) s.must_exist = j["must_exist"].get<bool>();
    if (j.contains("unit")) s.unit = j["unit"].get<std::string>();
    if (j.contains("description")) s.description = j["description"].get<std::string>();
    if (j.contains("dynamic")) s.dynamic = j["dynamic"].get<bool>();
    return s;
  } catch (const nlohmann::json::exception& e) {
    throw ParameterError(fmt::format("malformed parameter description {}: {}", j.dump(), e.what()));
  }
}

}  // namespace pliant::runtime
