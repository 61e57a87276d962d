// PlanarCable with pins (unilateral contacts, optional Coulomb friction) and the sliding left
// jaw. The model and the choices: README.md "Pins and the sliding jaw". The plain elastica
// (no pins, jaw closed) never comes here: planar_cable.cpp solves it as before.
//
// Constraints: node i (1..N-1) keeps g = |p_i - c_k| - R'_k >= 0 from pin k, with
// R' = sqrt(R^2 + h^2/4), R = pin radius + cable radius, so that the chord between two nodes
// on the circle R' is tangent to the circle R: the polyline itself never enters R (the
// nodes of a wrapped stretch sit at most h^2/(8R) outside it). Solved exactly (to the
// solver's tolerance) by SQP with an active set: each Newton iteration solves the
// equality-constrained QP with the working set (end position + active contacts) by the same
// null-space method as the plain solver, drops the contact with the most negative multiplier
// (it pulls the cable onto the pin) and adds every contact whose linearised gap the step
// would make negative, until neither happens; an l1 merit line search globalises it.
#include "models/cable/planar_cable.hpp"

#include <Eigen/Cholesky>
#include <Eigen/QR>

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

namespace pliant::cable {

namespace {

double node_radius(double R, double h) { return std::sqrt(R * R + 0.25 * h * h); }

struct Geo {
  std::vector<Eigen::Vector2d> p;  // nodes 0..N
  Eigen::VectorXd co, si;          // cos, sin of the segment angles
};

void geometry(const GripperPose& left, const Eigen::VectorXd& phi, double h, Geo* g) {
  const int n = static_cast<int>(phi.size());
  g->p.resize(n + 1);
  g->co.resize(n);
  g->si.resize(n);
  Eigen::Vector2d q(left.x, left.y);
  g->p[0] = q;
  for (int j = 0; j < n; ++j) {
    g->co[j] = std::cos(phi[j]);
    g->si[j] = std::sin(phi[j]);
    q += h * Eigen::Vector2d(g->co[j], g->si[j]);
    g->p[j + 1] = q;
  }
}

// U_h / EI at segment length h (as PlanarCable::reduced_energy).
double bending(const Eigen::VectorXd& phi, double t1, double t2, double h) {
  const int n = static_cast<int>(phi.size());
  double e = (phi[0] - t1) * (phi[0] - t1) / (0.5 * h) + (t2 - phi[n - 1]) * (t2 - phi[n - 1]) / (0.5 * h);
  for (int j = 0; j + 1 < n; ++j) e += (phi[j + 1] - phi[j]) * (phi[j + 1] - phi[j]) / h;
  return 0.5 * e;
}

Eigen::Vector2d perp(const Eigen::Vector2d& v) { return {-v.y(), v.x()}; }

// Point at arc length s (from node 0) on the polyline of segment length h.
Eigen::Vector2d at_arc(const Geo& g, double h, double s) {
  const int n = static_cast<int>(g.co.size());
  const double u = std::clamp(s / h, 0.0, static_cast<double>(n));
  const int j = std::min(n - 1, static_cast<int>(u));
  return g.p[j] + (u - j) * h * Eigen::Vector2d(g.co[j], g.si[j]);
}

}  // namespace

void PlanarCable::set_left_jaw(bool closed, double jaw_friction) {
  if (!(jaw_friction >= 0.0) || !std::isfinite(jaw_friction))
    throw std::invalid_argument(fmt::format("jaw_friction {} N must be >= 0", jaw_friction));
  jaw_closed_ = closed;
  jaw_friction_ = jaw_friction;
}

std::vector<PlanarCable::FrictionItem> PlanarCable::friction_items(const State& from, double new_length) const {
  std::vector<FrictionItem> out;
  if (options_.pin_friction <= 0.0 || from.active.empty()) return out;
  const int n = options_.segments;
  const double h_old = from.length / n, h_new = new_length / n;
  Geo g;
  geometry(from.left, from.phi, h_old, &g);
  for (const ActiveContact& a : from.active) {
    if (!(a.mu > 0.0)) continue;
    // The material point at node a.node of the new discretisation keeps its distance from the
    // right gripper (which always holds the cable): where was it at the step's start?
    const double s_old = from.length - (n - a.node) * h_new;
    FrictionItem f;
    f.node = a.node;
    f.q0 = at_arc(g, h_old, s_old);
    const Eigen::Vector2d c(options_.pins[a.pin].x, options_.pins[a.pin].y);
    const Eigen::Vector2d radial = (f.q0 - c).normalized();
    f.tau0 = perp(radial);
    f.coef = options_.pin_friction * a.mu;
    out.push_back(f);
  }
  return out;
}

SolveReport PlanarCable::contact_newton(const GripperPose& left, const GripperPose& right, double length,
                                        State* io) const {
  SolveReport rep;
  CableOptions o = options_;
  o.length = length;
  std::string why;
  if (!ends_feasible(o, left, right, &why)) {
    rep.status = SolveStatus::kInfeasible;
    rep.message = why;
    return rep;
  }
  const int n = options_.segments;
  const double h = length / n;
  const double t1 = left.theta, t2 = right.theta;
  const int np = static_cast<int>(options_.pins.size());
  std::vector<Eigen::Vector2d> centre(np);
  std::vector<double> Rn(np);
  for (int k = 0; k < np; ++k) {
    centre[k] = Eigen::Vector2d(options_.pins[k].x, options_.pins[k].y);
    Rn[k] = node_radius(options_.pins[k].radius + options_.cable_radius, h);
  }
  Eigen::VectorXd phi = io->phi;
  Eigen::Vector2d lambda = io->lambda;
  std::vector<ActiveContact> W = io->active;
  const std::vector<FrictionItem>& fr = io->friction;
  const double eps = options_.friction_slip;
  const double kd = 1.0 / h, kend = 2.0 / h;
  auto stiff_diag = [&](int j) { return (j == 0 || j == n - 1) ? kend + kd : 2.0 * kd; };
  const double tol = options_.position_tolerance * length;

  Geo geo, tgeo;
  auto objective = [&](const Eigen::VectorXd& ph, const Geo& g) {
    double e = bending(ph, t1, t2, h);
    for (const FrictionItem& f : fr) {
      const double d = f.tau0.dot(g.p[f.node] - f.q0);
      e += f.coef * std::sqrt(d * d + eps * eps);
    }
    return e;
  };
  // Sum and max of the penetrations max(0, -g) over every node/pin pair.
  auto violation = [&](const Geo& g, double* worst) {
    double sum = 0.0, w = 0.0;
    for (int i = 1; i < n; ++i)
      for (int k = 0; k < np; ++k) {
        const double gap = (g.p[i] - centre[k]).norm() - Rn[k];
        if (gap < 0.0) {
          sum -= gap;
          w = std::max(w, -gap);
        }
      }
    if (worst) *worst = w;
    return sum;
  };
  auto end_residual = [&](const Geo& g) { return Eigen::Vector2d(g.p[n].x() - right.x, g.p[n].y() - right.y); };

  Eigen::VectorXd grad(n), wdiag(n), fdiag(n), d(n), trial(n), nu;
  Eigen::MatrixXd A, Q, Z, WZ, Wr, U;
  std::vector<double> ucoef;
  std::vector<Eigen::Vector2d> load(n + 1), dp(n + 1);
  std::vector<int> owner(n + 1);
  std::vector<char> blocked(static_cast<std::size_t>((n + 1) * std::max(np, 1)));
  constexpr int kMaxInner = 60;
  for (int it = 0; it < options_.max_iterations; ++it) {
    rep.iterations = it + 1;
    geometry(left, phi, h, &geo);
    const Eigen::Vector2d c = end_residual(geo);
    for (int j = 0; j < n; ++j) {
      double v = stiff_diag(j) * phi[j];
      if (j > 0) v -= kd * phi[j - 1];
      if (j + 1 < n) v -= kd * phi[j + 1];
      if (j == 0) v -= kend * t1;
      if (j == n - 1) v -= kend * t2;
      grad[j] = v;
    }
    // Hessian of the Lagrangian: tridiagonal stiffness + diagonal (tension, friction) + rank-one
    // terms U diag(ucoef) U^T (friction's stick stiffness, the pins' curvature).
    const int nr = static_cast<int>(fr.size() + W.size());
    U.setZero(n, std::max(nr, 1));
    ucoef.assign(static_cast<std::size_t>(std::max(nr, 1)), 0.0);
    fdiag.setZero();
    int col = 0;
    for (const FrictionItem& f : fr) {
      const double del = f.tau0.dot(geo.p[f.node] - f.q0);
      const double r = std::sqrt(del * del + eps * eps), sig = del / r, sigp = eps * eps / (r * r * r);
      for (int j = 0; j < f.node; ++j) {
        const double w = h * (-f.tau0.x() * geo.si[j] + f.tau0.y() * geo.co[j]);
        grad[j] += f.coef * sig * w;
        U(j, col) = w;
        fdiag[j] -= f.coef * sig * h * (f.tau0.x() * geo.co[j] + f.tau0.y() * geo.si[j]);
      }
      ucoef[col++] = f.coef * sigp;
    }
    std::fill(load.begin(), load.end(), Eigen::Vector2d::Zero());
    for (const ActiveContact& a : W) {
      const Eigen::Vector2d rv = geo.p[a.node] - centre[a.pin];
      const double rho = rv.norm();
      const Eigen::Vector2d nrm = rv / rho, tau = perp(nrm);
      load[a.node] += a.mu * nrm;
      if (a.mu > 0.0) {
        for (int j = 0; j < a.node; ++j) U(j, col) = h * (-tau.x() * geo.si[j] + tau.y() * geo.co[j]);
        ucoef[col] = -a.mu / rho;
      }
      ++col;
    }
    {
      Eigen::Vector2d F = lambda;
      for (int j = n - 1; j >= 0; --j) {
        F += load[j + 1];
        wdiag[j] = h * (F.x() * geo.co[j] + F.y() * geo.si[j]) + fdiag[j];
      }
    }
    const Eigen::Map<const Eigen::VectorXd> uc(ucoef.data(), static_cast<Eigen::Index>(ucoef.size()));
    auto apply_w = [&](const Eigen::MatrixXd& X, double mu) {
      Eigen::MatrixXd Y(X.rows(), X.cols());
      for (int j = 0; j < n; ++j) {
        Y.row(j) = (stiff_diag(j) + wdiag[j] + mu) * X.row(j);
        if (j > 0) Y.row(j) -= kd * X.row(j - 1);
        if (j + 1 < n) Y.row(j) -= kd * X.row(j + 1);
      }
      if (nr > 0) Y.noalias() += U * (uc.asDiagonal() * (U.transpose() * X));
      return Y;
    };

    // Inner active-set loop on the QP of this iteration. A contact dropped (or found
    // degenerate) in this loop is not added back within it: no cycling.
    std::fill(blocked.begin(), blocked.end(), 0);
    bool first_pd = true;
    double mu_shift = 0.0;
    int inner = 0;
    for (;; ++inner) {
      const int m = static_cast<int>(W.size());
      if (2 + m > n - 2) {
        rep.status = SolveStatus::kNotConverged;
        rep.message = fmt::format("{} nodes in contact leave no freedom to the {} segments", m, n);
        return rep;
      }
      A.resize(n, 2 + m);
      Eigen::VectorXd cg(2 + m);
      cg[0] = c[0];
      cg[1] = c[1];
      for (int j = 0; j < n; ++j) {
        A(j, 0) = -h * geo.si[j];
        A(j, 1) = h * geo.co[j];
      }
      for (int a = 0; a < m; ++a) {
        const Eigen::Vector2d rv = geo.p[W[a].node] - centre[W[a].pin];
        const Eigen::Vector2d nrm = rv.normalized();
        cg[2 + a] = rv.norm() - Rn[W[a].pin];
        for (int j = 0; j < n; ++j)
          A(j, 2 + a) = j < W[a].node ? h * (-nrm.x() * geo.si[j] + nrm.y() * geo.co[j]) : 0.0;
      }
      Eigen::HouseholderQR<Eigen::MatrixXd> qr(A);
      const Eigen::MatrixXd R = qr.matrixQR().topRows(2 + m).triangularView<Eigen::Upper>();
      if (std::abs(R(0, 0)) < 1e-14 * h || std::abs(R(1, 1)) < 1e-12 * h) {
        rep.status = SolveStatus::kNotConverged;
        rep.message = "singular constraint Jacobian (cable straight and taut)";
        return rep;
      }
      int degenerate = -1;
      for (int k = 2; k < 2 + m; ++k)
        if (std::abs(R(k, k)) < 1e-9 * h) {
          degenerate = k - 2;
          break;
        }
      if (degenerate >= 0 && inner < kMaxInner) {  // a contact the others already imply
        blocked[static_cast<std::size_t>(W[degenerate].node * np + W[degenerate].pin)] = 1;
        W.erase(W.begin() + degenerate);
        continue;
      }
      Q = qr.householderQ();
      const Eigen::MatrixXd Y = Q.leftCols(2 + m);
      Z = Q.rightCols(n - 2 - m);
      const Eigen::VectorXd py = R.transpose().triangularView<Eigen::Lower>().solve(-cg);
      const Eigen::VectorXd yp = Y * py;
      Eigen::LLT<Eigen::MatrixXd> llt;
      mu_shift = 0.0;
      for (int attempt = 0; attempt < 30; ++attempt) {
        WZ = apply_w(Z, mu_shift);
        Wr.noalias() = Z.transpose() * WZ;
        llt.compute(Wr);
        if (llt.info() == Eigen::Success) break;
        first_pd = false;
        mu_shift = (mu_shift == 0.0) ? 1e-3 * kd : mu_shift * 10.0;
      }
      if (llt.info() != Eigen::Success) {
        rep.status = SolveStatus::kNotConverged;
        rep.message = "reduced Hessian could not be made positive definite";
        return rep;
      }
      const Eigen::VectorXd wyp = apply_w(yp, mu_shift);
      const Eigen::VectorXd pz = llt.solve(-(Z.transpose() * (grad + wyp)));
      d = yp + Z * pz;
      const Eigen::VectorXd wd = apply_w(d, mu_shift);
      nu = R.triangularView<Eigen::Upper>().solve(Eigen::VectorXd(Y.transpose() * (grad + wd)));
      if (inner >= kMaxInner) break;  // take the step as it is (the next iteration goes on)
      // Drop the contact that pulls the cable hardest onto its pin.
      const double scale = std::max(1.0, nu.lpNorm<Eigen::Infinity>());
      int drop = -1;
      double most = -1e-9 * scale;
      for (int a = 0; a < m; ++a)
        if (nu[2 + a] < most) {
          most = nu[2 + a];
          drop = a;
        }
      if (drop >= 0) {
        blocked[static_cast<std::size_t>(W[drop].node * np + W[drop].pin)] = 1;
        W.erase(W.begin() + drop);
        continue;
      }
      // Add every contact the linearised step would violate.
      dp[0].setZero();
      for (int j = 0; j < n; ++j) dp[j + 1] = dp[j] + h * d[j] * Eigen::Vector2d(-geo.si[j], geo.co[j]);
      std::fill(owner.begin(), owner.end(), -1);
      for (const ActiveContact& a : W) owner[a.node] = a.pin;
      bool added = false;
      for (int i = 1; i < n; ++i) {
        if (owner[i] >= 0) continue;
        for (int k = 0; k < np; ++k) {
          if (blocked[static_cast<std::size_t>(i * np + k)]) continue;
          const Eigen::Vector2d rv = geo.p[i] - centre[k];
          const double rho = rv.norm();
          if (rho - Rn[k] > 2.0 * h + dp[i].norm()) continue;  // far: the linear prediction cannot reach it
          const double pred = rho - Rn[k] + (rv / rho).dot(dp[i]);
          if (pred < -tol) {
            W.push_back({i, k, 0.0});
            added = true;
            break;
          }
        }
      }
      if (!added) break;
    }
    const int m = static_cast<int>(W.size());
    for (int a = 0; a < m; ++a) W[a].mu = nu[2 + a];
    const Eigen::Vector2d lambda_new = nu.head<2>();

    double worst = 0.0;
    const double viol = violation(geo, &worst);
    const double cinf = c.lpNorm<Eigen::Infinity>();
    const double dinf = d.lpNorm<Eigen::Infinity>();
    if (cinf <= tol && worst <= tol && dinf <= options_.step_tolerance) {
      rep.status = SolveStatus::kConverged;
      rep.stable = first_pd;
      rep.constraint_residual = std::max(cinf, worst);
      rep.energy = options_.bending_stiffness * bending(phi, t1, t2, h);
      io->phi = phi;
      io->lambda = lambda_new;
      io->active = W;
      io->length = length;
      return rep;
    }
    double scale = 1.0;
    if (dinf > 0.5) scale = 0.5 / dinf;
    const double rho = 2.0 * nu.lpNorm<Eigen::Infinity>() + 1.0;
    const double m0 = objective(phi, geo) + rho * (c.lpNorm<1>() + viol);
    double wviol = 0.0;
    for (const ActiveContact& a : W) wviol += std::max(0.0, Rn[a.pin] - (geo.p[a.node] - centre[a.pin]).norm());
    const double slope = grad.dot(d) - rho * (c.lpNorm<1>() + wviol);
    double alpha = scale;
    for (int ls = 0; ls < 30; ++ls) {
      trial = phi + alpha * d;
      geometry(left, trial, h, &tgeo);
      const double m1 = objective(trial, tgeo) + rho * (end_residual(tgeo).lpNorm<1>() + violation(tgeo, nullptr));
      if (m1 <= m0 + 1e-4 * alpha * std::min(slope, 0.0) || (alpha == 1.0 && dinf < 1e-3)) break;
      alpha *= 0.5;
    }
    phi = trial;
    lambda = lambda_new;
  }
  rep.status = SolveStatus::kNotConverged;
  geometry(left, phi, h, &geo);
  rep.constraint_residual = end_residual(geo).lpNorm<Eigen::Infinity>();
  rep.message = fmt::format("contact Newton did not converge in {} iterations (|c| = {:.3g} m, {} contacts)",
                            options_.max_iterations, rep.constraint_residual, W.size());
  return rep;
}

double PlanarCable::sliding_force(const State& s) const {
  const int n = options_.segments;
  const double h = s.length / n;
  Geo g;
  geometry(s.left, s.phi, h, &g);
  // d(Lagrangian)/dh at the solution (envelope theorem: = dU*/dh).
  double dl = -bending(s.phi, s.left.theta, s.right.theta, h) / h;
  std::vector<Eigen::Vector2d> T(n + 1);  // T_i = sum_{j<i} t_j = dp_i/dh
  T[0].setZero();
  for (int j = 0; j < n; ++j) T[j + 1] = T[j] + Eigen::Vector2d(g.co[j], g.si[j]);
  dl -= s.lambda.dot(T[n]);
  for (const ActiveContact& a : s.active) {
    const Eigen::Vector2d c(options_.pins[a.pin].x, options_.pins[a.pin].y);
    const double Rn = node_radius(options_.pins[a.pin].radius + options_.cable_radius, h);
    dl -= a.mu * ((g.p[a.node] - c).normalized().dot(T[a.node]) - 0.25 * h / Rn);
  }
  for (const FrictionItem& f : s.friction) {
    const double del = f.tau0.dot(g.p[f.node] - f.q0);
    const double sig = del / std::sqrt(del * del + options_.friction_slip * options_.friction_slip);
    dl += f.coef * sig * f.tau0.dot(T[f.node]);
  }
  return -options_.bending_stiffness * dl / n;
}

SolveReport PlanarCable::contact_equilibrium(const GripperPose& left, const GripperPose& right, State* s) const {
  State st = *s;
  const double chord = std::hypot(right.x - left.x, right.y - left.y);
  const double l_min = chord / (1.0 - options_.feasibility_margin) * (1.0 + 1e-6) + 1e-9;
  const double l_max = std::max(options_.max_length, st.length);
  if (!jaw_closed_ && l_min > st.length) st.length = std::min(l_min * (1.0 + 1e-4), l_max);
  st.friction = friction_items(*s, st.length);
  SolveReport r = contact_newton(left, right, st.length, &st);
  if (!r.ok() && (jaw_closed_ || r.status == SolveStatus::kInfeasible)) return r;
  st.left = left;
  st.right = right;
  if (jaw_closed_) {
    *s = std::move(st);
    return r;
  }
  // F open. No equilibrium at this length (the cable cannot reach around the pins to M):
  // the pull exceeds any friction, T_F = +inf. Else T_F from the solution.
  const bool stuck = !r.ok();
  const double tf = stuck ? std::numeric_limits<double>::infinity() : sliding_force(st);
  const double fj = jaw_friction_;
  if (std::abs(tf) > fj) {
    // The cable slides through F until |T_F| = jaw friction (or a length limit): a 1-D root
    // of T_F(L) - target by expansion then bisection / regula falsi, each evaluation a
    // warm-started equilibrium at that length.
    const double sgn = tf > 0.0 ? 1.0 : -1.0, target = sgn * fj;
    const double tol_f = 1e-3 * std::max(fj, 0.01);
    const double x0 = st.length, f0 = tf - target;
    double xa = x0, fa = f0;  // still beyond the friction (sign sgn); fa = inf: no equilibrium there
    State sa = stuck ? *s : st;
    bool bracket = false, found = false;
    double xb = 0.0, fb = 0.0;
    State sb;
    const double slack = std::max(x0 - chord, 1e-6);
    double step = (slide_slope_ < 0.0 && std::isfinite(f0)) ? std::abs(f0 / slide_slope_) : 2e-4;
    step = std::clamp(step, 1e-6, std::max(1e-5, sgn > 0.0 ? 0.5 * slack : 0.05 * x0));
    double x = x0 + sgn * step;
    for (int evals = 0; evals < 40; ++evals) {
      x = std::clamp(x, l_min, l_max);
      State trial = (bracket && std::abs(x - xb) < std::abs(x - xa)) ? sb : sa;
      trial.friction = friction_items(*s, x);
      SolveReport rr = contact_newton(left, right, x, &trial);
      r.iterations += rr.iterations;
      double f;
      if (rr.ok()) {
        trial.left = left;
        trial.right = right;
        f = sliding_force(trial) - target;
      } else if (sgn > 0.0 && !std::isfinite(fa)) {
        f = std::numeric_limits<double>::infinity();  // still too short
      } else {
        x = xa + 0.5 * (x - xa);  // too far for a warm start: halve towards the last good length
        continue;
      }
      if (std::abs(f) <= tol_f) {
        st = trial;
        found = true;
        break;
      }
      if ((f > 0.0) == (sgn > 0.0)) {
        const double prev_x = xa, prev_f = fa;
        xa = x;
        fa = f;
        if (rr.ok()) {
          sa = trial;
          st = trial;
          found = true;
        }
        if (x <= l_min || x >= l_max) break;  // at a limit: stays there
        if (!bracket) {
          double next = 2.0 * std::abs(x - prev_x);
          if (std::isfinite(f) && std::isfinite(prev_f) && f != prev_f) {
            const double sec = -f * (x - prev_x) / (f - prev_f);
            if (sec * sgn > 0.0) next = std::min(1.5 * std::abs(sec), next);
          }
          x = xa + sgn * std::max(next, 1e-7);
          continue;
        }
      } else {
        xb = x;
        fb = f;
        sb = trial;
        bracket = true;
      }
      if (std::abs(xb - xa) < 1e-9) {
        if (std::abs(fb) < std::abs(fa) || !found) st = sb;
        found = true;
        break;
      }
      // Regula falsi when both ends are finite and the secant point is well inside; else bisection.
      const double t = std::isfinite(fa) ? fa / (fa - fb) : 0.5;
      x = xa + std::clamp(t, 0.1, 0.9) * (xb - xa);
    }
    if (!found) {
      if (stuck) return r;  // no equilibrium at any length tried
    } else if (st.length != x0 && std::isfinite(tf)) {
      const double slope = (sliding_force(st) - tf) / (st.length - x0);
      if (slope < 0.0 && std::isfinite(slope)) slide_slope_ = slope;
    }
    r.status = SolveStatus::kConverged;
    r.message.clear();
  }
  *s = std::move(st);
  return r;
}

std::vector<PinState> PlanarCable::pin_states() const {
  std::vector<PinState> out(options_.pins.size());
  if (!has_shape_) return out;
  const int n = options_.segments;
  Geo g;
  geometry(left_, phi_, h_, &g);
  for (std::size_t k = 0; k < out.size(); ++k) {
    int i1 = n + 1, i2 = -1;
    PinState& ps = out[k];
    for (const ActiveContact& a : active_) {
      if (a.pin != static_cast<int>(k)) continue;
      i1 = std::min(i1, a.node);
      i2 = std::max(i2, a.node);
      ++ps.nodes;
      ps.normal_force += options_.bending_stiffness * std::max(0.0, a.mu);
    }
    if (ps.nodes == 0) continue;
    ps.touching = true;
    const Eigen::Vector2d c(options_.pins[k].x, options_.pins[k].y);
    const Eigen::Vector2d t(g.co[i1 - 1] + g.co[i2], g.si[i1 - 1] + g.si[i2]);
    const Eigen::Vector2d r = c - g.p[i1];
    ps.side = (t.x() * r.y() - t.y() * r.x()) > 0.0 ? 1 : -1;
    ps.wrap_angle = std::abs(phi_[i2] - phi_[i1 - 1]);
    ps.arc_start = i1 * h_;
    ps.arc_end = i2 * h_;
  }
  return out;
}

double PlanarCable::tension_right() const {
  if (!has_shape_) return 0.0;
  const int n = options_.segments;
  return options_.bending_stiffness * (lambda_[0] * std::cos(phi_[n - 1]) + lambda_[1] * std::sin(phi_[n - 1]));
}

double PlanarCable::tension_left() const {
  if (!has_shape_) return 0.0;
  Geo g;
  geometry(left_, phi_, h_, &g);
  Eigen::Vector2d F = lambda_;
  for (const ActiveContact& a : active_) {
    const Eigen::Vector2d c(options_.pins[a.pin].x, options_.pins[a.pin].y);
    F += a.mu * (g.p[a.node] - c).normalized();
  }
  for (const FrictionItem& f : friction_) {
    const double del = f.tau0.dot(g.p[f.node] - f.q0);
    F -= f.coef * del / std::sqrt(del * del + options_.friction_slip * options_.friction_slip) * f.tau0;
  }
  return options_.bending_stiffness * (F.x() * g.co[0] + F.y() * g.si[0]);
}

double PlanarCable::sliding_force_left() const { return has_shape_ ? sliding_force(state()) : 0.0; }

double PlanarCable::min_clearance() const {
  double worst = std::numeric_limits<double>::infinity();
  if (!has_shape_) return worst;
  std::vector<Eigen::Vector2d> p;
  nodes(&p);
  for (const CablePin& pin : options_.pins) {
    const Eigen::Vector2d c(pin.x, pin.y);
    for (std::size_t i = 0; i + 1 < p.size(); ++i) {
      const Eigen::Vector2d ab = p[i + 1] - p[i];
      const double t = std::clamp((c - p[i]).dot(ab) / std::max(ab.squaredNorm(), 1e-300), 0.0, 1.0);
      worst = std::min(worst, (p[i] + t * ab - c).norm() - pin.radius - options_.cable_radius);
    }
  }
  return worst;
}

}  // namespace pliant::cable
