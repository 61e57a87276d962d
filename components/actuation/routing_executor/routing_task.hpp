#pragma once
// The task as the executor checks it: the planner's task specification (`contacts`
// "pin:side:wrap_deg ..." or the shared random draw, components/planning/cable_routing) turned
// into the contacts the view must show (pin id as the localizer numbers pins, side, wrap in
// rad). The parsing and the random draw are the planner library's (planning/cable_routing/
// task.hpp: one definition for the planner, the executor and the scorer); this only converts:
// the task's pin numbers are 1-based, the view's pin ids 0-based (RoutingView PinSighting.id).
#include <cstdint>
#include <string>
#include <vector>

#include "actuation/routing_executor/routing_executor.hpp"

namespace pliant::actuation::routing {

/// "1:ccw:90 2:cw:180" -> contacts; false with *why naming the bad entry.
bool parse_task(const std::string& spec, std::vector<ExpectedContact>* out, std::string* why);
/// The shared random task for `seed` over `pin_count` pins (the scorer draws the same).
bool random_task(std::uint32_t seed, int pin_count, std::vector<ExpectedContact>* out, std::string* why);
/// "pin 1 ccw 90 deg, ..." for logs.
std::string format_task(const std::vector<ExpectedContact>& task);

}  // namespace pliant::actuation::routing
