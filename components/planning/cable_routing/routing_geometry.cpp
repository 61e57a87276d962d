// The planner's rules without OMPL (routing_geometry.hpp; README.md).
#include "planning/cable_routing/routing_geometry.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace pliant::planning::routing {
namespace {

constexpr double kDeg = M_PI / 180.0;

bool finite(const Pose2& p) { return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.theta); }

std::string pin_name(const Wrap& w) { return fmt::format("pin {} {}", w.pin + 1, w.side > 0 ? "ccw" : "cw"); }


/// The fixed part of the cable: F -> tangents/arcs -> arrival on the last contact.
struct Chain {
  bool ok = false;
  std::string why;
  Vec2 anchor = Vec2::Zero();  // centre of the last contact, or F
  double rho = 0.0;            // its signed radius (0: F)
  int side = 0;                // its side (0: F)
  double phi_in = 0.0;         // arrival direction at the last contact
  double length_before = 0.0;  // F to the arrival on the last contact
};

Chain fixed_chain(const Vec2& f, const std::vector<Pin>& pins, const std::vector<Wrap>& made) {
  Chain c;
  c.anchor = f;
  Vec2 prev = f;
  double prev_rho = 0.0, prev_phi = 0.0;
  for (std::size_t j = 0; j < made.size(); ++j) {
    const Pin& p = pins[made[j].pin];
    const double rho = made[j].side * p.radius;
    double phi = 0.0;
    if (!tangent_direction(prev, prev_rho, p.center, rho, &phi)) {
      c.why = j == 0 ? fmt::format("F is inside {}", pin_name(made[0]))
                     : fmt::format("{} and {} overlap", pin_name(made[j - 1]), pin_name(made[j]));
      return c;
    }
    if (j > 0) {
      const double psi = wrap_2pi(made[j - 1].side * (phi - prev_phi));
      c.length_before += std::abs(prev_rho) * psi;
    }
    const Vec2 from = prev - prev_rho * normal(phi), to = p.center - rho * normal(phi);
    c.length_before += (to - from).norm();
    prev = p.center;
    prev_rho = rho;
    prev_phi = phi;
    c.side = made[j].side;
  }
  c.anchor = prev;
  c.rho = prev_rho;
  c.phi_in = prev_phi;
  c.ok = true;
  return c;
}

}  // namespace

// ---- options, scene ------------------------------------------------------------------------

bool PlannerOptions::IsValid(std::string* why) const {
  auto fail = [&](std::string m) {
    if (why) *why = std::move(m);
    return false;
  };
  auto pos = [](double v) { return std::isfinite(v) && v > 0.0; };
  auto nonneg = [](double v) { return std::isfinite(v) && v >= 0.0; };
  if (!pos(time_budget)) return fail(fmt::format("time_budget {} s must be > 0", time_budget));
  if (!gripper.IsValid(why)) return false;
  if (!nonneg(clearance)) return fail(fmt::format("clearance {} m must be >= 0", clearance));
  if (!nonneg(cable_radius)) return fail(fmt::format("cable_radius {} m must be >= 0", cable_radius));
  if (!nonneg(cable_clearance)) return fail(fmt::format("cable_clearance {} m must be >= 0", cable_clearance));
  if (!pos(workspace_x) || !pos(workspace_y)) return fail(fmt::format("workspace {} x {} m must be > 0", workspace_x, workspace_y));
  if (!pos(cable_length_estimate)) return fail(fmt::format("cable_length_estimate {} m must be > 0", cable_length_estimate));
  if (!nonneg(f_reserve) || f_reserve >= cable_length_estimate)
    return fail(fmt::format("f_reserve {} m must be in [0, cable_length_estimate {})", f_reserve, cable_length_estimate));
  if (!nonneg(slack)) return fail(fmt::format("slack {} m must be >= 0", slack));
  if (!(min_wrap >= 0.0 && min_wrap < max_wrap && max_wrap < 2.0 * M_PI))
    return fail(fmt::format("wrap band [{}, {}] rad must satisfy 0 <= min < max < 2 pi", min_wrap, max_wrap));
  if (!(max_misalignment > 0.0 && max_misalignment <= M_PI)) return fail(fmt::format("max_misalignment {} rad not in (0, pi]", max_misalignment));
  if (!(max_abs_theta > 0.0 && max_abs_theta <= M_PI)) return fail(fmt::format("max_abs_theta {} rad not in (0, pi]", max_abs_theta));
  if (!(approach_angle > 0.0 && approach_angle < M_PI / 2)) return fail(fmt::format("approach_angle {} rad not in (0, pi/2)", approach_angle));
  if (!pos(pull_distance)) return fail(fmt::format("pull_distance {} m must be > 0", pull_distance));
  if (!pos(path_step) || !pos(path_angle_step)) return fail("path_step and path_angle_step must be > 0");
  if (!pos(check_resolution)) return fail(fmt::format("check_resolution {} m must be > 0", check_resolution));
  return true;
}

