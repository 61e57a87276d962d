#include "estimation/material_fit/press_fit.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace pliant::material_fit {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Least-squares slope of sigma over eps for the points of `b` within `window` strain of b's
// first point (with an intercept: the start of a branch carries the previous branch's stress).
double initial_slope(const std::vector<PressPoint>& b, double edge, double window, int* used = nullptr) {
  if (b.empty()) return kNaN;
  const double e0 = b.front().displacement / edge;
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  for (const auto& p : b) {
    const double e = p.displacement / edge, s = p.force / (edge * edge);
    if (std::abs(e - e0) > window) break;
    sx += e, sy += s, sxx += e * e, sxy += e * s, ++n;
  }
  if (used) *used = n;
  const double det = n * sxx - sx * sx;
  if (n < 3 || !(std::abs(det) > 0)) return kNaN;
  return (n * sxy - sx * sy) / det;
}
}  // namespace

PressModuli press_moduli(const std::vector<PressPoint>& curve, double edge, double window) {
  if (!(edge > 0.0) || !std::isfinite(edge)) throw std::invalid_argument("press_moduli: edge must be > 0 m");
  if (!(window > 0.0 && window < 0.5)) throw std::invalid_argument("press_moduli: window must be in (0, 0.5)");
  // Monotone branches: a reversal counts once the travel has gone back 0.2 mm from the extreme.
  const double hysteresis = 2e-4;
  std::vector<std::vector<PressPoint>> branches(1);
  int dir = 0;  // +1 compressing, -1 releasing, 0 unknown
  double extreme = 0;
  for (const auto& p : curve) {
    if (!std::isfinite(p.displacement) || !std::isfinite(p.force)) continue;
    auto& b = branches.back();
    if (b.empty()) {
      b.push_back(p);
      extreme = p.displacement;
      continue;
    }
    if (dir == 0) {
      if (std::abs(p.displacement - b.front().displacement) > hysteresis) dir = p.displacement > b.front().displacement ? 1 : -1;
      b.push_back(p);
      extreme = dir > 0 ? std::max(extreme, p.displacement) : std::min(extreme, p.displacement);
      continue;
    }
    if (dir * (p.displacement - extreme) > 0) extreme = p.displacement;
    if (dir * (extreme - p.displacement) > hysteresis) {
      // Reversal: the new branch starts at the extreme point of the old one.
      const auto rit = std::find_if(b.rbegin(), b.rend(), [&](const PressPoint& q) { return q.displacement == extreme; });
      const auto it = std::prev(rit.base());
      std::vector<PressPoint> nb(it, b.end());
      b.erase(std::next(it), b.end());
      nb.push_back(p);
      branches.push_back(std::move(nb));
      dir = -dir;
      continue;
    }
    b.push_back(p);
  }
  PressModuli m;
  m.branches = static_cast<int>(branches.size());
  int used = 0;
  m.load = initial_slope(branches[0], edge, window, &used);
  if (used < 3 || !std::isfinite(m.load))
    throw std::invalid_argument("press_moduli: the first compression has " + std::to_string(used) +
                                " points within the strain window (need >= 3)");
  const PressPoint top = branches[0].back();
  m.secant = top.displacement > 0 ? (top.force / (edge * edge)) / (top.displacement / edge) : kNaN;
  m.unload = branches.size() > 1 ? initial_slope(branches[1], edge, window) : kNaN;
  m.reload = branches.size() > 2 ? initial_slope(branches[2], edge, window) : kNaN;
  m.min = std::numeric_limits<double>::infinity();
  m.max = -m.min;
  for (double e : {m.load, m.unload, m.reload, m.secant})
    if (std::isfinite(e)) m.min = std::min(m.min, e), m.max = std::max(m.max, e);
  char line[256];
  std::snprintf(line, sizeof line,
                "press: E load %.0f, unload %.0f, reload %.0f, secant %.0f Pa (at %.1f mm): range %.0f..%.0f Pa, %d branches",
                m.load, m.unload, m.reload, m.secant, 1e3 * top.displacement, m.min, m.max, m.branches);
  m.report = line;
  return m;
}

std::vector<PressPoint> read_press_csv(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error("press curve: cannot open '" + path + "'");
  std::string line;
  int n = 0, col_d = -1, col_f = -1;
  std::vector<PressPoint> out;
  while (std::getline(f, line)) {
    ++n;
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) cells.push_back(c);
    if (col_d < 0) {
      for (int i = 0; i < static_cast<int>(cells.size()); ++i) {
        if (cells[i] == "displacement_m") col_d = i;
        if (cells[i] == "force_n") col_f = i;
      }
      if (col_d < 0 || col_f < 0)
        throw std::runtime_error("press curve " + path + ":" + std::to_string(n) + ": header needs displacement_m and force_n");
      continue;
    }
    const int need = std::max(col_d, col_f);
    char* e1 = nullptr;
    char* e2 = nullptr;
    if (static_cast<int>(cells.size()) <= need) throw std::runtime_error("press curve " + path + ":" + std::to_string(n) + ": too few columns");
    const double d = std::strtod(cells[col_d].c_str(), &e1), F = std::strtod(cells[col_f].c_str(), &e2);
    if (*e1 != '\0' || *e2 != '\0' || cells[col_d].empty() || cells[col_f].empty())
      throw std::runtime_error("press curve " + path + ":" + std::to_string(n) + ": not a number");
    out.push_back({d, F});
  }
  if (col_d < 0) throw std::runtime_error("press curve " + path + ": no header line");
  return out;
}

}  // namespace pliant::material_fit
