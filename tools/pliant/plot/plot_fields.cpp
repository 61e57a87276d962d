#include "tools/pliant/plot/plot_fields.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <regex>
#include <set>
#include <sstream>

#include <fmt/format.h>

namespace pliant::plotcmd {

using json = nlohmann::ordered_json;

std::vector<PathStep> parse_path(const std::string& path) {
  std::vector<PathStep> steps;
  std::size_t i = 0;
  if (path.empty()) throw FieldError("empty field path");
  while (i < path.size()) {
    PathStep s;
    const std::size_t start = i;
    while (i < path.size() && path[i] != '.' && path[i] != '[') ++i;
    s.member = path.substr(start, i - start);
    if (s.member.empty() && (steps.empty() || path[start] != '['))
      throw FieldError(fmt::format("field path '{}': empty member name at character {}", path, start + 1));
    if (!s.member.empty()) {
      if (!(std::isalpha(static_cast<unsigned char>(s.member[0])) || s.member[0] == '_') ||
          s.member.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_") != std::string::npos)
        throw FieldError(fmt::format("field path '{}': '{}' is not an IDL member name", path, s.member));
      steps.push_back(s);
    }
    while (i < path.size() && path[i] == '[') {
      const auto close = path.find(']', i);
      const std::string digits = close == std::string::npos ? "" : path.substr(i + 1, close - i - 1);
      if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos || digits.size() > 9)
        throw FieldError(fmt::format("field path '{}': bad index at character {} (expected [N])", path, i + 1));
      steps.push_back({"", static_cast<std::size_t>(std::stoul(digits))});
      i = close + 1;
    }
    if (i < path.size()) {
      if (path[i] != '.') throw FieldError(fmt::format("field path '{}': unexpected '{}'", path, path[i]));
      ++i;
      if (i == path.size()) throw FieldError(fmt::format("field path '{}' ends with '.'", path));
    }
  }
  return steps;
}

FieldSpec resolve_field(const std::string& text, const std::vector<std::string>& topics) {
  const std::string* best = nullptr;
  for (const auto& t : topics)
    if (text.size() > t.size() + 1 && text.compare(0, t.size(), t) == 0 && text[t.size()] == '.' &&
        (!best || t.size() > best->size()))
      best = &t;
  if (!best) {
    std::string have;
    for (const auto& t : topics) have += (have.empty() ? "" : ", ") + t;
    throw FieldError(fmt::format("'{}' names no field of a known topic (expected TOPIC.FIELD; topics: {})", text,
                                 have.empty() ? "none" : have));
  }
  FieldSpec f;
  f.text = text;
  f.topic = *best;
  f.path = text.substr(best->size() + 1);
  f.steps = parse_path(f.path);
  return f;
}

namespace {

std::string describe(const json& v) {
  if (v.is_object()) {
    std::string members;
    for (auto it = v.begin(); it != v.end(); ++it) members += (members.empty() ? "" : ", ") + it.key();
    return "a struct with members " + members;
  }
  if (v.is_array()) return fmt::format("a sequence/array of {} (pick an element with [i])", v.size());
  if (v.is_string()) return fmt::format("a string (\"{}\")", v.get<std::string>());
  return v.dump();
}

}  // namespace

double field_value(const json& sample, const std::vector<PathStep>& steps, const std::string& what) {
  const json* v = &sample;
  std::string at;
  for (const auto& s : steps) {
    if (!s.member.empty()) {
      if (!v->is_object() || !v->contains(s.member))
        throw FieldError(fmt::format("{}: no member '{}' at '{}' ({})", what, s.member, at.empty() ? "sample" : at,
                                     describe(*v)));
      v = &(*v)[s.member];
      at += (at.empty() ? "" : ".") + s.member;
    } else {
      if (!v->is_array()) throw FieldError(fmt::format("{}: '{}' is not a sequence ({})", what, at, describe(*v)));
      if (*s.index >= v->size())
        throw FieldError(fmt::format("{}: index [{}] past the end of '{}' ({} elements)", what, *s.index, at, v->size()));
      v = &(*v)[*s.index];
      at += fmt::format("[{}]", *s.index);
    }
  }
  if (v->is_number()) return v->get<double>();
  if (v->is_boolean()) return v->get<bool>() ? 1.0 : 0.0;
  if (v->is_string()) {  // SampleCodec spells non-finite floats as strings
    const auto s = v->get<std::string>();
    if (s == "nan") return std::nan("");
    if (s == "inf") return INFINITY;
    if (s == "-inf") return -INFINITY;
  }
  throw FieldError(fmt::format("{}: '{}' is not a number but {}", what, at, describe(*v)));
}

std::optional<double> header_stamp_s(const json& sample) {
  if (!sample.is_object() || !sample.contains("header")) return std::nullopt;
  const auto& h = sample["header"];
  if (!h.is_object() || !h.contains("stamp_ns") || !h["stamp_ns"].is_number()) return std::nullopt;
  return static_cast<double>(h["stamp_ns"].get<std::int64_t>()) * 1e-9;
}

std::string unit_from_schema(const std::string& schema_text, const std::string& type_name,
                             const std::vector<PathStep>& steps) {
  // struct short name -> member -> (member type's short name, unit)
  struct Member {
    std::string type, unit;
  };
  std::map<std::string, std::map<std::string, Member>> structs;
  static const std::set<std::string> kUnits = {
      "m",   "mm",  "rad", "deg", "s",     "ms",      "us",   "ns",   "N",   "N*m",   "Nm",    "m/s", "rad/s", "m/s^2",
      "Hz",  "px",  "J",   "W",   "kg",    "Pa",      "N/m",  "1/m",  "T",   "V",     "A",     "K",   "m^2",   "m^3",
      "px/s", "N/s", "N*s/m", "rad/s^2", "m^-1", "kg*m^2", "N/rad", "mT", "uT"};
  static const std::regex struct_re(R"(struct\s+(\w+)\s*\{)");
  static const std::regex member_re(R"(^\s*([A-Za-z_][\w:<>, ]*?)\s+(\w+)\s*(\[[^\]]*\]\s*)*;\s*(//\s*(.*))?$)");
  for (std::sregex_iterator it(schema_text.begin(), schema_text.end(), struct_re), end; it != end; ++it) {
    const std::string name = (*it)[1];
    const auto body_start = static_cast<std::size_t>(it->position() + it->length());
    const auto body_end = schema_text.find("};", body_start);
    std::istringstream body(schema_text.substr(body_start, body_end - body_start));
    auto& members = structs[name];
    for (std::string line; std::getline(body, line);) {
      std::smatch m;
      if (!std::regex_match(line, m, member_re)) continue;
      std::string type = m[1];
      // sequence<T, N> / T[N]: the element type; scoped names: the last component.
      if (const auto lt = type.find('<'); lt != std::string::npos && type.rfind("sequence", 0) == 0)
        type = type.substr(lt + 1, type.find_first_of(",>", lt) - lt - 1);
      if (const auto colon = type.rfind("::"); colon != std::string::npos) type = type.substr(colon + 2);
      std::string unit;
      if (m[5].matched) {
        std::istringstream words(m[5].str());
        std::string first;
        words >> first;
        while (!first.empty() && (first.back() == ',' || first.back() == ';' || first.back() == '.')) first.pop_back();
        if (kUnits.count(first)) unit = first;
      }
      members[m[2]] = {type, unit};
    }
  }
  std::string type = type_name.substr(type_name.rfind("::") == std::string::npos ? 0 : type_name.rfind("::") + 2);
  std::string unit;
  for (const auto& s : steps) {
    if (s.member.empty()) continue;  // an index keeps the element type
    const auto st = structs.find(type);
    if (st == structs.end()) break;
    const auto mem = st->second.find(s.member);
    if (mem == st->second.end()) break;
    if (!mem->second.unit.empty()) unit = mem->second.unit;
    type = mem->second.type;
  }
  return unit;
}

pliant::plot::Figure make_figure(const PlotRequest& r) {
  namespace plt = pliant::plot;
  if (r.series.empty()) throw FieldError("nothing to plot: no field given");
  plt::Figure fig(r.width, r.height);
  fig.title(r.title);
  auto& ax = fig.axes().legend(plt::LegendAt::kTopRight);
  std::set<std::string> units;
  for (const auto& s : r.series) units.insert(s.unit);
  const std::string y_unit = units.size() == 1 ? *units.begin() : "";
  if (r.series.size() == 1) ax.y_label(r.series.front().field.text, y_unit);
  else ax.y_label(units.size() == 1 ? "value" : "value (units per legend)", y_unit);
  if (r.x) ax.x_label(r.x->field.text, r.x->unit);
  else ax.x_label(r.time_label, "s");
  for (std::size_t i = 0; i < r.series.size(); ++i) {
    const auto& s = r.series[i];
    if (s.y.empty()) throw FieldError(fmt::format("{}: no samples", s.field.text));
    plt::Series out;
    out.label = units.size() > 1 && !s.unit.empty() ? plt::label_with_unit(s.field.text, s.unit) : s.field.text;
    out.colour = plt::palette(i);
    out.missing = plt::Missing::kGap;  // a NaN sample breaks the line, it is data too
    if (!r.x) {
      out.x = s.t;
      out.y = s.y;
    } else {
      const auto& x = *r.x;
      if (x.y.empty()) throw FieldError(fmt::format("{}: no samples (--x)", x.field.text));
      if (x.field.topic == s.field.topic && x.t == s.t) {
        out.x = x.y;  // the same samples
        out.y = s.y;
      } else {
        std::size_t j = 0;
        for (std::size_t k = 0; k < s.t.size(); ++k) {
          while (j + 1 < x.t.size() && x.t[j + 1] <= s.t[k]) ++j;
          if (x.t[j] > s.t[k]) continue;  // before the first x sample
          out.x.push_back(x.y[j]);
          out.y.push_back(s.y[k]);
        }
        if (out.x.empty())
          throw FieldError(fmt::format("{}: no sample at or after the first sample of {} (--x)", s.field.text,
                                       x.field.text));
      }
      out.line = plt::LineStyle::kNone;  // x-y: markers, the order of samples is not a curve
      out.marker = plt::Marker::kDot;
      out.marker_size = 0.6;
      if (x.field.topic == s.field.topic) {  // one sample after the other along a path: a line
        out.line = plt::LineStyle::kSolid;
        out.marker = plt::Marker::kNone;
      }
    }
    ax.add(std::move(out));
  }
  return fig;
}

}  // namespace pliant::plotcmd