std::vector<Pin> PlannerOptions::inflate(const std::vector<Pin>& pins) const {
  std::vector<Pin> out = pins;
  for (auto& p : out) p.radius += cable_radius;
  return out;
}

bool Scene::IsValid(std::string* why) const {
  auto fail = [&](std::string m) {
    if (why) *why = std::move(m);
    return false;
  };
  if (!finite(f) || !finite(m)) return fail("gripper poses must be finite");
  if (!(std::isfinite(active_length) && active_length > 0.0)) return fail(fmt::format("active length {} m must be > 0", active_length));
  for (std::size_t i = 0; i < pins.size(); ++i)
    if (!pins[i].center.allFinite() || !(pins[i].radius > 0.0 && std::isfinite(pins[i].radius)))
      return fail(fmt::format("pin {}: centre ({}, {}) radius {} is not a finite disc", i + 1, pins[i].center.x(),
                              pins[i].center.y(), pins[i].radius));
  return true;
}

// ---- validity --------------------------------------------------------------------------------

const char* to_string(StateValidity v) {
  switch (v) {
    case StateValidity::kValid: return "valid";
    case StateValidity::kOutsideWorkspace: return "outside the workspace";
    case StateValidity::kFootprintOnPin: return "gripper M on a pin";
    case StateValidity::kFootprintOnF: return "gripper M on gripper F";
    case StateValidity::kCableTooShort: return "cable too short";
    case StateValidity::kContactLost: return "contact lost";
    case StateValidity::kCableOnOtherPin: return "cable on another pin";
    case StateValidity::kMisaligned: return "gripper misaligned with the cable";
    case StateValidity::kNoCable: return "no taut cable";
  }
  return "?";
}

StateChecker::StateChecker(const Scene& scene, const PlannerOptions& options, std::vector<Wrap> made, double active_length,
                           bool f_closed, int ignore_pin)
    : scene_(&scene), o_(&options), inflated_(options.inflate(scene.pins)), made_(std::move(made)),
      length_limit_(f_closed ? active_length : options.max_active_length()), ignore_pin_(ignore_pin) {
  f_box_ = footprint_corners(options.gripper, scene.f, /*mirrored=*/true);
}

TautCable StateChecker::cable(const Pose2& m) const { return taut_cable(scene_->f.p(), inflated_, made_, m.p()); }

StateValidity StateChecker::check(const Pose2& m, std::string* why) const {
  auto fail = [&](StateValidity v, const std::string& m) {
    if (why) *why = m;
    return v;
  };
  if (!finite(m)) return fail(StateValidity::kOutsideWorkspace, "non-finite pose");
  if (std::abs(m.x) > o_->workspace_x || std::abs(m.y) > o_->workspace_y)
    return fail(StateValidity::kOutsideWorkspace, fmt::format("M ({:.3f}, {:.3f}) outside |x| <= {}, |y| <= {}", m.x, m.y,
                                                              o_->workspace_x, o_->workspace_y));
  if (std::abs(wrap_pi(m.theta)) > o_->max_abs_theta)
    return fail(StateValidity::kOutsideWorkspace, fmt::format("M's theta {:.1f} deg beyond the wrist's +-{:.1f} deg",
                                                              wrap_pi(m.theta) / kDeg, o_->max_abs_theta / kDeg));
  const auto box = footprint_corners(o_->gripper, m);
  for (std::size_t i = 0; i < scene_->pins.size(); ++i) {
    const double d = polygon_disc_distance(box, scene_->pins[i].center, scene_->pins[i].radius);
    if (d < o_->clearance)
      return fail(StateValidity::kFootprintOnPin, fmt::format("M's footprint {:.1f} mm from pin {} (clearance {:.1f} mm)", d * 1e3,
                                                              i + 1, o_->clearance * 1e3));
  }
  const double df = polygon_distance(box, f_box_);
  if (df < o_->clearance)
    return fail(StateValidity::kFootprintOnF, fmt::format("M's footprint {:.1f} mm from F's", df * 1e3));
  const TautCable c = cable(m);
  if (!c.ok) return fail(StateValidity::kNoCable, c.why);
  if (c.length > length_limit_ + 1e-4)
    return fail(StateValidity::kCableTooShort,
                fmt::format("the taut cable needs {:.3f} m, {:.3f} m available", c.length, length_limit_));
  for (std::size_t j = 0; j < made_.size(); ++j)
    if (c.wrap[j] < o_->min_wrap || c.wrap[j] > o_->max_wrap)
      return fail(StateValidity::kContactLost, fmt::format("contact on {}: wrap {:.1f} deg outside [{:.1f}, {:.1f}]",
                                                           pin_name(made_[j]), c.wrap[j] / kDeg, o_->min_wrap / kDeg,
                                                           o_->max_wrap / kDeg));
  const int own = made_.empty() ? -1 : made_.back().pin;
  for (std::size_t i = 0; i < inflated_.size(); ++i) {
    if (static_cast<int>(i) == own || static_cast<int>(i) == ignore_pin_) continue;
    const double d = point_segment_distance(inflated_[i].center, c.free_start, m.p()) - inflated_[i].radius;
    if (d < o_->cable_clearance)
      return fail(StateValidity::kCableOnOtherPin, fmt::format("the free cable passes {:.1f} mm from pin {}", d * 1e3, i + 1));
  }
  if (c.free_length > 1e-6 && std::abs(wrap_pi(m.theta - c.free_phi)) > o_->max_misalignment)
    return fail(StateValidity::kMisaligned, fmt::format("theta {:.1f} deg, cable tangent {:.1f} deg", m.theta / kDeg,
                                                        c.free_phi / kDeg));
  return StateValidity::kValid;
}

