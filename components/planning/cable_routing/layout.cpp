// Random routing layouts (layout.hpp).
#include "planning/cable_routing/layout.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace pliant::planning::routing {
namespace {

constexpr double kDeg = M_PI / 180.0;
const std::string kUnroutable = "the planner refuses it: ";

struct Rng {  // splitmix64: the same sequence on every platform (no std:: distributions)
  std::uint64_t s;
  std::uint64_t next() {
    std::uint64_t z = (s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  double uniform(double lo, double hi) { return lo + (hi - lo) * static_cast<double>(next() >> 11) * 0x1.0p-53; }
  int sign() { return (next() >> 63) ? +1 : -1; }
};

// One draw in the seed's sequence; "" and *out filled if it passes the checks.
std::string one_draw(Rng& rng, int n, const RandomLayoutOptions& o, RandomLayout* out) {
  const Vec2 f = o.f.p();
  std::vector<Pin> pins;   // contact order (= pin order after the sort below, checked)
  std::vector<int> sides;
  std::vector<double> phi_in, final_wrap;
  // Pin 1: off the start line on the side its contact needs.
  {
    const int s = rng.sign();  // +1: above the line (ccw), -1: below (cw)
    const double d = rng.uniform(o.first_min, o.first_max), a = s * rng.uniform(o.first_angle_min, o.first_angle_max) * kDeg;
    const double r = rng.uniform(o.radius_min, o.radius_max);
    pins.push_back({f + d * unit(o.f.theta + a), r});
    sides.push_back(s);
    double phi = 0.0;
    if (!tangent_direction(f, 0.0, pins[0].center, s * (r + o.cable_radius), &phi)) return "F inside pin 1";
    phi_in.push_back(phi);
  }
  for (int k = 1; k < n; ++k) {
    const int sk = sides[k - 1], s = rng.sign();
    const double psi = rng.uniform(o.final_wrap_min, o.final_wrap_max) * kDeg;
    const double t = rng.uniform(o.tangent_min, o.tangent_max), r = rng.uniform(o.radius_min, o.radius_max);
    const double phi = phi_in[k - 1] + sk * psi;
    const Pin& p = pins[k - 1];
    const Vec2 dep = p.center - sk * (p.radius + o.cable_radius) * normal(phi);
    const Vec2 touch = dep + t * unit(phi);
    pins.push_back({touch + s * (r + o.cable_radius) * normal(phi), r});
    sides.push_back(s);
    phi_in.push_back(phi);
    final_wrap.push_back(psi);
  }
  // Pins inside the region, apart, in increasing x (the task numbers them so; contact order
  // is pin order here: a chain that doubles back in x is drawn again).
  for (int i = 0; i < n; ++i) {
    const Vec2& c = pins[i].center;
    if (std::abs(c.x()) > o.region_x || std::abs(c.y()) > o.region_y) return fmt::format("pin {} outside the region", i + 1);
    if (i > 0 && !(c.x() > pins[i - 1].center.x())) return "pins not in increasing x";
    for (int j = 0; j < i; ++j)
      if ((c - pins[j].center).norm() - pins[i].radius - pins[j].radius < o.min_gap) return fmt::format("pins {} and {} too close", j + 1, i + 1);
  }
  // The task: wraps at completion.
  RoutingTask task;
  std::vector<double> wraps;
  for (int k = 0; k < n; ++k) {
    double w = k + 1 < n ? final_wrap[k] - sides[k] * sides[k + 1] * o.approach * kDeg
                         : rng.uniform(o.last_wrap_min, o.last_wrap_max) * kDeg;
    w = std::round(w / kDeg) * kDeg;
    if (!(w >= 15.0 * kDeg)) return fmt::format("contact {}: wrap at completion {:.0f} deg too small", k + 1, w / kDeg);
    wraps.push_back(w);
    task.contacts.push_back({k + 1, sides[k], w});
  }
  // M at each completion; the straight segments (F -> pin 1, pin k -> pin k+1, last -> M) off
  // the other pins; the length.
  out->m_completion.clear();
  double length = 0.0;
  Vec2 prev = f;
  for (int k = 0; k < n; ++k) {
    const Pin& p = pins[k];
    const double R = p.radius + o.cable_radius;
    const Vec2 arrive = p.center - sides[k] * R * normal(phi_in[k]);
    auto clear_of_others = [&](const Vec2& a, const Vec2& b, int skip1, int skip2) {
      for (int j = 0; j < n; ++j)
        if (j != skip1 && j != skip2 && point_segment_distance(pins[j].center, a, b) - pins[j].radius < o.segment_clearance)
          return false;
      return true;
    };
    if (!clear_of_others(prev, arrive, k - 1, k)) return fmt::format("the cable to pin {} passes another pin", k + 1);
    length += (arrive - prev).norm();
    const double phi_c = phi_in[k] + sides[k] * wraps[k];
    const Vec2 dep = p.center - sides[k] * R * normal(phi_c);
    const Vec2 m = dep + o.free_length * unit(phi_c);
    if (std::abs(m.x()) > o.workspace_x || std::abs(m.y()) > o.workspace_y)
      return fmt::format("M at contact {}'s completion outside the workspace", k + 1);
    if (std::abs(wrap_pi(phi_c)) > o.max_theta * kDeg) return fmt::format("M's heading at contact {}'s completion", k + 1);
    if (!clear_of_others(dep, m, k, -1)) return fmt::format("the free cable after contact {} passes another pin", k + 1);
    for (int j = 0; j < n; ++j)
      if (j != k && (m - pins[j].center).norm() < pins[j].radius + o.m_clearance) return fmt::format("M at contact {} on a pin", k + 1);
    out->m_completion.push_back(m);
    if (k == 0) out->start_length = length + R * wraps[0] + o.free_length;
    if (k + 1 < n) {
      length += R * (k + 1 < n ? final_wrap[k] : wraps[k]);
      prev = p.center - sides[k] * R * normal(phi_in[k + 1]);
    } else {
      length += R * wraps[k] + o.free_length;
    }
  }
  if (length > o.max_length) return fmt::format("nominal cable {:.3f} m > {:.3f} m", length, o.max_length);
  // Start: M on the start line, beyond pin 1.
  const double chord = out->start_length - o.start_bow;
  out->m_start = {f.x() + chord * std::cos(o.f.theta), f.y() + chord * std::sin(o.f.theta), o.f.theta};
  const Vec2 along = unit(o.f.theta);
  if ((pins[0].center - f).dot(along) + pins[0].radius + 0.04 > chord) return "M's start not beyond pin 1";
  // The start cable bows sideways (~2.6 cm for the 5 mm of start_bow over ~0.2 m): pin 1's surface
  // keeps start_line_clearance off the start line (seeds 4, 6, 8, 9, 11, 13 at 0-22 mm: the bench refused the start).
  {
    const Vec2 d = pins[0].center - f;
    if (std::abs(along.x() * d.y() - along.y() * d.x()) - pins[0].radius < o.start_line_clearance)
      return "pin 1 too close to the start cable (its bow)";
  }
  for (int j = 0; j < n; ++j)
    if ((out->m_start.p() - pins[j].center).norm() < pins[j].radius + 0.045) return "M's start on a pin";
  out->pins = pins;
  out->task = task;
  if (o.check_routable) {
    Scene scene;
    scene.pins = pins;
    scene.f = o.f;
    scene.m = out->m_start;
    scene.active_length = out->start_length;
    if (std::string why = check_nominal(scene, task, 0, o.planner); !why.empty()) return kUnroutable + why;
    // The planner decides from the pins as the localizer sees them: routable also with every
    // radius sensing_margin larger or smaller, and with the pins shifted by it along x or y.
    const double e = o.sensing_margin;
    if (e > 0.0) {
      const struct { double dr, dx, dy; const char* what; } variants[] = {
          {+e, 0, 0, "radii larger"}, {-e, 0, 0, "radii smaller"}, {0, +e, 0, "pins shifted +x"},
          {0, -e, 0, "pins shifted -x"}, {0, 0, +e, "pins shifted +y"}, {0, 0, -e, "pins shifted -y"}};
      for (const auto& v : variants) {
        Scene seen = scene;
        for (auto& p : seen.pins) {
          p.radius += v.dr;
          p.center += Vec2(v.dx, v.dy);
        }
        if (std::string why = check_nominal(seen, task, 0, o.planner); !why.empty())
          return fmt::format("{}with the {} by {:.1f} mm: {}", kUnroutable, v.what, e * 1e3, why);
      }
    }
  }
  return "";
}

}  // namespace

bool RandomLayoutOptions::IsValid(std::string* why) const {
  auto fail = [&](std::string m) {
    if (why) *why = std::move(m);
    return false;
  };
  if (!(0.0 < first_min && first_min <= first_max)) return fail("random layout: 0 < first_min <= first_max");
  if (!(0.0 <= first_angle_min && first_angle_min <= first_angle_max && first_angle_max < 90.0))
    return fail("random layout: 0 <= first_angle_min <= first_angle_max < 90 deg");
  if (!(0.0 < radius_min && radius_min <= radius_max)) return fail("random layout: 0 < radius_min <= radius_max");
  if (!(0.0 < tangent_min && tangent_min <= tangent_max)) return fail("random layout: 0 < tangent_min <= tangent_max");
  if (!(0.0 < final_wrap_min && final_wrap_min <= final_wrap_max && final_wrap_max < 180.0))
    return fail("random layout: 0 < final_wrap_min <= final_wrap_max < 180 deg");
  if (!(0.0 < last_wrap_min && last_wrap_min <= last_wrap_max && last_wrap_max < 350.0))
    return fail("random layout: 0 < last_wrap_min <= last_wrap_max < 350 deg");
  if (!(approach >= 0.0 && free_length > 0.0 && region_x > 0.0 && region_y > 0.0 && workspace_x > 0.0 && workspace_y > 0.0 &&
        max_theta > 0.0 && min_gap >= 0.0 && segment_clearance >= 0.0 && max_length > 0.0 && start_bow >= 0.0 &&
        cable_radius >= 0.0 && max_draws > 0 && sensing_margin >= 0.0 && sensing_margin < radius_min))
    return fail("random layout: approach, gaps, clearances, sensing_margin >= 0 (and < radius_min); lengths, region, workspace, max_theta, max_draws > 0");
  if (std::string w; !planner.IsValid(&w)) return fail("random layout: planner options: " + w);
  return true;
}

RandomLayout draw_random_layout(std::uint64_t seed, const RandomLayoutOptions& o) {
  RandomLayout out;
  if (!o.IsValid(&out.why)) return out;
  Rng rng{seed * 0x2545f4914f6cdd1dULL + 0x7f4a7c15ULL};
  const int n = 1 + static_cast<int>(rng.next() % 3);  // the seed's pin count, kept over the redraws
  std::string last;
  int unroutable = 0;
  for (int d = 1; d <= o.max_draws; ++d) {
    RandomLayout l;
    last = one_draw(rng, n, o, &l);
    if (last.empty()) {
      l.ok = true;
      l.draws = d;
      l.unroutable = unroutable;
      return l;
    }
    if (last.rfind(kUnroutable, 0) == 0) ++unroutable;
  }
  out.why = fmt::format("random layout (seed {}): none of {} draws passes its checks (the last: {})", seed, o.max_draws, last);
  return out;
}

std::string format_pins(const std::vector<Pin>& pins) {
  std::string s;
  for (const auto& p : pins) s += fmt::format("{}{:.4f} {:.4f} {:.4f}", s.empty() ? "" : "  ", p.center.x(), p.center.y(), p.radius);
  return s;
}

}  // namespace pliant::planning::routing
