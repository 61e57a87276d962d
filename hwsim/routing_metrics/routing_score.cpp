// The routing task's score (routing_score.hpp).
#include "hwsim/routing_metrics/routing_score.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <fmt/format.h>

namespace pliant::hwsim::routing {

std::vector<int> chain_order(const std::vector<Point>& c) {
  std::vector<int> order(c.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return c[static_cast<std::size_t>(a)].x != c[static_cast<std::size_t>(b)].x
               ? c[static_cast<std::size_t>(a)].x < c[static_cast<std::size_t>(b)].x
               : c[static_cast<std::size_t>(a)].y < c[static_cast<std::size_t>(b)].y;
  });
  return order;
}

Score score(const std::vector<TaskContact>& task, const std::vector<Point>& centers,
            const std::vector<std::vector<TruthContact>>& at_completion, const std::vector<TruthContact>& final_truth,
            double tol, int pin_base) {
  Score s;
  const std::vector<int> order = chain_order(centers);
  bool in_order = true;
  double last_arc = -1e300;
  for (std::size_t k = 0; k < task.size(); ++k) {
    const TaskContact& t = task[k];
    const std::vector<TruthContact>& snap =
        k < at_completion.size() && !at_completion[k].empty() ? at_completion[k] : final_truth;
    ContactScore c;
    c.pin = t.pin;
    const int i = t.pin - pin_base;
    if (i >= 0 && i < static_cast<int>(order.size())) {
      const auto b = static_cast<std::size_t>(order[static_cast<std::size_t>(i)]);
      if (b < snap.size() && b < final_truth.size()) {
        c.bench_index = static_cast<int>(b);
        const TruthContact& at = snap[b];
        const TruthContact& fin = final_truth[b];
        c.touching = at.touching && fin.touching;
        c.side_ok = c.touching && at.side == t.side && fin.side == t.side;
        c.wrap = at.touching ? at.wrap : 0.0;
        c.final_wrap = fin.touching ? fin.wrap : 0.0;
        c.arc_start = fin.arc_start;
      }
    }
    c.wrap_error = c.wrap - t.wrap;
    c.made = c.touching && c.side_ok && std::abs(c.wrap_error) <= tol;
    s.max_abs_wrap_error = std::max(s.max_abs_wrap_error, std::abs(c.wrap_error));
    if (c.made && c.arc_start <= last_arc) in_order = false;
    if (c.made) last_arc = c.arc_start;
    if (c.made && in_order && s.contacts_made == static_cast<int>(s.contacts.size())) ++s.contacts_made;
    s.summary += fmt::format("{}pin {} {}{:.1f} deg (err {:+.1f}){}", s.contacts.empty() ? "" : ", ", t.pin,
                             t.side > 0 ? "ccw " : "cw ", c.wrap * 180.0 / M_PI, c.wrap_error * 180.0 / M_PI,
                             !c.touching ? " not touching" : !c.side_ok ? " WRONG SIDE" : "");
    s.contacts.push_back(c);
  }
  s.all_made = !task.empty() && s.contacts_made == static_cast<int>(task.size());
  return s;
}

}  // namespace pliant::hwsim::routing