// ---- motion status ---------------------------------------------------------------------------

const char* to_string(MoveStatus s) {
  switch (s) {
    case MoveStatus::kOk: return "ok";
    case MoveStatus::kInvalidStart: return "invalid start";
    case MoveStatus::kInvalidGoal: return "invalid goal";
    case MoveStatus::kTimeout: return "timeout";
  }
  return "?";
}

// ---- plan ------------------------------------------------------------------------------------------

const char* to_string(PrimitiveKind k) {
  switch (k) {
    case PrimitiveKind::kMove: return "move";
    case PrimitiveKind::kHoldRotate: return "hold_rotate";
    case PrimitiveKind::kReleasePull: return "release_pull";
  }
  return "?";
}

const char* to_string(PlanStatus s) {
  switch (s) {
    case PlanStatus::kOk: return "ok";
    case PlanStatus::kInfeasible: return "infeasible";
    case PlanStatus::kTimeout: return "timeout";
  }
  return "?";
}

namespace {

std::vector<Wrap> task_wraps(const RoutingTask& task, int n) {
  std::vector<Wrap> w;
  for (int i = 0; i < n; ++i) w.push_back({task.contacts[i].pin - 1, task.contacts[i].side});
  return w;
}

/// Free length the gripper needs between the cable's departure from a pin and M so that its
/// footprint clears the pin: back + clearance (+ the inflation), a conservative bound.
double min_free_length(const PlannerOptions& o) { return o.gripper.back + o.clearance + 0.5 * o.gripper.width; }

struct Rotations {
  std::vector<Pose2> reach, wrap;
  double length_at_contact = 0.0;
};

/// The reach and wrap rotations of contact (pin b, side s, wrap psi) from `chain` at working
/// length lw (the taut length kept constant), sampled so that M moves <= step between poses.
bool rotations(const Chain& chain, const Pin& pin, int s, double psi, double delta, double lw, double step,
               double astep, Rotations* out, std::string* why) {
  const double rho_b = s * pin.radius;
  double phi_c = 0.0;
  if (!tangent_direction(chain.anchor, chain.rho, pin.center, rho_b, &phi_c)) {
    *why = "the pin overlaps the cable's anchor";
    return false;
  }
  const double psi_a_c = chain.side == 0 ? 0.0 : wrap_2pi(chain.side * (phi_c - chain.phi_in));
  auto anchor_pose = [&](double phi, double* free) {
    const double psi_a = chain.side == 0 ? 0.0 : psi_a_c + chain.side * (phi - phi_c);
    const Vec2 pa = chain.anchor - chain.rho * normal(phi);
    *free = lw - chain.length_before - std::abs(chain.rho) * psi_a;
    const Vec2 m = pa + *free * unit(phi);
    return Pose2{m.x(), m.y(), wrap_pi(phi)};
  };
  const Vec2 tb = pin.center - rho_b * normal(phi_c);
  const Vec2 pa_c = chain.anchor - chain.rho * normal(phi_c);
  const double lambda = (tb - pa_c).dot(unit(phi_c));
  const double at_contact = chain.length_before + std::abs(chain.rho) * psi_a_c + lambda;
  if (lw - at_contact - pin.radius * psi <= 0.0) {
    *why = fmt::format("working length {:.3f} m leaves no free cable after the wrap", lw);
    return false;
  }
  out->reach.clear();
  out->wrap.clear();
  out->length_at_contact = at_contact;
  // Reach: phi from phi_c - s delta to phi_c.
  double free = 0.0;
  anchor_pose(phi_c, &free);
  const double dphi_r = std::min(astep, step / std::max(free, 1e-3));
  const int nr = std::max(2, static_cast<int>(std::ceil(delta / dphi_r)));
  for (int i = 0; i <= nr; ++i) out->reach.push_back(anchor_pose(phi_c - s * delta * (1.0 - static_cast<double>(i) / nr), &free));
  // Wrap: psi from 0 to psi about the pin.
  const double free0 = lw - at_contact;
  const double dphi_w = std::min(astep, step / std::max(free0, 1e-3));
  const int nw = std::max(2, static_cast<int>(std::ceil(psi / dphi_w)));
  for (int i = 0; i <= nw; ++i) {
    const double q = psi * i / nw, phi = phi_c + s * q;
    const Vec2 pb = pin.center - rho_b * normal(phi);
    const Vec2 m = pb + (free0 - pin.radius * q) * unit(phi);
    out->wrap.push_back({m.x(), m.y(), wrap_pi(phi)});
  }
  return true;
}

bool all_valid(const StateChecker& c, const std::vector<Pose2>& poses, std::string* why) {
  for (const auto& p : poses)
    if (c.check(p, why) != StateValidity::kValid) return false;
  return true;
}

std::vector<Pose2> pull_path(const Pose2& from, double d, double step) {
  std::vector<Pose2> out;
  const int n = std::max(1, static_cast<int>(std::ceil(d / step)));
  for (int i = 0; i <= n; ++i) {
    const double t = d * i / n;
    out.push_back({from.x + t * std::cos(from.theta), from.y + t * std::sin(from.theta), from.theta});
  }
  return out;
}

/// Which of M's positions the move can reach from its start (seed Fig. 6.8's pre-contact
/// position planning, its topology only): a flood fill over a grid of the workspace (cells of
/// `cell` m, 8-connected) whose cells are free when some theta of M (the cable's tangent there,
/// +-0.4, +-0.8 rad) passes `checker`. It answers "is the pre-contact pose in the start's
/// connected component of free space?" before OMPL is asked: with F holding, the free cable is
/// a straight segment anchored at F (or the last contact); a pin between the start and the
/// pre-contact pose, as seen from the anchor, splits that space (M would have to swing the
/// cable across the pin, or pass between the pin and the anchor where the footprints do not
/// fit), and no time budget helps. An over-approximation of what OMPL can connect (theta is
/// not kept continuous between cells), so it only refuses what OMPL could not do either, up to
/// passages narrower than a cell. Cells are checked lazily, as the fill reaches them.
class Reachability {
 public:
  Reachability(const StateChecker& checker, const PlannerOptions& o, double cell = 0.008)
      : checker_(&checker), cell_(cell), wx_(o.workspace_x), wy_(o.workspace_y) {
    nx_ = static_cast<int>(std::floor(2.0 * wx_ / cell_)) + 1;
    ny_ = static_cast<int>(std::floor(2.0 * wy_ / cell_)) + 1;
  }
  /// True if a valid cell within `near` m of `goal` is reached from the valid cells within
  /// kStartExemption of `start`.
  bool reaches(const Pose2& start, const Pose2& goal, double near = 0.008) {
    if (straight(start, goal)) return true;
    if (!filled_) fill(start);
    bool hit = false;
    for_cells_near(goal.p(), near, [&](int i) { hit = hit || state_[static_cast<std::size_t>(i)] == kReached; });
    return hit;
  }
  int checked() const { return checked_; }

