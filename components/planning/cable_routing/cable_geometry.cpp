// Taut-cable model, footprints, ACMI, homotopy (cable_geometry.hpp; README.md).
#include "planning/cable_routing/cable_geometry.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace pliant::planning::routing {

const Vec2 kRayDirection = Vec2(0.0137, 1.0).normalized();

double wrap_pi(double a) {
  a = std::fmod(a + M_PI, 2.0 * M_PI);
  if (a <= 0.0) a += 2.0 * M_PI;
  return a - M_PI;
}

double wrap_2pi(double a) {
  a = std::fmod(a, 2.0 * M_PI);
  if (a < 0.0) a += 2.0 * M_PI;
  if (a >= 2.0 * M_PI) a -= 2.0 * M_PI;
  return a;
}

Vec2 unit(double phi) { return {std::cos(phi), std::sin(phi)}; }
Vec2 normal(double phi) { return {-std::sin(phi), std::cos(phi)}; }

bool tangent_direction(const Vec2& a, double rho_a, const Vec2& b, double rho_b, double* phi) {
  const Vec2 d = b - a;
  const double dist = d.norm();
  const double s = (rho_b - rho_a);
  if (!(dist > 1e-12) || std::abs(s) >= dist) return false;
  const double beta = std::atan2(d.y(), d.x());
  // d . n(phi) = dist sin(beta - phi) = s, with cos(beta - phi) > 0.
  *phi = wrap_pi(beta - std::asin(s / dist));
  return true;
}

TautCable taut_cable(const Vec2& f, const std::vector<Pin>& pins, const std::vector<Wrap>& contacts, const Vec2& m) {
  TautCable t;
  t.contacts = contacts;
  t.f = f;
  t.m = m;
  for (std::size_t i = 0; i < contacts.size(); ++i) {
    if (contacts[i].pin < 0 || contacts[i].pin >= static_cast<int>(pins.size())) {
      t.why = fmt::format("contact {} names pin index {} of {}", i + 1, contacts[i].pin, pins.size());
      return t;
    }
  }
  // Nodes: f (point), each contact (signed circle), m (point).
  struct Node {
    Vec2 c;
    double rho;
  };
  std::vector<Node> nodes;
  nodes.push_back({f, 0.0});
  for (const auto& w : contacts) nodes.push_back({pins[w.pin].center, w.side * pins[w.pin].radius});
  nodes.push_back({m, 0.0});
  const std::size_t k = contacts.size();
  std::vector<double> phi(nodes.size() - 1);
  for (std::size_t i = 0; i + 1 < nodes.size(); ++i) {
    if (!tangent_direction(nodes[i].c, nodes[i].rho, nodes[i + 1].c, nodes[i + 1].rho, &phi[i])) {
      if (i == 0 && k > 0) {
        t.why = fmt::format("F is inside pin {}", contacts[0].pin + 1);
      } else if (i + 1 == nodes.size() - 1 && k > 0) {
        t.why = fmt::format("M is inside pin {}", contacts[k - 1].pin + 1);
      } else if (k == 0) {
        t.why = "F and M coincide";
      } else {
        t.why = fmt::format("pins {} and {} overlap (no tangent between them on these sides)", contacts[i - 1].pin + 1,
                            contacts[i].pin + 1);
      }
      return t;
    }
  }
  double length = 0.0;
  Vec2 prev = f;
  for (std::size_t j = 0; j < k; ++j) {
    const Node& n = nodes[j + 1];
    const double in = phi[j], out = phi[j + 1];
    const Vec2 tin = n.c - n.rho * normal(in);
    const Vec2 tout = n.c - n.rho * normal(out);
    const double psi = wrap_2pi(contacts[j].side * (out - in));
    length += (tin - prev).norm() + std::abs(n.rho) * psi;
    t.phi_in.push_back(in);
    t.phi_out.push_back(out);
    t.wrap.push_back(psi);
    t.touch_in.push_back(tin);
    t.touch_out.push_back(tout);
    prev = tout;
  }
  t.free_start = prev;
  t.free_phi = phi.back();
  t.free_length = (m - prev).norm();
  t.length = length + t.free_length;
  t.ok = true;
  return t;
}

