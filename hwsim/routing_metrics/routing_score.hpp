#pragma once
// pliant::hwsim::routing — the cable-routing task scored against the bench's truth (the scorer
// `routing_metrics`, routing_metrics_component.cpp; docs/cable_routing.md "Result"). Pure: no
// DDS. Truth arrives in the bench's pin order; the task names pins by the chain's numbering
// (increasing bench x, ties increasing y), so the scorer sorts the true centres the same way.
#include <cstdint>
#include <string>
#include <vector>

namespace pliant::hwsim::routing {

struct Point {
  double x = 0.0, y = 0.0;
};

/// One contact of the task (what the user asked for).
struct TaskContact {
  int pin = 0;        ///< the chain's pin number (pin_base: the first pin's number)
  int side = 1;       ///< +1 ccw (cable turns anticlockwise walking F -> M), -1 cw
  double wrap = 0.0;  ///< rad, nominal
};

/// The bench's truth for one pin (RoutingTruth.contacts, bench order).
struct TruthContact {
  bool touching = false;
  int side = 0;
  double wrap = 0.0;       ///< rad
  double arc_start = 0.0;  ///< m from F
};

struct ContactScore {
  int pin = 0;               ///< chain number
  int bench_index = -1;      ///< index in the bench's order (-1: no such pin)
  bool touching = false;
  bool side_ok = false;
  double wrap = 0.0;         ///< rad, true, at completion (0 if not touching)
  double wrap_error = 0.0;   ///< rad, true - nominal
  double final_wrap = 0.0;   ///< rad, true, at the end
  double arc_start = 0.0;    ///< m, at the end
  bool made = false;         ///< touching, right side, |wrap error| <= tolerance
};

struct Score {
  std::vector<ContactScore> contacts;
  int contacts_made = 0;     ///< leading contacts made in order (arc_start increasing)
  bool all_made = false;     ///< every contact made, in order along the cable
  double max_abs_wrap_error = 0.0;  ///< rad, over the task's contacts
  std::string summary;       ///< one line: per contact pin, wrap, error, side
};

/// For the chain's pin numbering: order[k] = bench index of the k-th pin by increasing x
/// (ties: increasing y).
std::vector<int> chain_order(const std::vector<Point>& bench_centers);

/// Scores `task` against the truth. A contact's wrap is judged when the contact is completed
/// (a later contact changes an earlier one's wrap: the taut cable then leaves that pin towards
/// the next; planning/cable_routing/task.hpp): at_completion[k] is the truth (bench pin order)
/// when the executor completed contact k, empty if it never did (then the final truth is used).
/// A contact is made when, both at its completion and at the end, the cable touches the pin on
/// the task's side, and its wrap at completion is within wrap_tolerance of the nominal; in
/// order when the made contacts' arc_start (from F, at the end) increase in task order.
/// pin_base: the number of the first pin (1: the task says "1:ccw:90" for the leftmost pin).
Score score(const std::vector<TaskContact>& task, const std::vector<Point>& bench_centers,
            const std::vector<std::vector<TruthContact>>& at_completion, const std::vector<TruthContact>& final_truth,
            double wrap_tolerance, int pin_base);

}  // namespace pliant::hwsim::routing