  /// The straight segment start -> goal (theta interpolated, every 4 mm) is valid (a start
  /// within kStartExemption of start is exempt, as in plan_move): reachable without a fill.
  bool straight(const Pose2& start, const Pose2& goal) const {
    const double d = std::hypot(goal.x - start.x, goal.y - start.y), dth = wrap_pi(goal.theta - start.theta);
    const int n = std::max(1, static_cast<int>(std::ceil(std::max(d / cell_, std::abs(dth) / 0.1))));
    for (int i = 0; i <= n; ++i) {
      const double t = static_cast<double>(i) / n;
      const Pose2 q{start.x + t * (goal.x - start.x), start.y + t * (goal.y - start.y), wrap_pi(start.theta + t * dth)};
      if (t * d > kStartExemption && !checker_->valid(q)) return false;
    }
    return true;
  }

 private:
  enum : char { kUnknown = 0, kBlocked = 1, kFree = 2, kReached = 3 };
  Vec2 centre(int ix, int iy) const { return {-wx_ + ix * cell_, -wy_ + iy * cell_}; }
  template <class F>
  void for_cells_near(const Vec2& p, double r, F&& f) {
    const int x0 = std::max(0, static_cast<int>(std::floor((p.x() - r + wx_) / cell_)));
    const int x1 = std::min(nx_ - 1, static_cast<int>(std::ceil((p.x() + r + wx_) / cell_)));
    const int y0 = std::max(0, static_cast<int>(std::floor((p.y() - r + wy_) / cell_)));
    const int y1 = std::min(ny_ - 1, static_cast<int>(std::ceil((p.y() + r + wy_) / cell_)));
    for (int iy = y0; iy <= y1; ++iy)
      for (int ix = x0; ix <= x1; ++ix)
        if ((centre(ix, iy) - p).norm() <= r) f(iy * nx_ + ix);
  }
  bool free_cell(int i) {
    char& st = state_[static_cast<std::size_t>(i)];
    if (st == kUnknown) {
      ++checked_;
      const Vec2 c = centre(i % nx_, i / nx_);
      const TautCable tc = checker_->cable({c.x(), c.y(), 0.0});
      bool ok = false;
      if (tc.ok)
        for (double d : {0.0, 0.4, -0.4, 0.8, -0.8})
          if ((ok = checker_->valid({c.x(), c.y(), wrap_pi(tc.free_phi + d)}))) break;
      st = ok ? kFree : kBlocked;
    }
    return st != kBlocked;
  }
  void fill(const Pose2& start) {
    filled_ = true;
    state_.assign(static_cast<std::size_t>(nx_) * static_cast<std::size_t>(ny_), kUnknown);
    std::vector<int> queue;
    for_cells_near(start.p(), kStartExemption, [&](int i) {
      if (free_cell(i) && state_[static_cast<std::size_t>(i)] != kReached) {
        state_[static_cast<std::size_t>(i)] = kReached;
        queue.push_back(i);
      }
    });
    for (std::size_t q = 0; q < queue.size(); ++q) {
      const int ix = queue[q] % nx_, iy = queue[q] / nx_;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int jx = ix + dx, jy = iy + dy;
          if ((dx == 0 && dy == 0) || jx < 0 || jy < 0 || jx >= nx_ || jy >= ny_) continue;
          const int j = jy * nx_ + jx;
          if (state_[static_cast<std::size_t>(j)] == kReached || !free_cell(j)) continue;
          state_[static_cast<std::size_t>(j)] = kReached;
          queue.push_back(j);
        }
    }
  }
  const StateChecker* checker_;
  double cell_, wx_, wy_;
  int nx_ = 0, ny_ = 0, checked_ = 0;
  bool filled_ = false;
  std::vector<char> state_;
};

}  // namespace

