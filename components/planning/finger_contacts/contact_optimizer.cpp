#include "planning/finger_contacts/contact_optimizer.hpp"

#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace pliant::finger_contacts {

namespace {
constexpr double kTwoPi = 2.0 * M_PI;
bool fail(std::string* why, const std::string& m) {
  if (why) *why = m;
  return false;
}
double wrap(double a) {
  a = std::fmod(a, kTwoPi);
  return a < 0 ? a + kTwoPi : a;
}

struct Evaluator {
  const NormalFunction& normal;
  Eigen::Vector2d w;
  const ContactOptions& o;
  long evaluations = 0;
  std::vector<Eigen::Vector2d> normals;

  // Objective with the tie-break; +inf when inadmissible or infeasible.
  double operator()(const std::vector<double>& th, ForceSolution* out = nullptr) {
    if (!admissible(th, o)) return std::numeric_limits<double>::infinity();
    normals.resize(th.size());
    for (std::size_t i = 0; i < th.size(); ++i) normals[i] = normal(th[i]);
    ++evaluations;
    ForceSolution s = min_norm_forces(normals, w);
    if (!s.feasible) return std::numeric_limits<double>::infinity();
    const double value = s.cost + o.spread_weight * w.squaredNorm() * largest_gap(th);
    if (out) *out = std::move(s);
    return value;
  }
};

ContactPlan finish(Evaluator& ev, const std::vector<double>& best, bool feasible, bool global) {
  ContactPlan p;
  p.wrench = ev.w;
  p.global = global;
  p.evaluations = ev.evaluations;
  p.feasible = feasible;
  if (!feasible) return p;
  ForceSolution s;
  ev(best, &s);
  std::vector<std::size_t> order(best.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return wrap(best[a]) < wrap(best[b]); });
  for (std::size_t i : order) {
    p.angles.push_back(wrap(best[i]));
    p.forces.push_back(std::max(0.0, s.forces[static_cast<Eigen::Index>(i)]));
    p.normals.push_back(ev.normal(best[i]));
  }
  p.cost = s.cost;
  p.evaluations = ev.evaluations;
  return p;
}

// Calls fn(angles) for every sorted tuple of grid angles theta_low + k step < theta_high.
template <class Fn>
void for_each_grid_tuple(const ContactOptions& o, double step, Fn&& fn) {
  const double span = o.theta_high - o.theta_low;
  const int m = std::max(1, static_cast<int>(std::floor(span / step - 1e-9)) + 1);
  const int n = o.fingers;
  std::vector<int> idx(n);
  std::vector<double> th(n);
  // Recursive enumeration of idx[0] < idx[1] < ... < idx[n-1] < m, with early pruning of the
  // min-separation constraint between neighbours in the sorted order.
  std::function<void(int)> rec = [&](int d) {
    if (d == n) {
      fn(th);
      return;
    }
    for (int k = d == 0 ? 0 : idx[d - 1] + 1; k < m; ++k) {
      th[d] = o.theta_low + k * step;
      if (d > 0 && th[d] - th[d - 1] < o.min_separation - 1e-12) continue;
      if (d > 0 && th[d] - th[d - 1] > o.max_separation + 1e-12) break;
      idx[d] = k;
      rec(d + 1);
    }
  };
  rec(0);
}
}  // namespace

bool ContactOptions::IsValid(std::string* why) const {
  if (fingers < 2 || fingers > 8) return fail(why, "fingers must be in 2..8");
  if (!(min_separation >= 0) || !(max_separation <= M_PI + 1e-12) || !(min_separation <= max_separation))
    return fail(why, "separations must satisfy 0 <= min_separation <= max_separation <= pi");
  if (!(theta_low >= -kTwoPi) || !(theta_high <= 2 * kTwoPi) || !(theta_high - theta_low > 0) ||
      !(theta_high - theta_low <= kTwoPi + 1e-12))
    return fail(why, "theta_low < theta_high, spanning at most 2 pi");
  if (!(grid_step > 0) || !(grid_step <= 0.5)) return fail(why, "grid_step must be in (0, 0.5] rad");
  if (starts < 1) return fail(why, "starts must be >= 1");
  if (!(refine_tolerance > 0) || !(refine_tolerance < grid_step)) return fail(why, "refine_tolerance must be in (0, grid_step)");
  if (!(spread_weight >= 0) || !(spread_weight < 1e-3)) return fail(why, "spread_weight must be in [0, 1e-3)");
  return true;
}

