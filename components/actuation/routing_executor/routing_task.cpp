// The task as the executor checks it (routing_task.hpp), from the planner library's task.
#include "actuation/routing_executor/routing_task.hpp"

#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "planning/cable_routing/task.hpp"

namespace pliant::actuation::routing {

namespace {
std::vector<ExpectedContact> convert(const planning::routing::RoutingTask& t) {
  std::vector<ExpectedContact> out;
  for (const auto& c : t.contacts) out.push_back({static_cast<std::uint32_t>(c.pin - 1), c.side, c.wrap});
  return out;
}
}  // namespace

bool parse_task(const std::string& spec, std::vector<ExpectedContact>* out, std::string* why) {
  const auto r = planning::routing::parse_task(spec);
  if (!r.ok()) {
    if (why) *why = r.error;
    return false;
  }
  *out = convert(r.task);
  return true;
}

bool random_task(std::uint32_t seed, int pin_count, std::vector<ExpectedContact>* out, std::string* why) {
  try {
    *out = convert(planning::routing::draw_random_task(seed, pin_count));
    return true;
  } catch (const std::invalid_argument& e) {
    if (why) *why = e.what();
    return false;
  }
}

std::string format_task(const std::vector<ExpectedContact>& task) {
  std::string s;
  for (const auto& c : task)
    s += fmt::format("{}{}:{}:{:.0f}", s.empty() ? "" : " ", c.pin + 1, c.side > 0 ? "ccw" : "cw", c.wrap * 180.0 / M_PI);
  return s;
}

}  // namespace pliant::actuation::routing