namespace {
RoutingPlanResult plan_impl(const Scene& scene, const RoutingTask& task, int first_contact, const PlannerOptions& o,
                            const MovePlanner& move);

std::string static_checks(const Scene& scene, const RoutingTask& task, int first_contact, const PlannerOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) return "planner options: " + why;
  if (!scene.IsValid(&why)) return "scene: " + why;
  const int n_pins = static_cast<int>(scene.pins.size());
  if (!task.IsValid(n_pins, &why)) return "task: " + why;
  const int n = static_cast<int>(task.contacts.size());
  if (first_contact < 0 || first_contact >= n) return fmt::format("first contact {} is not one of the task's {}", first_contact + 1, n);
  const auto pins = o.inflate(scene.pins);
  for (int i = 0; i < n_pins; ++i)
    for (int j = i + 1; j < n_pins; ++j) {
      const double gap = (pins[i].center - pins[j].center).norm() - pins[i].radius - pins[j].radius;  // inflated: the cable's diameter fits
      if (gap < 0.0)
        return fmt::format("pins {} and {} are {:.1f} mm apart: too close for the cable (diameter {:.1f} mm) to pass between", i + 1,
                           j + 1, ((pins[i].center - pins[j].center).norm() - scene.pins[i].radius - scene.pins[j].radius) * 1e3,
                           2e3 * o.cable_radius);
    }
  const auto all = task_wraps(task, n);
  const double lmax = o.max_active_length();
  if (first_contact == 0) {
    // F holds the cable: its straight start segment cannot be swung across pin 1 (M would have
    // to pass closer to F than the pin, through F's footprint). The pin must lie on the side the
    // contact needs, or beyond M.
    const Pin& p = pins[task.contacts[0].pin - 1];
    const Vec2 fm = scene.m.p() - scene.f.p(), fc = p.center - scene.f.p();
    const double along = fc.dot(fm) / std::max(fm.norm(), 1e-9);
    const int side = fm.x() * fc.y() - fm.y() * fc.x() > 0.0 ? +1 : -1;
    if (along > 0.0 && along < fm.norm() && side != task.contacts[0].side)
      return fmt::format("contact 1 (pin {} {}): the cable from F to M passes pin {} on its {} side; with F holding it, "
                         "it cannot be swung across the pin",
                         task.contacts[0].pin, task.contacts[0].side > 0 ? "ccw" : "cw", task.contacts[0].pin,
                         side > 0 ? "ccw" : "cw");
  }
  for (int k = first_contact; k < n; ++k) {
    const auto& c = task.contacts[k];
    const std::string name = fmt::format("contact {} (pin {} {} {:.0f} deg)", k + 1, c.pin, c.side > 0 ? "ccw" : "cw", c.wrap / kDeg);
    if (c.wrap > o.max_wrap)
      return fmt::format("{}: wrap above {:.0f} deg (max_wrap: a fuller wrap is indistinguishable from a lost contact)", name,
                         o.max_wrap / kDeg);
    const std::vector<Wrap> upto(all.begin(), all.begin() + k + 1);
    const Chain ch = fixed_chain(scene.f.p(), pins, upto);
    if (!ch.ok) return fmt::format("{}: {}", name, ch.why);
    const Pin& p = pins[c.pin - 1];
    const double need = ch.length_before + p.radius * c.wrap + min_free_length(o);
    if (need > lmax)
      return fmt::format("{}: the nominal configuration needs {:.3f} m of cable from F, the cable allows {:.3f} m "
                         "(cable_length_estimate {:.3f} - f_reserve {:.3f}): the pins are too far apart for the cable",
                         name, need, lmax, o.cable_length_estimate, o.f_reserve);
    const double phi_out = ch.phi_in + c.side * c.wrap;
    const Vec2 dep = p.center - c.side * p.radius * normal(phi_out);
    const Vec2 mmin = dep + min_free_length(o) * unit(phi_out);
    if (std::abs(mmin.x()) > o.workspace_x || std::abs(mmin.y()) > o.workspace_y)
      return fmt::format("{}: after this wrap the cable leaves the pin towards ({:.3f}, {:.3f}), outside the workspace "
                         "|x| <= {}, |y| <= {}: M cannot hold it there",
                         name, mmin.x(), mmin.y(), o.workspace_x, o.workspace_y);
  }
  return "";
}
}  // namespace
std::string check_nominal(const Scene& scene, const RoutingTask& task, int first_contact, const PlannerOptions& o) {
  if (std::string why = static_checks(scene, task, first_contact, o); !why.empty()) return why;
  const RoutingPlanResult r = plan_impl(scene, task, first_contact, o, MovePlanner{});
  return r.status == PlanStatus::kOk ? "" : r.reason;
}