std::vector<Vec2> TautCable::polyline(const std::vector<Pin>& pins, double max_angle) const {
  std::vector<Vec2> out;
  if (!ok) return out;
  out.push_back(f);
  for (std::size_t j = 0; j < contacts.size(); ++j) {
    const Pin& p = pins[contacts[j].pin];
    const int s = contacts[j].side;
    // Touch point at direction phi: c - s r n(phi). Walk phi from phi_in by s * wrap.
    const int steps = std::max(1, static_cast<int>(std::ceil(wrap[j] / std::max(1e-3, max_angle))));
    for (int i = 0; i <= steps; ++i) {
      const double ph = phi_in[j] + s * wrap[j] * i / steps;
      out.push_back(p.center - s * p.radius * normal(ph));
    }
  }
  out.push_back(m);
  return out;
}

double point_segment_distance(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 d = b - a;
  const double l2 = d.squaredNorm();
  if (l2 <= 0.0) return (p - a).norm();
  const double t = std::clamp((p - a).dot(d) / l2, 0.0, 1.0);
  return (p - (a + t * d)).norm();
}

bool Footprint::IsValid(std::string* why) const {
  auto fail = [&](std::string m) {
    if (why) *why = std::move(m);
    return false;
  };
  if (!(length > 0.0 && length < 1.0)) return fail(fmt::format("footprint length {} m not in (0, 1)", length));
  if (!(width > 0.0 && width < 1.0)) return fail(fmt::format("footprint width {} m not in (0, 1)", width));
  if (!(back >= 0.0 && back < length)) return fail(fmt::format("footprint back {} m not in [0, length {})", back, length));
  return true;
}

std::vector<Vec2> footprint_corners(const Footprint& fp, const Pose2& g, bool mirrored) {
  const double a0 = mirrored ? -(fp.length - fp.back) : -fp.back;
  const double a1 = mirrored ? fp.back : fp.length - fp.back;
  const Vec2 u = unit(g.theta), n = normal(g.theta), o = g.p();
  const double h = 0.5 * fp.width;
  return {o + a0 * u - h * n, o + a1 * u - h * n, o + a1 * u + h * n, o + a0 * u + h * n};
}

namespace {
bool inside_convex(const std::vector<Vec2>& poly, const Vec2& p) {
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Vec2 a = poly[i], b = poly[(i + 1) % poly.size()];
    const Vec2 e = b - a, q = p - a;
    if (e.x() * q.y() - e.y() * q.x() < 0.0) return false;
  }
  return true;
}
}  // namespace

double polygon_disc_distance(const std::vector<Vec2>& poly, const Vec2& c, double r) {
  if (inside_convex(poly, c)) return -r;
  double d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < poly.size(); ++i) d = std::min(d, point_segment_distance(c, poly[i], poly[(i + 1) % poly.size()]));
  return d - r;
}

double polygon_distance(const std::vector<Vec2>& a, const std::vector<Vec2>& b) {
  for (const auto& p : a)
    if (inside_convex(b, p)) return 0.0;
  for (const auto& p : b)
    if (inside_convex(a, p)) return 0.0;
  double d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < a.size(); ++i)
    for (std::size_t j = 0; j < b.size(); ++j) {
      d = std::min(d, point_segment_distance(a[i], b[j], b[(j + 1) % b.size()]));
      d = std::min(d, point_segment_distance(b[j], a[i], a[(i + 1) % a.size()]));
    }
  // Edges crossing without a vertex inside (two thin boxes in a cross): the vertex tests miss it.
  for (std::size_t i = 0; i < a.size(); ++i)
    for (std::size_t j = 0; j < b.size(); ++j) {
      const Vec2 p = a[i], r = a[(i + 1) % a.size()] - p, q = b[j], s = b[(j + 1) % b.size()] - q;
      const double den = r.x() * s.y() - r.y() * s.x();
      if (std::abs(den) < 1e-15) continue;
      const Vec2 qp = q - p;
      const double t = (qp.x() * s.y() - qp.y() * s.x()) / den, u = (qp.x() * r.y() - qp.y() * r.x()) / den;
      if (t >= 0.0 && t <= 1.0 && u >= 0.0 && u <= 1.0) return 0.0;
    }
  return d;
}

const char* to_string(AcmiCase c) {
  switch (c) {
    case AcmiCase::kNoContact: return "no contact";
    case AcmiCase::kPoint: return "point contact";
    case AcmiCase::kCurved: return "curved contact, 0 < psi <= pi";
    case AcmiCase::kCurvedBeyondPi: return "curved contact, pi < psi <= 2 pi";
  }
  return "?";
}

