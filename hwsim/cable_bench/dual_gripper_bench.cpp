#include "hwsim/cable_bench/dual_gripper_bench.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

namespace pliant::hwsim {

bool DualGripperOptions::IsValid(std::string* why) const {
  auto fail = [&](std::string m) {
    if (why) *why = std::move(m);
    return false;
  };
  if (!cable.IsValid(why)) return false;
  if (!(max_linear_speed > 0.0)) return fail(fmt::format("max_linear_speed {} m/s must be > 0", max_linear_speed));
  if (!(max_angular_speed > 0.0)) return fail(fmt::format("max_angular_speed {} rad/s must be > 0", max_angular_speed));
  if (!(workspace_half_x > 0.0 && workspace_half_y > 0.0))
    return fail(fmt::format("workspace half sizes ({}, {}) m must be > 0", workspace_half_x, workspace_half_y));
  if (!(max_abs_theta > 0.0)) return fail(fmt::format("max_abs_theta {} rad must be > 0", max_abs_theta));
  if (!(command_timeout > 0.0)) return fail(fmt::format("command_timeout {} s must be > 0", command_timeout));
  for (const GripperPose* p : {&left_start, &right_start})
    if (std::abs(p->x) > workspace_half_x || std::abs(p->y) > workspace_half_y || std::abs(p->theta) > max_abs_theta)
      return fail(fmt::format("start pose ({}, {}, {}) is outside the workspace", p->x, p->y, p->theta));
  return true;
}

DualGripperBench::DualGripperBench(const DualGripperOptions& options)
    : options_(options), cable_([&] {
        std::string why;
        if (!options.IsValid(&why)) throw std::invalid_argument(why);
        return options.cable;
      }()) {
  const cable::SolveReport r = cable_.solve_from_scratch(options_.left_start, options_.right_start);
  if (!r.ok()) throw std::invalid_argument("no cable shape at the start poses: " + r.message);
}

void DualGripperBench::command(const GripperPose& l, const GripperPose& r, double t) {
  auto sane = [&](GripperPose p) {
    bool bad = false;
    for (double* v : {&p.x, &p.y, &p.theta})
      if (!std::isfinite(*v)) {
        *v = 0.0;
        bad = true;
      }
    if (bad) ++counters_.non_finite;
    return p;
  };
  cmd_l_ = sane(l);
  cmd_r_ = sane(r);
  command_time_ = t;
  has_command_ = true;
}

bool DualGripperBench::in_workspace(const GripperPose& p) const {
  return std::abs(p.x) <= options_.workspace_half_x && std::abs(p.y) <= options_.workspace_half_y &&
         std::abs(p.theta) <= options_.max_abs_theta;
}

GripperPose DualGripperBench::clip_workspace(const GripperPose& p, bool* clipped) const {
  GripperPose q{std::clamp(p.x, -options_.workspace_half_x, options_.workspace_half_x),
                std::clamp(p.y, -options_.workspace_half_y, options_.workspace_half_y),
                std::clamp(p.theta, -options_.max_abs_theta, options_.max_abs_theta)};
  *clipped = q.x != p.x || q.y != p.y || q.theta != p.theta;
  return q;
}

bool DualGripperBench::step(double t, double dt) {
  if (!(dt > 0.0)) throw std::invalid_argument(fmt::format("DualGripperBench::step: dt {} must be > 0", dt));
  ++counters_.steps;
  GripperPose vl{}, vr{};
  if (command_stale(t)) {
    ++counters_.stale_steps;
  } else {
    vl = cmd_l_;
    vr = cmd_r_;
  }
  bool vclip = false;
  auto limit = [&](GripperPose v) {
    const double vmax = options_.max_linear_speed, wmax = options_.max_angular_speed;
    GripperPose c{std::clamp(v.x, -vmax, vmax), std::clamp(v.y, -vmax, vmax), std::clamp(v.theta, -wmax, wmax)};
    if (c.x != v.x || c.y != v.y || c.theta != v.theta) vclip = true;
    return c;
  };
  vl = limit(vl);
  vr = limit(vr);
  if (vclip) ++counters_.clipped_velocity;
  const GripperPose l0 = cable_.left(), r0 = cable_.right();
  bool wl = false, wr = false;
  const GripperPose l1 = clip_workspace({l0.x + vl.x * dt, l0.y + vl.y * dt, l0.theta + vl.theta * dt}, &wl);
  const GripperPose r1 = clip_workspace({r0.x + vr.x * dt, r0.y + vr.y * dt, r0.theta + vr.theta * dt}, &wr);
  if (wl || wr) ++counters_.clipped_workspace;
  bool blocked = false;
  const bool moving = l1.x != l0.x || l1.y != l0.y || l1.theta != l0.theta || r1.x != r0.x || r1.y != r0.y ||
                      r1.theta != r0.theta;
  if (moving) {
    const cable::SolveReport rep = cable_.move_to(l1, r1, 1);
    if (!rep.ok()) {
      blocked = true;
      last_failure_ = rep.message;
      if (rep.status == cable::SolveStatus::kInfeasible)
        ++counters_.infeasible;
      else
        ++counters_.solve_failures;
    }
  }
  const GripperPose& l = cable_.left();
  const GripperPose& r = cable_.right();
  lv_ = {(l.x - l0.x) / dt, (l.y - l0.y) / dt, (l.theta - l0.theta) / dt};
  rv_ = {(r.x - r0.x) / dt, (r.y - r0.y) / dt, (r.theta - r0.theta) / dt};
  saturated_ = vclip || wl || wr || blocked;
  return saturated_;
}

namespace {
// The start shape targets are reached from; throws std::invalid_argument on bad options or
// when the start poses give no shape.
cable::PlanarCable start_shape(const DualGripperOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument(why);
  cable::PlanarCable start(options.cable);
  const cable::SolveReport r0 = start.solve_from_scratch(options.left_start, options.right_start);
  if (!r0.ok()) throw std::invalid_argument("no cable shape at the start poses: " + r0.message);
  return start;
}

// The checks shared by target_at and draw_target; empty string = reachable.
std::string reach(const DualGripperOptions& options, const cable::PlanarCable& start, CableTarget* t, int K,
                  int substeps) {
  auto inside = [&](const GripperPose& p) {
    return std::abs(p.x) <= options.workspace_half_x && std::abs(p.y) <= options.workspace_half_y &&
           std::abs(p.theta) <= options.max_abs_theta;
  };
  if (!inside(t->left) || !inside(t->right)) return "outside the workspace";
  cable::PlanarCable c = start;
  const cable::SolveReport rep = c.move_to(t->left, t->right, substeps);
  if (!rep.ok()) return rep.message;
  if (!rep.stable) return "unstable shape";
  c.sample(K, &t->centreline);
  t->energy = c.energy();
  return "";
}
}  // namespace

CableTarget DualGripperBench::target_at(const DualGripperOptions& options, const GripperPose& left,
                                        const GripperPose& right, int K, int substeps) {
  const cable::PlanarCable start = start_shape(options);
  CableTarget t;
  t.left = left;
  t.right = right;
  t.attempts = 1;
  const std::string why = reach(options, start, &t, K, substeps);
  if (!why.empty())
    throw std::invalid_argument(fmt::format("target poses left ({}, {}, {}) right ({}, {}, {}): {}", left.x, left.y,
                                            left.theta, right.x, right.y, right.theta, why));
  return t;
}

CableTarget DualGripperBench::draw_target(const DualGripperOptions& options, std::mt19937_64& rng,
                                          double translation_fraction, double rotation_rad, int K,
                                          const std::function<bool(const std::vector<Eigen::Vector2d>&)>& accept,
                                          int max_attempts, int substeps) {
  const cable::PlanarCable start = start_shape(options);
  const double dmax = translation_fraction * options.cable.length;
  std::uniform_real_distribution<double> ut(-dmax, dmax), ur(-rotation_rad, rotation_rad);
  std::string last = "no attempt";
  for (int attempt = 1; attempt <= max_attempts; ++attempt) {
    CableTarget t;
    t.left = {options.left_start.x + ut(rng), options.left_start.y + ut(rng), options.left_start.theta + ur(rng)};
    t.right = {options.right_start.x + ut(rng), options.right_start.y + ut(rng), options.right_start.theta + ur(rng)};
    t.attempts = attempt;
    last = reach(options, start, &t, K, substeps);
    if (!last.empty()) continue;
    if (accept && !accept(t.centreline)) {
      last = "rejected by the acceptance test (e.g. not inside the image)";
      continue;
    }
    return t;
  }
  throw std::runtime_error(fmt::format("no reachable target in {} draws (last: {})", max_attempts, last));
}

}  // namespace pliant::hwsim