RoutingPlanResult search_routing(const Scene& scene, const RoutingTask& task, int first_contact, const PlannerOptions& o,
                                 const MovePlanner& move) {
  if (std::string why = static_checks(scene, task, first_contact, o); !why.empty()) {
    RoutingPlanResult r;
    r.first_contact = first_contact;
    for (const auto& c : task.contacts) r.acmi_nominal.push_back(acmi(true, c.wrap));
    r.status = PlanStatus::kInfeasible;
    r.reason = why;
    return r;
  }
  return plan_impl(scene, task, first_contact, o, move);
}

namespace {
RoutingPlanResult plan_impl(const Scene& scene, const RoutingTask& task, int first_contact, const PlannerOptions& o,
                            const MovePlanner& move) {
  const bool with_planner = static_cast<bool>(move);
  RoutingPlanResult r;
  r.first_contact = first_contact;
  for (const auto& c : task.contacts) r.acmi_nominal.push_back(acmi(true, c.wrap));
  const int n = static_cast<int>(task.contacts.size());
  const auto pins = o.inflate(scene.pins);
  std::vector<Wrap> made = task_wraps(task, first_contact);
  double la = scene.active_length;
  Pose2 cur = scene.m;
  const double lmax = o.max_active_length();
  std::vector<Primitive> prims;
  for (int k = first_contact; k < n; ++k) {
    const auto& c = task.contacts[k];
    const Wrap target{c.pin - 1, c.side};
    const std::string name = fmt::format("contact {} ({})", k + 1, pin_name(target));
    const Chain ch = fixed_chain(scene.f.p(), pins, made);
    if (!ch.ok) {
      r.reason = fmt::format("{}: {}", name, ch.why);
      return r;
    }
    // Working lengths to try: the current active length less the slack, then shorter (a looser
    // reach, e.g. to stay in the workspace or to swing the cable short of a pin), then longer
    // (cable let out through F during the move).
    std::vector<double> lws;
    const double l0 = la - o.slack;
    lws.push_back(l0);
    for (double l = l0 - 0.01; l > 0.0; l -= 0.01) lws.push_back(l);
    for (double l = l0 + 0.01; l <= lmax - o.slack + 1e-9; l += 0.01) lws.push_back(l);
    Rotations rot;
    bool found = false;
    std::string last_why;  // why the preferred working length (the first tried) fails
    auto reject = [&last_why](const std::string& why) {
      if (last_why.empty()) last_why = why;
    };
    std::vector<Pose2> pull;
    double pull_d = 0.0;
    double lw_found = 0.0;
    std::vector<double> failed;  // working lengths whose move OMPL did not find
    double budget_left = o.time_budget, ompl_ms = 0.0;
    bool feed = false;
    MoveResult mv;
    std::string move_why;
    MoveStatus move_status = MoveStatus::kTimeout;
    // The move's free space, F closed (the active length) or F open (the cable let out).
    const StateChecker closed_ck(scene, o, made, la, true), open_ck(scene, o, made, lmax, false);
    Reachability reach_closed(closed_ck, o), reach_open(open_ck, o);
    std::string unreachable_why;
    int unreachable = 0;
    constexpr int kMaxUnreachable = 4;
    for (double frac : {1.0, 0.6, 0.3}) {
      for (double lw : lws) {
        std::string why;
        if (!rotations(ch, pins[target.pin], c.side, c.wrap, frac * o.approach_angle, lw, o.check_resolution, o.path_angle_step,
                       &rot, &why)) {
          reject(why);
          continue;
        }
        const double active = std::max(la, lw + o.slack);  // more: let out during the move
        StateChecker reach(scene, o, made, active, true, target.pin);
        auto with = made;
        with.push_back(target);
        StateChecker wrap(scene, o, with, active, true);
        if (!all_valid(reach, rot.reach, &why)) {
          reject("reach rotation: " + why);
          continue;
        }
        // The pre-contact pose (the move's goal) must not touch the pin yet.
        if (StateChecker(scene, o, made, active, true).check(rot.reach.front(), &why) != StateValidity::kValid) {
          reject("pre-contact pose: " + why);
          continue;
        }
        // The wrap's first poses (psi below min_wrap: the contact is still forming) are held
        // to the reach's rules, the rest to those of a made contact.
        bool wrap_ok = true;
        for (std::size_t i = 0; i < rot.wrap.size() && wrap_ok; ++i) {
          const double q = c.wrap * static_cast<double>(i) / static_cast<double>(rot.wrap.size() - 1);
          wrap_ok = (q <= o.min_wrap + kDeg ? reach : wrap).check(rot.wrap[i], &why) == StateValidity::kValid;
        }
        if (!wrap_ok) {
          reject("wrap rotation: " + why);
          continue;
        }
        // Post-contact pull: along the exit tangent. It first takes up the slack the rotations
        // left (the active length less the working length: with F open, cable slides out
        // through F only once the cable is taut), then pulls pull_distance more; shortened (to
        // the slack + 5 mm, then to 5 mm) if something is in the way.
        StateChecker open_after(scene, o, with, lmax, false);
        const double slack_now = std::max(0.0, std::max(la, lw + o.slack) - lw);
        pull.clear();
        std::vector<double> pulls;
        for (double d = slack_now + o.pull_distance; d >= slack_now + 0.005 - 1e-12; d -= 0.005) pulls.push_back(d);
        for (double d = std::min(o.pull_distance, slack_now); d >= 0.005 - 1e-12; d *= 0.5) pulls.push_back(d);
        for (double d : pulls) {
          pull_d = d;
          pull = pull_path(rot.wrap.back(), pull_d, o.path_step);
          if (all_valid(open_after, pull, &why)) break;
          pull.clear();
        }
        if (pull.empty()) {
          reject("no room for the pull after the wrap: " + why);
          continue;
        }
        // Pre-contact position planning (geometry only: the straight line, unchecked). F
        // holds, unless the working length needs more cable than is between the grippers:
        // then F is open during the move and the cable slides through it (f_closed false).
        // A move OMPL cannot find sends the search on to a working length >= 4 cm away, within
        // what is left of the contact's budget (each try gets 35 % of what is left, >= 0.1 s).
        if (std::any_of(failed.begin(), failed.end(), [lw](double f) { return std::abs(f - lw) < 0.04; })) continue;
        feed = lw + o.slack > la + 1e-9;
        StateChecker move_checker(scene, o, made, feed ? lmax : la, !feed);
        if (feed) {
          // A move that lets cable out ends `slack` beyond the pre-contact pose along the cable
          // (below): without room for that pose the reach would start with the cable exactly
          // taut and F clamped, and any model error stretches it (random seed 10, contact 2: the
          // pre-contact pose 1 mm inside the workspace's edge, the bench's solve failed 38 times,
          // the reach stalled). Another working length.
          const Pose2 g = rot.reach.front();
          const TautCable tg = move_checker.cable(g);
          std::string out_why = "no taut cable there";
          if (!tg.ok || move_checker.check({g.x + o.slack * std::cos(tg.free_phi), g.y + o.slack * std::sin(tg.free_phi), g.theta},
                                           &out_why) != StateValidity::kValid) {
            reject(fmt::format("no room to let out the slack beyond the pre-contact pose ({:.3f}, {:.3f}): {}", g.x, g.y, out_why));
            continue;
          }
        }
        if (!(feed ? reach_open : reach_closed).reaches(cur, rot.reach.front())) {
          const Pose2 g = rot.reach.front();
          const std::string why = fmt::format(
              "the pre-contact pose ({:.3f}, {:.3f}) is not reachable from M at ({:.3f}, {:.3f}) with F {}: every "
              "motion between them swings the cable held {} across a pin or puts M on one",
              g.x, g.y, cur.x, cur.y, feed ? "open" : "closed", made.empty() ? "by F" : "on " + pin_name(made.back()));
          if (unreachable_why.empty()) unreachable_why = why;
          reject(why);
          // Working lengths differ little in where the pre-contact pose is: after a few
          // unreachable ones the contact is given up (the search's cost is in the rotations'
          // checks, ~120 combinations).
          if (++unreachable >= kMaxUnreachable) break;
          continue;
        }
        if (with_planner) {
          PlannerOptions oo = o;
          oo.time_budget = std::min(budget_left, std::max(0.1, 0.35 * budget_left));
          mv = move(move_checker, cur, rot.reach.front(), oo);
          budget_left -= mv.planning_ms / 1e3;
          ompl_ms += mv.planning_ms;
        } else {
          mv = MoveResult{};
          mv.status = MoveStatus::kOk;
          mv.path = {cur, rot.reach.front()};
        }
        if (mv.status != MoveStatus::kOk) {
          failed.push_back(lw);
          move_why = mv.reason;
          move_status = mv.status;
          if (budget_left < 0.02) break;
          continue;
        }
        if (feed) {
          // A move that lets cable out through F ends with the cable as long as the taut cable
          // at its last pose: none of the slack the rotations keep for the model's errors (pin
          // radii as seen, the elastica's bends). With the pre-contact pose as the last pose,
          // the reach at that taut length with F clamped stretched the cable (scenario 3,
          // contact 2: the bench refused every step, 113 solver failures); keeping F open
          // through the rotations instead let cable out during the reach and the wrap then
          // went slack (scenario 6, contact 2: 71 deg of 115). So the move goes `slack` further
          // out along the cable than the pre-contact pose (F open), and the reach starts by
          // coming back to it (F closed): the rotations keep `slack`, as after a start.
          const Pose2 g = mv.path.back();
          const TautCable tg = move_checker.cable(g);
          const Pose2 out{g.x + o.slack * std::cos(tg.free_phi), g.y + o.slack * std::sin(tg.free_phi), g.theta};
          if (tg.ok && move_checker.valid(out)) {
            mv.path.push_back(out);
            rot.reach.insert(rot.reach.begin(), out);
          }
          // Cable let out through F stays out: the longest taut cable along the move.
          double longest = lw + o.slack;
          for (const auto& q : mv.path) {
            const TautCable tc = move_checker.cable(q);
            if (tc.ok) longest = std::max(longest, tc.length);
          }
          la = std::min(lmax, longest);
        }
        lw_found = lw;
        found = true;
        break;
      }
      if (found || (with_planner && budget_left < 0.02) || unreachable >= kMaxUnreachable) break;
    }
    r.planning_ms_contact.push_back(ompl_ms);
    r.planning_ms += ompl_ms;
    if (!found) {
      if (!failed.empty()) {
        r.status = move_status == MoveStatus::kTimeout ? PlanStatus::kTimeout : PlanStatus::kInfeasible;
        r.reason = fmt::format("{}: position planning ({} working lengths tried): {}", name, failed.size(), move_why);
      } else if (!unreachable_why.empty()) {
        r.reason = fmt::format("{}: no pre-contact pose for a wrap to {:.0f} deg is reachable ({})", name, c.wrap / kDeg,
                               unreachable_why);
      } else {
        r.reason = fmt::format("{}: no reach and wrap to {:.0f} deg inside the workspace and off the other pins ({})", name,
                               c.wrap / kDeg, last_why);
      }
      return r;
    }
    prims.push_back({PrimitiveKind::kMove, k, !feed, mv.path});
    prims.push_back({PrimitiveKind::kHoldRotate, k, true, rot.reach});
    prims.push_back({PrimitiveKind::kHoldRotate, k, true, rot.wrap});
    made.push_back(target);
    const double d = pull_d;
    prims.push_back({PrimitiveKind::kReleasePull, k, false, pull});
    // Taut after the pull if it took up the slack (then cable slid out through F), else the
    // active length is unchanged (the cable still slack by the rest).
    la = std::min(lmax, std::max(la, lw_found + d));
    cur = pull.back();
    r.cable_after.push_back(taut_cable(scene.f.p(), pins, made, cur.p()));
    r.active_length_after.push_back(la);
  }
  r.primitives = std::move(prims);
  r.status = PlanStatus::kOk;
  return r;
}
}  // namespace

}  // namespace pliant::planning::routing