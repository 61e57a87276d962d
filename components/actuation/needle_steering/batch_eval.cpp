#include "actuation/needle_steering/batch_eval.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

namespace pliant::needle {
namespace {

bool fail(std::string* why, const std::string& msg) {
  if (why != nullptr) *why = msg;
  return false;
}

double uniform(std::mt19937_64& g, double lo, double hi) {
  const double u = static_cast<double>(g() >> 11) * 0x1.0p-53;  // [0, 1)
  return lo + (hi - lo) * u;
}

double quantile_sorted(const std::vector<double>& s, double p) {
  if (s.empty()) return 0.0;
  const double pos = p * static_cast<double>(s.size() - 1);
  const auto i = static_cast<std::size_t>(pos);
  const double f = pos - static_cast<double>(i);
  return i + 1 < s.size() ? s[i] * (1.0 - f) + s[i + 1] * f : s[i];
}

}  // namespace

bool BatchOptions::IsValid(std::string* why) const {
  if (num_targets < 0) return fail(why, "num_targets must be >= 0");
  if (!(medium_half_width > 0.0)) return fail(why, "medium_half_width must be > 0");
  if (!(medium_length > 0.0)) return fail(why, "medium_length must be > 0");
  if (!(slab_z_min >= 0.0 && slab_z_max > slab_z_min && slab_z_max <= medium_length))
    return fail(why, "slab_z_min, slab_z_max: need 0 <= slab_z_min < slab_z_max <= medium_length");
  if (!(std::isfinite(kappa) && kappa > 0.0)) return fail(why, "kappa must be finite and > 0");
  if (!(std::isfinite(kappa_true_scale) && kappa_true_scale > 0.0))
    return fail(why, "kappa_true_scale must be finite and > 0");
  if (!(std::isfinite(step_length) && step_length > 0.0))
    return fail(why, "step_length must be finite and > 0");
  if (!(tolerance > 0.0)) return fail(why, "tolerance must be > 0");
  if (!entry_state.allFinite() || !(std::cos(entry_state[4]) > 1e-6))
    return fail(why, "entry_state must be finite with |beta| < pi/2");
  std::string law_why;
  if (!law.IsValid(&law_why)) return fail(why, "law." + law_why);
  return true;
}

bool in_workspace(const Eigen::Vector3d& target, double kappa, double max_arc_length) {
  const double z = target.z();
  const double r = std::hypot(target.x(), target.y());
  if (!(z > 0.0)) return false;
  if (r < 1e-12) return z <= max_arc_length;
  const double radius = (r * r + z * z) / (2.0 * r);  // circle through 0 and target, tangent to z
  if (radius * kappa < 1.0) return false;
  const double swept = std::atan2(z, radius - r);  // in (0, pi)
  return radius * swept <= max_arc_length;
}

TargetResult run_target(const Eigen::Vector3d& target, const BatchOptions& o) {
  TargetResult res;
  res.target = target;
  const Eigen::Vector3d target_in_entry = pose(o.entry_state).inverse() * target;
  res.in_workspace = in_workspace(target_in_entry, o.kappa, o.law.max_arc_length);
  SteeringOptions law_options = o.law;
  if (o.stop_at_nearest_step) law_options.stop_lead = 0.5 * o.step_length;
  SteeringLaw law(law_options);
  law.reset(target);
  const double kappa_true = o.kappa * o.kappa_true_scale;
  const double dt = o.step_length / o.law.insertion_speed;  // s per control step
  // The arc-length limit stops the loop; the cap only guards against a zero u1.
  const int max_steps = static_cast<int>(std::ceil(o.law.max_arc_length / o.step_length)) + 2;
  State q = o.entry_state;
  double arc = 0.0;
  double min_err = (q.head<3>() - target).norm();
  for (int k = 0; k <= max_steps; ++k) {
    const Command c = law.step(q, o.kappa, arc);
    if (c.stop) {
      res.reason = c.reason;
      break;
    }
    if (c.saturated) ++res.saturated_steps;
    const double dl = c.u1 * dt;
    q = propagate(q, kappa_true, dl, c.u2 * dt);
    arc += dl;
    ++res.steps;
    min_err = std::min(min_err, (q.head<3>() - target).norm());
    const Eigen::Vector3d p = q.head<3>();
    if (!res.left_medium && (std::abs(p.x()) > o.medium_half_width ||
                             std::abs(p.y()) > o.medium_half_width || p.z() < 0.0 ||
                             p.z() > o.medium_length)) {
      res.left_medium = true;
    }
  }
  res.final_state = q;
  res.final_error = (q.head<3>() - target).norm();
  res.min_error = min_err;
  res.arc_length = arc;
  return res;
}

std::vector<Eigen::Vector3d> sample_targets(const BatchOptions& o) {
  std::mt19937_64 gen(o.seed);
  std::vector<Eigen::Vector3d> t;
  t.reserve(static_cast<std::size_t>(o.num_targets));
  for (int i = 0; i < o.num_targets; ++i) {
    const double x = uniform(gen, -o.medium_half_width, o.medium_half_width);
    const double y = uniform(gen, -o.medium_half_width, o.medium_half_width);
    const double z = uniform(gen, o.slab_z_min, o.slab_z_max);
    t.emplace_back(x, y, z);
  }
  return t;
}

ErrorStats error_stats(const std::vector<double>& errors, double tolerance) {
  ErrorStats s;
  s.count = static_cast<int>(errors.size());
  if (errors.empty()) return s;
  std::vector<double> sorted = errors;
  std::sort(sorted.begin(), sorted.end());
  double sum = 0.0;
  for (double e : sorted) {
    sum += e;
    if (e < tolerance) ++s.within_tolerance;
  }
  s.share_within = static_cast<double>(s.within_tolerance) / s.count;
  s.mean = sum / s.count;
  s.median = quantile_sorted(sorted, 0.5);
  s.p95 = quantile_sorted(sorted, 0.95);
  s.max = sorted.back();
  return s;
}

BatchResult run_batch(const BatchOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw std::invalid_argument("BatchOptions: " + why);
  BatchResult out;
  std::vector<double> in_err, out_err;
  for (const Eigen::Vector3d& t : sample_targets(o)) {
    TargetResult r = run_target(t, o);
    (r.in_workspace ? in_err : out_err).push_back(r.final_error);
    if (r.left_medium) ++out.left_medium;
    ++out.reason_counts[static_cast<int>(r.reason)];
    out.targets.push_back(r);
  }
  out.reachable = error_stats(in_err, o.tolerance);
  out.unreachable = error_stats(out_err, o.tolerance);
  return out;
}

}  // namespace pliant::needle