ForceSolution min_norm_forces(const std::vector<Eigen::Vector2d>& normals, const Eigen::Vector2d& w) {
  const int n = static_cast<int>(normals.size());
  if (n < 1 || n > 8) throw std::invalid_argument("min_norm_forces: needs 1..8 normals");
  if (!w.allFinite()) throw std::invalid_argument("min_norm_forces: w is not finite");
  ForceSolution best;
  best.forces = Eigen::VectorXd::Zero(n);
  best.cost = std::numeric_limits<double>::infinity();
  const double wn = w.norm();
  if (wn == 0.0) {
    best.cost = 0.0;
    best.feasible = true;
    return best;
  }
  const double tol = 1e-12 * wn;
  for (int mask = 1; mask < (1 << n); ++mask) {
    int idx[8], k = 0;
    for (int i = 0; i < n; ++i)
      if (mask & (1 << i)) idx[k++] = i;
    Eigen::Matrix<double, 8, 1> f = Eigen::Matrix<double, 8, 1>::Zero();
    if (k == 1) {
      const Eigen::Vector2d& a = normals[idx[0]];
      const double s = a.dot(w);
      if (s <= 0 || (w - s * a).norm() > 1e-9 * wn) continue;
      f[idx[0]] = s;
    } else {
      Eigen::Matrix2d G = Eigen::Matrix2d::Zero();
      for (int j = 0; j < k; ++j) G += normals[idx[j]] * normals[idx[j]].transpose();
      const double det = G.determinant();
      if (std::abs(det) < 1e-14 * G.squaredNorm()) continue;  // parallel normals
      const Eigen::Vector2d y = G.inverse() * w;
      bool ok = true;
      for (int j = 0; j < k && ok; ++j) {
        const double fj = normals[idx[j]].dot(y);
        if (fj < -tol) ok = false;
        f[idx[j]] = std::max(0.0, fj);
      }
      if (!ok) continue;
    }
    const double c = f.squaredNorm();
    if (c < best.cost) {
      best.cost = c;
      best.forces = f.head(n);
      best.feasible = true;
    }
  }
  if (!best.feasible) best.cost = std::numeric_limits<double>::infinity();
  return best;
}

double smallest_gap(std::vector<double> angles) {
  for (auto& a : angles) a = wrap(a);
  std::sort(angles.begin(), angles.end());
  double g = kTwoPi;
  for (std::size_t i = 0; i < angles.size(); ++i) {
    const double next = i + 1 < angles.size() ? angles[i + 1] : angles[0] + kTwoPi;
    g = std::min(g, next - angles[i]);
  }
  return g;
}

double largest_gap(std::vector<double> angles) {
  for (auto& a : angles) a = wrap(a);
  std::sort(angles.begin(), angles.end());
  double g = 0.0;
  for (std::size_t i = 0; i < angles.size(); ++i) {
    const double next = i + 1 < angles.size() ? angles[i + 1] : angles[0] + kTwoPi;
    g = std::max(g, next - angles[i]);
  }
  return g;
}

