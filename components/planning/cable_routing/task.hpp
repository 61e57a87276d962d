#pragma once
// pliant::planning::routing — the routing task: which pins the cable goes around, in which
// order, on which side and how far (seed 001 ch. 6; docs/cable_routing.md, README.md here).
//
// Text form (the `contacts` parameter of cable_routing and of the scorer):
//   "pin:side:wrap_deg pin:side:wrap_deg ..."     e.g. "1:ccw:90 2:cw:180"
// in the order the contacts are made.
//   pin       1-based pin number: pin n is the n-th pin by increasing bench x (ties: increasing
//             y), i.e. element n-1 of the pins sorted that way (RoutingView.pins in pin order).
//   side      ccw | cw (also +1 | -1): walking the cable from F to M it turns anticlockwise
//             (ccw: the pin on its left, RoutingView side +1) or clockwise (cw, -1) around the pin.
//   wrap_deg  the nominal wrap angle psi in degrees, 0 < psi <= 360: the angle of the arc of pin
//             surface the cable covers when this contact is completed (after its post-contact
//             rotation and pull, before the next contact's motion; for the last contact it is
//             the final wrap). A later contact changes an earlier contact's wrap (the taut
//             cable then leaves that pin along the tangent towards the next pin): the scorer
//             judges each contact's wrap when the contact is completed.
// Or "random": draw_random_task(task_seed, pin_count).
#include <cstdint>
#include <string>
#include <vector>

namespace pliant::planning::routing {

/// One contact of the task.
struct ContactSpec {
  int pin = 1;        ///< 1-based pin number (see above)
  int side = +1;      ///< +1 ccw (pin on the cable's left walking F -> M), -1 cw
  double wrap = 0.0;  ///< rad, nominal wrap angle, 0 < wrap <= 2 pi
};

/// The ordered contacts. Each pin at most once.
struct RoutingTask {
  std::vector<ContactSpec> contacts;
  /// Non-empty, every side +-1, every wrap in (0, 2 pi], pins >= 1 (and <= pin_count when
  /// pin_count >= 0), no pin twice. `why` (if given) names the first offending contact.
  bool IsValid(int pin_count = -1, std::string* why = nullptr) const;
};

enum class TaskParseStatus {
  kOk,
  kEmpty,        ///< no contact in the text
  kSyntax,       ///< an entry is not "pin:side:wrap_deg"
  kBadPin,       ///< pin number < 1, or > pin_count
  kBadSide,      ///< side not ccw / cw / +1 / -1
  kBadWrap,      ///< wrap not a finite number in (0, 360]
  kRepeatedPin,  ///< a pin named twice
};
const char* to_string(TaskParseStatus s);

struct TaskParseResult {
  TaskParseStatus status = TaskParseStatus::kEmpty;
  std::string error;  ///< names the entry (1-based position and its text) and what is wrong
  RoutingTask task;
  bool ok() const { return status == TaskParseStatus::kOk; }
};

/// Parses the text form. pin_count >= 0 also checks every pin number against it (< 0: not
/// checked, e.g. at configure before any view). "random" is not parsed here (see above).
TaskParseResult parse_task(const std::string& text, int pin_count = -1);

/// The text form, wraps in whole degrees when they are whole ("1:ccw:90 2:cw:180").
std::string format_task(const RoutingTask& task);

/// The task of the random layout of `seed` (layout.hpp: draw_random_layout, the one draw that
/// the cable bench, routing_eval and, through this, the planner, the executor and the scorer use):
/// pins 1..n in order, sides and wraps of a geometrically consistent nominal configuration.
/// Throws std::invalid_argument if pin_count < 1, if the seed has no layout, or if its layout
/// has another number of pins than pin_count (the scene is not that seed's layout).
RoutingTask draw_random_task(std::uint64_t seed, int pin_count);

}  // namespace pliant::planning::routing