AcmiCase acmi_case(bool touching, double wrap, double point_wrap) {
  if (!touching) return AcmiCase::kNoContact;
  if (wrap <= point_wrap) return AcmiCase::kPoint;
  if (wrap <= M_PI) return AcmiCase::kCurved;
  return AcmiCase::kCurvedBeyondPi;
}

double acmi(bool touching, double wrap, double point_wrap) {
  if (!touching) return 2.0 * M_PI;
  if (!std::isfinite(wrap)) return std::numeric_limits<double>::quiet_NaN();
  const double psi = std::clamp(wrap, 0.0, 2.0 * M_PI);
  if (acmi_case(true, psi, point_wrap) == AcmiCase::kPoint) return M_PI;
  return M_PI - psi;
}

std::vector<int> crossing_word(const std::vector<Vec2>& polyline, const std::vector<Pin>& pins) {
  std::vector<int> word;
  const Vec2 w = kRayDirection;
  for (std::size_t k = 0; k + 1 < polyline.size(); ++k) {
    const Vec2 p = polyline[k], d = polyline[k + 1] - p;
    // Crossings of this segment, ordered along it.
    std::vector<std::pair<double, int>> hits;
    for (std::size_t i = 0; i < pins.size(); ++i) {
      // p + t d = c + s w, t in [0, 1), s >= 0.
      const Vec2 c = pins[i].center;
      const double den = d.x() * (-w.y()) - d.y() * (-w.x());  // det[d, -w]
      if (std::abs(den) < 1e-15) continue;
      const Vec2 q = c - p;
      const double t = (q.x() * (-w.y()) - q.y() * (-w.x())) / den;
      const double s = (d.x() * q.y() - d.y() * q.x()) / den;
      if (t < 0.0 || t >= 1.0 || s < 0.0) continue;
      // Anticlockwise about c: the segment crosses the ray from its right to its left.
      const double cr = w.x() * d.y() - w.y() * d.x();
      hits.emplace_back(t, cr > 0.0 ? static_cast<int>(i) + 1 : -(static_cast<int>(i) + 1));
    }
    std::sort(hits.begin(), hits.end());
    for (const auto& h : hits) {
      if (!word.empty() && word.back() == -h.second) {
        word.pop_back();
      } else {
        word.push_back(h.second);
      }
    }
  }
  return word;
}

namespace {
std::string word_text(const std::vector<int>& w) {
  if (w.empty()) return "(none)";
  std::string s;
  for (int x : w) s += fmt::format("{}{}{}", s.empty() ? "" : " ", x > 0 ? "+" : "-", std::abs(x));
  return s;
}
}  // namespace

HomotopyResult check_homotopy(const std::vector<Vec2>& cable, const std::vector<Pin>& pins,
                              const std::vector<Wrap>& contacts, double min_wrap, double max_wrap) {
  HomotopyResult r;
  if (cable.size() < 2) {
    r.why = fmt::format("the cable has {} point(s)", cable.size());
    return r;
  }
  const TautCable t = taut_cable(cable.front(), pins, contacts, cable.back());
  if (!t.ok) {
    r.why = t.why;
    return r;
  }
  r.wraps = t.wrap;
  r.cable_word = crossing_word(cable, pins);
  r.reference_word = crossing_word(t.polyline(pins), pins);
  if (r.cable_word != r.reference_word) {
    r.why = fmt::format("ray crossings of the cable {} differ from those of the taut reference {} (+i: anticlockwise about pin i)",
                        word_text(r.cable_word), word_text(r.reference_word));
    return r;
  }
  for (std::size_t j = 0; j < contacts.size(); ++j) {
    if (t.wrap[j] < min_wrap || t.wrap[j] > max_wrap) {
      r.why = fmt::format("contact {} (pin {} {}): the taut cable in this class wraps {:.1f} deg, outside [{:.1f}, {:.1f}]: {}",
                          j + 1, contacts[j].pin + 1, contacts[j].side > 0 ? "ccw" : "cw", t.wrap[j] * 180.0 / M_PI,
                          min_wrap * 180.0 / M_PI, max_wrap * 180.0 / M_PI,
                          t.wrap[j] > max_wrap ? "the cable does not reach around the pin (contact lost)" : "barely touching");
      return r;
    }
  }
  r.same_class = true;
  return r;
}

}  // namespace pliant::planning::routing
