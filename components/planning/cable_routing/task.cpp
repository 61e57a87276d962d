// Routing task: text form and the shared random draw (task.hpp).
#include "planning/cable_routing/task.hpp"

#include "planning/cable_routing/layout.hpp"

#include <fmt/format.h>

#include <cmath>
#include <cstdlib>
#include <set>
#include <sstream>
#include <stdexcept>

namespace pliant::planning::routing {
namespace {

constexpr double kDeg = M_PI / 180.0;

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == sep) {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

bool parse_int(const std::string& s, long* v) {
  if (s.empty()) return false;
  char* end = nullptr;
  *v = std::strtol(s.c_str(), &end, 10);
  return end && *end == '\0';
}

bool parse_double(const std::string& s, double* v) {
  if (s.empty()) return false;
  char* end = nullptr;
  *v = std::strtod(s.c_str(), &end);
  return end && *end == '\0' && std::isfinite(*v);
}

}  // namespace

const char* to_string(TaskParseStatus s) {
  switch (s) {
    case TaskParseStatus::kOk: return "ok";
    case TaskParseStatus::kEmpty: return "empty";
    case TaskParseStatus::kSyntax: return "syntax";
    case TaskParseStatus::kBadPin: return "bad pin";
    case TaskParseStatus::kBadSide: return "bad side";
    case TaskParseStatus::kBadWrap: return "bad wrap";
    case TaskParseStatus::kRepeatedPin: return "repeated pin";
  }
  return "?";
}

bool RoutingTask::IsValid(int pin_count, std::string* why) const {
  auto fail = [&](std::string m) {
    if (why) *why = std::move(m);
    return false;
  };
  if (contacts.empty()) return fail("the task has no contact");
  std::set<int> seen;
  for (std::size_t i = 0; i < contacts.size(); ++i) {
    const auto& c = contacts[i];
    if (c.pin < 1 || (pin_count >= 0 && c.pin > pin_count))
      return fail(fmt::format("contact {}: pin {} is not one of the {} pins", i + 1, c.pin, pin_count < 0 ? 0 : pin_count));
    if (c.side != 1 && c.side != -1) return fail(fmt::format("contact {}: side {} is not +1 or -1", i + 1, c.side));
    if (!(c.wrap > 0.0 && c.wrap <= 2.0 * M_PI + 1e-9))
      return fail(fmt::format("contact {}: wrap {} rad is not in (0, 2 pi]", i + 1, c.wrap));
    if (!seen.insert(c.pin).second) return fail(fmt::format("contact {}: pin {} is named twice", i + 1, c.pin));
  }
  return true;
}

TaskParseResult parse_task(const std::string& text, int pin_count) {
  TaskParseResult r;
  std::istringstream in(text);
  std::string entry;
  std::set<int> seen;
  int index = 0;
  auto fail = [&](TaskParseStatus s, const std::string& what) {
    r.status = s;
    r.error = fmt::format("contacts entry {} '{}': {}", index, entry, what);
    r.task.contacts.clear();
    return r;
  };
  while (in >> entry) {
    ++index;
    const auto parts = split(entry, ':');
    if (parts.size() != 3) return fail(TaskParseStatus::kSyntax, "expected pin:side:wrap_deg, e.g. 1:ccw:90");
    ContactSpec c;
    long pin = 0;
    if (!parse_int(parts[0], &pin)) return fail(TaskParseStatus::kSyntax, fmt::format("pin '{}' is not an integer", parts[0]));
    if (pin < 1) return fail(TaskParseStatus::kBadPin, "pins are numbered from 1 (by increasing bench x)");
    if (pin_count >= 0 && pin > pin_count)
      return fail(TaskParseStatus::kBadPin, fmt::format("pin {} does not exist: {} pin(s) seen", pin, pin_count));
    c.pin = static_cast<int>(pin);
    const std::string& side = parts[1];
    if (side == "ccw" || side == "+1" || side == "1") {
      c.side = +1;
    } else if (side == "cw" || side == "-1") {
      c.side = -1;
    } else {
      return fail(TaskParseStatus::kBadSide, fmt::format("side '{}' is not ccw, cw, +1 or -1", side));
    }
    double wrap_deg = 0.0;
    if (!parse_double(parts[2], &wrap_deg)) return fail(TaskParseStatus::kSyntax, fmt::format("wrap '{}' is not a number", parts[2]));
    if (!(wrap_deg > 0.0 && wrap_deg <= 360.0))
      return fail(TaskParseStatus::kBadWrap, fmt::format("wrap {} deg is not in (0, 360]", wrap_deg));
    c.wrap = wrap_deg * kDeg;
    if (!seen.insert(c.pin).second) return fail(TaskParseStatus::kRepeatedPin, fmt::format("pin {} is named twice", c.pin));
    r.task.contacts.push_back(c);
  }
  if (r.task.contacts.empty()) {
    r.status = TaskParseStatus::kEmpty;
    r.error = "contacts: no contact given (expected e.g. \"1:ccw:90 2:cw:180\" or \"random\")";
    return r;
  }
  r.status = TaskParseStatus::kOk;
  return r;
}

std::string format_task(const RoutingTask& task) {
  std::string out;
  for (const auto& c : task.contacts) {
    if (!out.empty()) out += ' ';
    const double deg = c.wrap / kDeg;
    const double whole = std::round(deg);
    out += fmt::format("{}:{}:", c.pin, c.side > 0 ? "ccw" : "cw");
    out += std::abs(deg - whole) < 1e-9 ? fmt::format("{}", static_cast<long>(whole)) : fmt::format("{:.4f}", deg);
  }
  return out;
}

RoutingTask draw_random_task(std::uint64_t seed, int pin_count) {
  if (pin_count < 1) throw std::invalid_argument(fmt::format("draw_random_task: pin_count {} < 1", pin_count));
  const RandomLayout l = draw_random_layout(seed);
  if (!l.ok) throw std::invalid_argument(l.why);
  if (static_cast<int>(l.pins.size()) != pin_count)
    throw std::invalid_argument(fmt::format("draw_random_task: seed {}'s random layout has {} pin(s), the scene {}: not that "
                                            "layout",
                                            seed, l.pins.size(), pin_count));
  return l.task;
}

}  // namespace pliant::planning::routing