bool admissible(const std::vector<double>& angles, const ContactOptions& o) {
  const double eps = 1e-12;
  const bool full_circle = o.theta_high - o.theta_low >= kTwoPi - eps;  // any angle (wrapped)
  double sorted[8] = {};
  const std::size_t n = angles.size();
  if (n > 8) return false;
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(angles[i])) return false;
    if (!full_circle && (angles[i] < o.theta_low - eps || angles[i] > o.theta_high + eps)) return false;
    sorted[i] = wrap(angles[i]);
  }
  std::sort(sorted, sorted + n);
  // Gaps between circular neighbours (eq. 5.5 as read in README.md).
  for (std::size_t i = 0; i < n; ++i) {
    const double gap = i + 1 < n ? sorted[i + 1] - sorted[i] : sorted[0] + kTwoPi - sorted[i];
    if (gap < o.min_separation - eps || gap > o.max_separation + eps) return false;
  }
  return true;
}

ContactPlan brute_force_contacts(const NormalFunction& normal, const Eigen::Vector2d& w, const ContactOptions& o,
                                 double step) {
  std::string why;
  if (!o.IsValid(&why)) throw std::invalid_argument("ContactOptions: " + why);
  if (!w.allFinite()) throw std::invalid_argument("brute_force_contacts: w is not finite");
  if (!(step > 0)) throw std::invalid_argument("brute_force_contacts: step must be > 0");
  Evaluator ev{normal, w, o, 0, {}};
  double best = std::numeric_limits<double>::infinity();
  std::vector<double> arg;
  for_each_grid_tuple(o, step, [&](const std::vector<double>& th) {
    const double v = ev(th);
    if (v < best) {
      best = v;
      arg = th;
    }
  });
  return finish(ev, arg, std::isfinite(best), true);
}

ContactPlan optimise_contacts(const NormalFunction& normal, const Eigen::Vector2d& w, const ContactOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw std::invalid_argument("ContactOptions: " + why);
  if (!w.allFinite()) throw std::invalid_argument("optimise_contacts: w is not finite");
  Evaluator ev{normal, w, o, 0, {}};
  // Global stage: the best `starts` grid tuples (kept sorted by value).
  std::vector<std::pair<double, std::vector<double>>> top;
  for_each_grid_tuple(o, o.grid_step, [&](const std::vector<double>& th) {
    const double v = ev(th);
    if (!std::isfinite(v)) return;
    if (static_cast<int>(top.size()) < o.starts || v < top.back().first) {
      auto it = std::upper_bound(top.begin(), top.end(), v, [](double a, const auto& b) { return a < b.first; });
      top.insert(it, {v, th});
      if (static_cast<int>(top.size()) > o.starts) top.pop_back();
    }
  });
  if (top.empty()) return finish(ev, {}, false, true);
  // Local stage: pattern search from each start. Besides single fingers it moves pairs and
  // all fingers together, so that fingers held at a gap bound can slide along it.
  std::vector<std::vector<double>> moves;
  for (int i = 0; i < o.fingers; ++i) {
    std::vector<double> m(o.fingers, 0.0);
    m[i] = 1.0;
    moves.push_back(m);
    for (int j = i + 1; j < o.fingers; ++j) {
      std::vector<double> mp = m;
      mp[j] = 1.0;
      moves.push_back(mp);
    }
  }
  moves.emplace_back(o.fingers, 1.0);
  double best = std::numeric_limits<double>::infinity();
  std::vector<double> arg;
  for (auto& [v0, th0] : top) {
    std::vector<double> th = th0;
    double v = v0;
    for (double step = 0.5 * o.grid_step; step >= o.refine_tolerance; step *= 0.5) {
      bool improved = true;
      while (improved) {
        improved = false;
        for (const auto& move : moves)
          for (double dir : {1.0, -1.0}) {
            std::vector<double> t = th;
            for (int i = 0; i < o.fingers; ++i) t[i] += dir * step * move[i];
            const double vt = ev(t);
            if (vt < v) {
              v = vt;
              th = t;
              improved = true;
            }
          }
      }
    }
    if (v < best) {
      best = v;
      arg = th;
    }
  }
  return finish(ev, arg, true, true);
}

}  // namespace pliant::finger_contacts
