#include "models/cable/planar_cable.hpp"

#include "models/cable/planar_cable_nullspace.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

namespace pliant::cable {

namespace {
constexpr double kPi = 3.14159265358979323846;

bool finite(const GripperPose& p) { return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.theta); }

GripperPose lerp(const GripperPose& a, const GripperPose& b, double t) {
  return {a.x + t * (b.x - a.x), a.y + t * (b.y - a.y), a.theta + t * (b.theta - a.theta)};
}

// Arc angle Phi in [0, 2 pi) with chord L sin(Phi/2)/(Phi/2) = d (d/L in (0, 1]).
double arc_angle_for_chord(double ratio) {
  if (ratio >= 1.0) return 0.0;
  double lo = 0.0, hi = 2.0 * kPi;
  for (int i = 0; i < 80; ++i) {
    const double mid = 0.5 * (lo + hi);
    const double c = std::sin(0.5 * mid) / (0.5 * mid);
    (c > ratio ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}
}  // namespace

const char* to_string(SolveStatus status) {
  switch (status) {
    case SolveStatus::kConverged: return "converged";
    case SolveStatus::kInfeasible: return "infeasible";
    case SolveStatus::kNotConverged: return "not converged";
  }
  return "?";
}

bool CableOptions::IsValid(std::string* why) const {
  auto fail = [&](std::string m) {
    if (why) *why = std::move(m);
    return false;
  };
  if (!(length > 0.0) || !std::isfinite(length)) return fail(fmt::format("cable length {} m must be > 0", length));
  if (segments < 4 || segments > 10000) return fail(fmt::format("cable segments {} must be in [4, 10000]", segments));
  if (!(bending_stiffness > 0.0) || !std::isfinite(bending_stiffness))
    return fail(fmt::format("bending_stiffness {} N m^2 must be > 0", bending_stiffness));
  if (max_iterations < 1) return fail(fmt::format("max_iterations {} must be >= 1", max_iterations));
  if (!(position_tolerance > 0.0) || !(step_tolerance > 0.0))
    return fail(fmt::format("tolerances ({}, {}) must be > 0", position_tolerance, step_tolerance));
  if (!(feasibility_margin > 0.0 && feasibility_margin < 0.5))
    return fail(fmt::format("feasibility_margin {} must be in (0, 0.5)", feasibility_margin));
  if (!(cable_radius >= 0.0 && cable_radius < 0.1))
    return fail(fmt::format("cable_radius {} m must be in [0, 0.1)", cable_radius));
  if (!(pin_friction >= 0.0 && pin_friction <= 5.0))
    return fail(fmt::format("pin_friction {} must be in [0, 5]", pin_friction));
  if (!(friction_slip > 0.0 && friction_slip < 0.01))
    return fail(fmt::format("friction_slip {} m must be in (0, 0.01)", friction_slip));
  if (!(max_length == 0.0 || (max_length >= length && std::isfinite(max_length))))
    return fail(fmt::format("max_length {} m must be 0 or >= length {} m", max_length, length));
  for (std::size_t i = 0; i < pins.size(); ++i) {
    const CablePin& p = pins[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !(p.radius > 0.0 && p.radius < 1.0))
      return fail(fmt::format("pin {} ({}, {}, r {}): non-finite or radius not in (0, 1) m", i, p.x, p.y, p.radius));
    for (std::size_t j = 0; j < i; ++j) {
      const CablePin& q = pins[j];
      const double gap = std::hypot(p.x - q.x, p.y - q.y) - p.radius - q.radius - 2.0 * cable_radius;
      if (!(gap > 0.0))
        return fail(fmt::format("pins {} ({}, {}, r {}) and {} ({}, {}, r {}) overlap (the cable of radius {} m cannot "
                                "pass between them: gap {:.4f} m)",
                                j, q.x, q.y, q.radius, i, p.x, p.y, p.radius, cable_radius, gap));
    }
  }
  return true;
}

bool ends_feasible(const CableOptions& o, const GripperPose& left, const GripperPose& right, std::string* why) {
  if (!finite(left) || !finite(right)) {
    if (why) *why = "non-finite gripper pose";
    return false;
  }
  const double d = std::hypot(right.x - left.x, right.y - left.y);
  const double dmax = (1.0 - o.feasibility_margin) * o.length;
  if (d >= dmax) {
    if (why)
      *why = fmt::format("grippers {:.4f} m apart, the cable (L = {:.4f} m) allows < {:.4f} m", d, o.length, dmax);
    return false;
  }
  return true;
}

PlanarCable::PlanarCable(const CableOptions& options) : options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument(why);
  h_ = options_.length / options_.segments;
  phi_ = Eigen::VectorXd::Zero(options_.segments);
  if (options_.max_length == 0.0) options_.max_length = options_.length;
}

double PlanarCable::reduced_energy(const Eigen::VectorXd& phi, double t1, double t2) const {
  const int n = static_cast<int>(phi.size());
  double e = (phi[0] - t1) * (phi[0] - t1) / (0.5 * h_) + (t2 - phi[n - 1]) * (t2 - phi[n - 1]) / (0.5 * h_);
  for (int j = 0; j + 1 < n; ++j) e += (phi[j + 1] - phi[j]) * (phi[j + 1] - phi[j]) / h_;
  return 0.5 * e;
}

double PlanarCable::energy() const {
  return has_shape_ ? options_.bending_stiffness * reduced_energy(phi_, left_.theta, right_.theta) : 0.0;
}

void PlanarCable::constraint(const Eigen::VectorXd& phi, double dx, double dy, Eigen::Vector2d* c) const {
  double sx = 0.0, sy = 0.0;
  for (int j = 0; j < phi.size(); ++j) {
    sx += std::cos(phi[j]);
    sy += std::sin(phi[j]);
  }
  *c = Eigen::Vector2d(h_ * sx - dx, h_ * sy - dy);
}

SolveReport PlanarCable::newton(const GripperPose& left, const GripperPose& right, Eigen::VectorXd* phi_io,
                                Eigen::Vector2d* lambda_io) const {
  SolveReport rep;
  std::string why;
  if (!ends_feasible(options_, left, right, &why)) {
    rep.status = SolveStatus::kInfeasible;
    rep.message = why;
    return rep;
  }
  const int n = options_.segments;
  const double dx = right.x - left.x, dy = right.y - left.y;
  const double t1 = left.theta, t2 = right.theta;
  Eigen::VectorXd phi = *phi_io;
  Eigen::Vector2d lambda = *lambda_io;

  Eigen::VectorXd g(n), wdiag(n), d(n), trial(n);
  Eigen::MatrixXd At(n, 2);
  Eigen::Vector2d c, ctrial;
  const double kd = 1.0 / h_;          // off-diagonal magnitude of the stiffness matrix
  const double kend = 2.0 / h_;        // end coupling to the clamp angle
  auto stiff_diag = [&](int j) { return (j == 0 || j == n - 1) ? kend + kd : 2.0 * kd; };
  // (W + shift I) X  (W = K + diag(wdiag): tridiagonal).
  auto apply_w = [&](const Eigen::Ref<const Eigen::MatrixXd>& X, double shift, Eigen::MatrixXd* Yp) {
    Eigen::MatrixXd& Y = *Yp;
    Y.resize(X.rows(), X.cols());
    for (int j = 0; j < n; ++j) {
      Y.row(j) = (stiff_diag(j) + wdiag[j] + shift) * X.row(j);
      if (j > 0) Y.row(j) -= kd * X.row(j - 1);
      if (j + 1 < n) Y.row(j) -= kd * X.row(j + 1);
    }
  };

  for (int it = 0; it < options_.max_iterations; ++it) {
    rep.iterations = it + 1;
    // Gradient of U/EI, constraint and its Jacobian (transposed), Lagrangian Hessian diagonal.
    for (int j = 0; j < n; ++j) {
      double v = stiff_diag(j) * phi[j];
      if (j > 0) v -= kd * phi[j - 1];
      if (j + 1 < n) v -= kd * phi[j + 1];
      if (j == 0) v -= kend * t1;
      if (j == n - 1) v -= kend * t2;
      g[j] = v;
      const double s = std::sin(phi[j]), co = std::cos(phi[j]);
      At(j, 0) = -h_ * s;
      At(j, 1) = h_ * co;
      wdiag[j] = h_ * (lambda[0] * co + lambda[1] * s);
    }
    constraint(phi, dx, dy, &c);
    const detail::NullSpaceStep st = detail::null_space_step(At, c, g, apply_w, h_, 1e-3 * kd);
    if (st.status == detail::StepStatus::kSingular) {
      rep.status = SolveStatus::kNotConverged;
      rep.message = "singular constraint Jacobian (cable straight and taut)";
      return rep;
    }
    if (st.status != detail::StepStatus::kOk) {
      rep.status = SolveStatus::kNotConverged;
      rep.message = "reduced Hessian could not be made positive definite";
      return rep;
    }
    const bool first_pd = st.unshifted_pd;
    d = st.d;
    const Eigen::Vector2d lambda_new = st.nu.head<2>();

    const double cinf = c.lpNorm<Eigen::Infinity>();
    const double dinf = d.lpNorm<Eigen::Infinity>();
    if (cinf <= options_.position_tolerance * options_.length && dinf <= options_.step_tolerance) {
      rep.status = SolveStatus::kConverged;
      rep.stable = first_pd;
      rep.constraint_residual = cinf;
      rep.energy = options_.bending_stiffness * reduced_energy(phi, t1, t2);
      *phi_io = phi;
      *lambda_io = lambda_new;
      return rep;
    }
    // Trust cap, then l1-merit backtracking.
    double scale = 1.0;
    if (dinf > 0.5) scale = 0.5 / dinf;
    const double rho = 2.0 * lambda_new.lpNorm<Eigen::Infinity>() + 1.0;
    const double m0 = reduced_energy(phi, t1, t2) + rho * c.lpNorm<1>();
    const double slope = g.dot(d) - rho * c.lpNorm<1>();
    double alpha = scale;
    for (int ls = 0; ls < 30; ++ls) {
      trial = phi + alpha * d;
      constraint(trial, dx, dy, &ctrial);
      const double m1 = reduced_energy(trial, t1, t2) + rho * ctrial.lpNorm<1>();
      // Near the solution accept full steps (second-order convergence, no Maratos stall).
      if (m1 <= m0 + 1e-4 * alpha * std::min(slope, 0.0) || (alpha == 1.0 && dinf < 1e-3)) break;
      alpha *= 0.5;
    }
    phi = trial;
    lambda = lambda_new;
  }
  rep.status = SolveStatus::kNotConverged;
  constraint(phi, dx, dy, &c);
  rep.constraint_residual = c.lpNorm<Eigen::Infinity>();
  rep.message = fmt::format("Newton did not converge in {} iterations (|c| = {:.3g} m)", options_.max_iterations,
                            rep.constraint_residual);
  return rep;
}

SolveReport PlanarCable::solve(const GripperPose& left, const GripperPose& right) {
  if (!has_shape_) {
    SolveReport r;
    r.message = "no current shape to warm-start from (call solve_from_scratch first)";
    return r;
  }
  State st = state();
  SolveReport r = equilibrium(left, right, &st);
  if (r.ok()) set_state(st);
  return r;
}

SolveReport PlanarCable::move_to(const GripperPose& left, const GripperPose& right, int substeps) {
  if (substeps < 1) throw std::invalid_argument(fmt::format("move_to: substeps {} must be >= 1", substeps));
  if (!has_shape_) return solve(left, right);
  std::string why;
  CableOptions reach = options_;  // an open jaw can feed the cable up to max_length
  if (!jaw_closed_ && options_.max_length > reach.length) reach.length = options_.max_length;
  if (!ends_feasible(reach, left, right, &why)) {
    SolveReport r;
    r.status = SolveStatus::kInfeasible;
    r.message = why;
    return r;
  }
  const GripperPose l0 = left_, r0 = right_;
  State st = state();
  SolveReport total;
  double t = 0.0, dt = 1.0 / substeps;
  int bisections = 0;
  while (t < 1.0 - 1e-12) {
    const double tn = std::min(1.0, t + dt);
    State p = st;
    SolveReport r = equilibrium(lerp(l0, left, tn), lerp(r0, right, tn), &p);
    total.iterations += r.iterations;
    if (r.ok()) {
      st = std::move(p);
      t = tn;
      total.stable = r.stable;
      total.energy = r.energy;
      total.constraint_residual = r.constraint_residual;
    } else {
      if (++bisections > 6 || r.status == SolveStatus::kInfeasible) {
        total.status = r.status;
        total.message = fmt::format("continuation failed at {:.1f} % of the motion: {}", 100.0 * t, r.message);
        return total;
      }
      dt *= 0.5;
    }
  }
  set_state(st);
  total.status = SolveStatus::kConverged;
  return total;
}

SolveReport PlanarCable::solve_from_scratch(const GripperPose& left, const GripperPose& right) {
  if (plain()) return cold_start(left, right);
  // With pins (or an open jaw): the plain cold start, then the shape must keep clear of every
  // pin (which side of a pin the cable passes is state, not something a solver may choose).
  const State before = state();
  const bool had = has_shape_;
  const std::vector<CablePin> pins = options_.pins;
  const bool closed = jaw_closed_;
  options_.pins.clear();
  jaw_closed_ = true;
  SolveReport r = cold_start(left, right);
  options_.pins = pins;
  jaw_closed_ = closed;
  if (!r.ok()) return r;
  std::vector<Eigen::Vector2d> p;
  nodes(&p);
  for (std::size_t k = 0; k < pins.size(); ++k) {
    double worst = 1e300;
    for (std::size_t i = 0; i + 1 < p.size(); ++i) {
      const Eigen::Vector2d c(pins[k].x, pins[k].y), a = p[i], ab = p[i + 1] - p[i];
      const double t = std::clamp((c - a).dot(ab) / std::max(ab.squaredNorm(), 1e-300), 0.0, 1.0);
      worst = std::min(worst, (a + t * ab - c).norm() - pins[k].radius - options_.cable_radius);
    }
    if (worst < 0.0) {
      if (had) set_state(before);
      has_shape_ = had;
      SolveReport f;
      f.status = SolveStatus::kInfeasible;
      f.message = fmt::format("the cable's start shape passes {:.2f} mm inside pin {} at ({:.4f}, {:.4f}) m, r {:.4f} m "
                              "(+ cable radius {:.4f} m)",
                              -worst * 1e3, k, pins[k].x, pins[k].y, pins[k].radius, options_.cable_radius);
      return f;
    }
  }
  active_.clear();
  friction_.clear();
  const SolveReport settle = solve(left, right);  // activates contacts the start shape touches
  if (!settle.ok()) return settle;
  r.iterations += settle.iterations;
  return r;
}

SolveReport PlanarCable::cold_start(const GripperPose& left, const GripperPose& right) {
  std::string why;
  SolveReport fail;
  if (!ends_feasible(options_, left, right, &why)) {
    fail.status = SolveStatus::kInfeasible;
    fail.message = why;
    return fail;
  }
  const int n = options_.segments;
  const double dx = right.x - left.x, dy = right.y - left.y;
  const double d = std::hypot(dx, dy);
  const double chord_dir = d > 0.0 ? std::atan2(dy, dx) : 0.0;
  const double big_phi = arc_angle_for_chord(d / options_.length);
  // Pick the arc (bulging either side, any 2 pi shift of both angles) nearest to the targets.
  double best_cost = 1e300, a1 = 0.0, a2 = 0.0;
  for (int sgn : {1, -1}) {
    const double s1 = chord_dir - sgn * 0.5 * big_phi, s2 = chord_dir + sgn * 0.5 * big_phi;
    const double k = std::round((left.theta - s1) / (2.0 * kPi));
    for (double kk : {k - 1.0, k, k + 1.0}) {
      const double b1 = s1 + 2.0 * kPi * kk, b2 = s2 + 2.0 * kPi * kk;
      const double cost = std::abs(left.theta - b1) + std::abs(right.theta - b2);
      if (cost < best_cost) {
        best_cost = cost;
        a1 = b1;
        a2 = b2;
      }
    }
  }
  // The discrete arc: phi linear from a1 to a2 (exact stationary point for its own chord);
  // Newton then closes the O(h^2) gap between the discrete and the continuous chord.
  Eigen::VectorXd phi(n);
  for (int j = 0; j < n; ++j) phi[j] = a1 + (a2 - a1) * (j + 0.5) / n;
  Eigen::Vector2d lambda = Eigen::Vector2d::Zero();
  GripperPose l = left, r = right;
  l.theta = a1;
  r.theta = a2;
  SolveReport first = newton(l, r, &phi, &lambda);
  if (!first.ok()) {
    first.message = "cold start on the arc failed: " + first.message;
    return first;
  }
  const double turn = std::max(std::abs(left.theta - a1), std::abs(right.theta - a2));
  const int steps = std::max(1, static_cast<int>(std::ceil(turn / (10.0 * kPi / 180.0))));
  // Continuation in the end angles (positions fixed) on a temporary copy.
  const bool had = has_shape_;
  const GripperPose sl = left_, sr = right_;
  const Eigen::VectorXd sphi = phi_;
  const Eigen::Vector2d slam = lambda_;
  phi_ = phi;
  lambda_ = lambda;
  left_ = l;
  right_ = r;
  has_shape_ = true;
  active_.clear();
  friction_.clear();
  SolveReport rep = move_to(left, right, steps);
  rep.iterations += first.iterations;
  if (!rep.ok()) {
    has_shape_ = had;
    left_ = sl;
    right_ = sr;
    phi_ = sphi;
    lambda_ = slam;
    rep.message = "cold start continuation failed: " + rep.message;
  }
  return rep;
}

PlanarCable::State PlanarCable::state() const {
  State s;
  s.phi = phi_;
  s.lambda = lambda_;
  s.active = active_;
  s.friction = friction_;
  s.length = options_.length;
  s.left = left_;
  s.right = right_;
  return s;
}

void PlanarCable::set_state(const State& s) {
  phi_ = s.phi;
  lambda_ = s.lambda;
  active_ = s.active;
  friction_ = s.friction;
  options_.length = s.length;
  h_ = s.length / options_.segments;
  left_ = s.left;
  right_ = s.right;
}

SolveReport PlanarCable::equilibrium(const GripperPose& left, const GripperPose& right, State* s) const {
  if (plain()) {
    SolveReport r = newton(left, right, &s->phi, &s->lambda);
    if (r.ok()) {
      s->left = left;
      s->right = right;
    }
    return r;
  }
  return contact_equilibrium(left, right, s);
}

void PlanarCable::nodes(std::vector<Eigen::Vector2d>* out) const {
  const int n = options_.segments;
  out->resize(n + 1);
  Eigen::Vector2d p(left_.x, left_.y);
  (*out)[0] = p;
  for (int j = 0; j < n; ++j) {
    p += h_ * Eigen::Vector2d(std::cos(phi_[j]), std::sin(phi_[j]));
    (*out)[j + 1] = p;
  }
}

void PlanarCable::sample(int K, std::vector<Eigen::Vector2d>* out) const {
  if (K < 2) throw std::invalid_argument(fmt::format("PlanarCable::sample: K = {} must be >= 2", K));
  const int n = options_.segments;
  out->resize(K);
  Eigen::Vector2d p(left_.x, left_.y);
  int seg = 0;
  double seg_start = 0.0;  // arc length at p (start of segment seg)
  for (int k = 0; k < K; ++k) {
    const double s = options_.length * k / (K - 1);
    while (seg < n - 1 && s > seg_start + h_) {
      p += h_ * Eigen::Vector2d(std::cos(phi_[seg]), std::sin(phi_[seg]));
      seg_start += h_;
      ++seg;
    }
    const double u = s - seg_start;
    (*out)[k] = p + u * Eigen::Vector2d(std::cos(phi_[seg]), std::sin(phi_[seg]));
  }
}

}  // namespace pliant::cable
