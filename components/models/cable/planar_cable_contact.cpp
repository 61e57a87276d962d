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

#include "models/cable/planar_cable_nullspace.hpp"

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
  last_slide_ = 0;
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
    FrictionItem f;
    f.node = a.node;
    f.q0 = at_arc(g, h_old, from.length - (n - a.node) * h_new);
    const Eigen::Vector2d c(options_.pins[a.pin].x, options_.pins[a.pin].y);
    const Eigen::Vector2d radial = (f.q0 - c).normalized();
    f.tau0 = perp(radial);
    f.coef = options_.pin_friction * a.mu;
    out.push_back(f);
  }
  return out;
}

SolveReport PlanarCable::contact_newton(const GripperPose& left, const GripperPose& right, double length,
                                        bool free_length, double pull, const State& from, State* io) const {
  SolveReport rep;
  CableOptions o = options_;
  o.length = free_length ? std::max(length, options_.max_length) : length;
  std::string why;
  if (!ends_feasible(o, left, right, &why)) {
    rep.status = SolveStatus::kInfeasible;
    rep.message = why;
    return rep;
  }
  const int n = options_.segments;
  const int nv = n + (free_length ? 1 : 0);  // unknowns: the angles, and the segment length when L is free
  const double h0 = length / n;              // scale of the length unknown (it is h / h0)
  double h = h0;
  const double t1 = left.theta, t2 = right.theta;
  const int np = static_cast<int>(options_.pins.size());
  std::vector<Eigen::Vector2d> centre(np);
  std::vector<double> Rc(np);
  for (int k = 0; k < np; ++k) {
    centre[k] = Eigen::Vector2d(options_.pins[k].x, options_.pins[k].y);
    Rc[k] = options_.pins[k].radius + options_.cable_radius;
  }
  const double pull_n = free_length ? pull / options_.bending_stiffness : 0.0;  // per EI
  Eigen::VectorXd phi = io->phi;
  Eigen::Vector2d lambda = io->lambda;
  std::vector<ActiveContact> W = io->active;
  const std::vector<FrictionItem>& fr = io->friction;
  const double eps = options_.friction_slip;
  const double tol = options_.position_tolerance * length;
  // Friction's material points at segment length hh: where each was at the step's start, and d/dh.
  Geo old;
  if (!fr.empty()) geometry(from.left, from.phi, from.length / n, &old);
  const double h_old = from.length / n;
  // (The material point at node i keeps its arc length (N - i) h from M.)
  auto q0_at = [&](const FrictionItem& f, double hh, Eigen::Vector2d* dq) {
    const double s = from.length - (n - f.node) * hh;
    const double u = s / h_old;
    const int j = std::clamp(static_cast<int>(u), 0, n - 1);
    if (dq) {
      if (u > 0.0 && u < n)
        *dq = -static_cast<double>(n - f.node) * Eigen::Vector2d(old.co[j], old.si[j]);
      else
        dq->setZero();
    }
    return at_arc(old, h_old, s);
  };

  Geo geo, tgeo;
  auto objective = [&](const Eigen::VectorXd& ph, double hh, const Geo& g) {
    double e = bending(ph, t1, t2, hh) + pull_n * n * hh;
    for (const FrictionItem& f : fr) {
      const double d = f.tau0.dot(g.p[f.node] - q0_at(f, hh, nullptr));
      e += f.coef * std::sqrt(d * d + eps * eps);
    }
    return e;
  };
  // Sum and max of the penetrations max(0, -g) over every node/pin pair.
  auto violation = [&](const Geo& g, double hh, double* worst) {
    double sum = 0.0, w = 0.0;
    for (int k = 0; k < np; ++k) {
      const double rn = node_radius(Rc[k], hh);
      for (int i = 1; i < n; ++i) {
        const double gap = (g.p[i] - centre[k]).norm() - rn;
        if (gap < 0.0) {
          sum -= gap;
          w = std::max(w, -gap);
        }
      }
    }
    if (worst) *worst = w;
    return sum;
  };
  auto end_residual = [&](const Geo& g) { return Eigen::Vector2d(g.p[n].x() - right.x, g.p[n].y() - right.y); };

  Eigen::VectorXd grad(nv), gbend(n), wdiag(n), fdiag(n), wh(n), d(nv), trial(n), nu;
  double whh = 0.0;
  Eigen::MatrixXd A, U;
  std::vector<double> ucoef;
  std::vector<Eigen::Vector2d> load(n + 1), dp(n + 1), Tn(n + 1);
  std::vector<int> owner(n + 1);
  std::vector<char> blocked(static_cast<std::size_t>((n + 1) * std::max(np, 1)));
  constexpr int kMaxInner = 60;
  for (int it = 0; it < options_.max_iterations; ++it) {
    rep.iterations = it + 1;
    const double kd = 1.0 / h, kend = 2.0 / h;
    auto stiff_diag = [&](int j) { return (j == 0 || j == n - 1) ? kend + kd : 2.0 * kd; };
    geometry(left, phi, h, &geo);
    Tn[0].setZero();  // dp_i / dh
    for (int j = 0; j < n; ++j) Tn[j + 1] = Tn[j] + Eigen::Vector2d(geo.co[j], geo.si[j]);
    const Eigen::Vector2d c = end_residual(geo);
    const double B = bending(phi, t1, t2, h);
    for (int j = 0; j < n; ++j) {
      double v = stiff_diag(j) * phi[j];
      if (j > 0) v -= kd * phi[j - 1];
      if (j + 1 < n) v -= kd * phi[j + 1];
      if (j == 0) v -= kend * t1;
      if (j == n - 1) v -= kend * t2;
      gbend[j] = v;
      grad[j] = v;
    }
    if (free_length) grad[n] = h0 * (-B / h + pull_n * n);
    // Friction: gradient now; its Hessian terms are part of every assembly below.
    fdiag.setZero();
    std::vector<double> fsig(fr.size()), fsigp(fr.size()), fdh(fr.size());
    for (std::size_t q = 0; q < fr.size(); ++q) {
      const FrictionItem& f = fr[q];
      Eigen::Vector2d dq;
      const Eigen::Vector2d q0 = q0_at(f, h, &dq);
      const double del = f.tau0.dot(geo.p[f.node] - q0);
      const double r = std::sqrt(del * del + eps * eps);
      fsig[q] = del / r;
      fsigp[q] = eps * eps / (r * r * r);
      fdh[q] = f.tau0.dot(Tn[f.node] - dq);
      for (int j = 0; j < f.node; ++j) {
        grad[j] += f.coef * fsig[q] * h * (-f.tau0.x() * geo.si[j] + f.tau0.y() * geo.co[j]);
        fdiag[j] -= f.coef * fsig[q] * h * (f.tau0.x() * geo.co[j] + f.tau0.y() * geo.si[j]);
      }
      if (free_length) grad[n] += h0 * f.coef * fsig[q] * fdh[q];
    }
    // Hessian of the Lagrangian for a working set: tridiagonal stiffness + diagonal (tension,
    // friction) + the length's row and column + rank-one terms U diag(ucoef) U^T (friction's
    // stick stiffness, the pins' curvature). Rebuilt whenever the working set changes, with the
    // multipliers of the contacts in it (a dropped contact's curvature must not stay).
    int nr = 0;
    auto assemble = [&](const std::vector<ActiveContact>& Ws) {
      nr = static_cast<int>(fr.size() + Ws.size());
      U.setZero(nv, std::max(nr, 1));
      ucoef.assign(static_cast<std::size_t>(std::max(nr, 1)), 0.0);
      int col = 0;
      wh.setZero();
      whh = 2.0 * B / (h * h);
      for (std::size_t q = 0; q < fr.size(); ++q) {
        const FrictionItem& f = fr[q];
        for (int j = 0; j < f.node; ++j) {
          const double tj = -f.tau0.x() * geo.si[j] + f.tau0.y() * geo.co[j];
          U(j, col) = h * tj;
          wh[j] += f.coef * fsig[q] * tj;
        }
        if (free_length) U(n, col) = fdh[q];
        ucoef[col++] = f.coef * fsigp[q];
      }
      std::fill(load.begin(), load.end(), Eigen::Vector2d::Zero());
      for (const ActiveContact& a : Ws) {
        const Eigen::Vector2d rv = geo.p[a.node] - centre[a.pin];
        const double rho = rv.norm();
        const Eigen::Vector2d nrm = rv / rho, tau = perp(nrm);
        load[a.node] += a.mu * nrm;
        if (a.mu > 0.0) {
          for (int j = 0; j < a.node; ++j) U(j, col) = h * (-tau.x() * geo.si[j] + tau.y() * geo.co[j]);
          if (free_length) {
            U(n, col) = tau.dot(Tn[a.node]);
            const double rn = node_radius(Rc[a.pin], h);
            whh += a.mu * (0.25 / rn - h * h / (16.0 * rn * rn * rn));
          }
          ucoef[col] = -a.mu / rho;
        }
        ++col;
      }
      Eigen::Vector2d F = lambda;
      for (int j = n - 1; j >= 0; --j) {
        F += load[j + 1];
        wdiag[j] = h * (F.x() * geo.co[j] + F.y() * geo.si[j]) + fdiag[j];
        wh[j] += -gbend[j] / h - (-F.x() * geo.si[j] + F.y() * geo.co[j]);
      }
      if (free_length) {  // the unknown is h / h0
        wh *= h0;
        whh *= h0 * h0;
        U.row(n) *= h0;
      }
    };
    auto apply_w = [&](const Eigen::Ref<const Eigen::MatrixXd>& X, double shift, Eigen::MatrixXd* Yp) {
      Eigen::MatrixXd& Y = *Yp;
      Y.resize(X.rows(), X.cols());
      for (int j = 0; j < n; ++j) {
        Y.row(j) = (stiff_diag(j) + wdiag[j] + shift) * X.row(j);
        if (j > 0) Y.row(j) -= kd * X.row(j - 1);
        if (j + 1 < n) Y.row(j) -= kd * X.row(j + 1);
      }
      if (free_length) {
        Y.topRows(n).noalias() += wh * X.row(n);
        Y.row(n).noalias() = wh.transpose() * X.topRows(n);
        Y.row(n) += (whh + shift) * X.row(n);
      }
      if (nr > 0) {
        const Eigen::Map<const Eigen::VectorXd> uc(ucoef.data(), nr);
        Y.noalias() += U.leftCols(nr) * (uc.asDiagonal() * (U.leftCols(nr).transpose() * X));
      }
    };

    // The QP of this iteration (Hessian of the Lagrangian at the iterate, linearised contacts
    // g_i + grad g_i . d >= 0) by a primal active-set method: from d = 0, each equality QP on the
    // working set gives d*; the step towards it stops at the first linearised contact it would
    // violate (ratio test), which joins the working set; at d* the contact with the most
    // negative multiplier leaves it. Contacts implied by the others (degenerate) sit out.
    assemble(W);
    for (int i = 1; i < n; ++i) {  // nodes inside a pin now join the working set
      bool in = false;
      for (const ActiveContact& a : W) in = in || a.node == i;
      if (in) continue;
      for (int k = 0; k < np; ++k)
        if ((geo.p[i] - centre[k]).norm() - node_radius(Rc[k], h) < -tol) {
          W.push_back({i, k, 0.0});
          break;
        }
    }
    std::fill(blocked.begin(), blocked.end(), 0);
    bool first_pd = true;
    int inner = 0;
    double shift_min = 0.0;
    detail::NullSpaceStep st;
    Eigen::VectorXd dcur = Eigen::VectorXd::Zero(nv);
    // Linearised gap of node i from pin k along d (uses dp of d).
    auto lin_change = [&](int i, int k, const Eigen::VectorXd& dd) {
      const Eigen::Vector2d rv = geo.p[i] - centre[k];
      return (rv / rv.norm()).dot(dp[i]) - (free_length ? 0.25 * h * h0 * dd[n] / node_radius(Rc[k], h) : 0.0);
    };
    auto positions = [&](const Eigen::VectorXd& dd) {
      const double dh = free_length ? h0 * dd[n] : 0.0;
      dp[0].setZero();
      for (int j = 0; j < n; ++j)
        dp[j + 1] = dp[j] + h * dd[j] * Eigen::Vector2d(-geo.si[j], geo.co[j]) + dh * Eigen::Vector2d(geo.co[j], geo.si[j]);
    };
    for (;; ++inner) {
      const int m = static_cast<int>(W.size());
      if (2 + m > nv - 2) {
        rep.status = SolveStatus::kNotConverged;
        rep.message = fmt::format("{} nodes in contact leave no freedom to the {} segments", m, n);
        return rep;
      }
      A.setZero(nv, 2 + m);
      Eigen::VectorXd cg(2 + m);
      cg[0] = c[0];
      cg[1] = c[1];
      for (int j = 0; j < n; ++j) {
        A(j, 0) = -h * geo.si[j];
        A(j, 1) = h * geo.co[j];
      }
      if (free_length) {
        A(n, 0) = h0 * Tn[n].x();
        A(n, 1) = h0 * Tn[n].y();
      }
      for (int a = 0; a < m; ++a) {
        const Eigen::Vector2d rv = geo.p[W[a].node] - centre[W[a].pin];
        const Eigen::Vector2d nrm = rv.normalized();
        const double rn = node_radius(Rc[W[a].pin], h);
        cg[2 + a] = rv.norm() - rn;
        for (int j = 0; j < W[a].node; ++j) A(j, 2 + a) = h * (-nrm.x() * geo.si[j] + nrm.y() * geo.co[j]);
        if (free_length) A(n, 2 + a) = h0 * (nrm.dot(Tn[W[a].node]) - 0.25 * h / rn);
      }
      st = detail::null_space_step(A, cg, grad, apply_w, h, 1e-3 * kd, shift_min);
      if (st.status == detail::StepStatus::kSingular) {
        rep.status = SolveStatus::kNotConverged;
        rep.message = "singular constraint Jacobian (cable straight and taut)";
        return rep;
      }
      if (st.status == detail::StepStatus::kDegenerate) {  // a contact the others already imply
        const int k = st.degenerate;
        blocked[static_cast<std::size_t>(W[k].node * np + W[k].pin)] = 1;
        W.erase(W.begin() + k);
        if (inner < kMaxInner) continue;
        rep.status = SolveStatus::kNotConverged;
        rep.message = "degenerate contact set";
        return rep;
      }
      if (st.status == detail::StepStatus::kNotPd) {
        rep.status = SolveStatus::kNotConverged;
        rep.message = "reduced Hessian could not be made positive definite";
        return rep;
      }
      first_pd = first_pd && st.unshifted_pd;
      shift_min = st.shift;
      nu = st.nu;
      if (inner >= kMaxInner) {  // take the step as it is (the next iteration goes on)
        dcur = st.d;
        break;
      }
      // Ratio test along dcur -> d* for the contacts outside the working set.
      const Eigen::VectorXd pstep = st.d - dcur;
      positions(dcur);
      std::vector<double> lin_cur;
      std::vector<std::pair<int, int>> cand;
      std::fill(owner.begin(), owner.end(), -1);
      for (const ActiveContact& a : W) owner[a.node] = a.pin;
      for (int i = 1; i < n; ++i) {
        if (owner[i] >= 0) continue;
        for (int k = 0; k < np; ++k) {
          if (blocked[static_cast<std::size_t>(i * np + k)]) continue;
          const double gap = (geo.p[i] - centre[k]).norm() - node_radius(Rc[k], h);
          cand.push_back({i, k});
          lin_cur.push_back(gap + lin_change(i, k, dcur));
        }
      }
      positions(pstep);
      double amax = 1.0;
      int block = -1;
      for (std::size_t q = 0; q < cand.size(); ++q) {
        const double slope = lin_change(cand[q].first, cand[q].second, pstep);
        if (slope >= 0.0) continue;
        const double a = std::max(0.0, lin_cur[q] + tol) / -slope;
        if (a < amax) {
          amax = a;
          block = static_cast<int>(q);
        }
      }
      if (block >= 0) {
        dcur += amax * pstep;
        W.push_back({cand[block].first, cand[block].second, 0.0});
        continue;
      }
      dcur = st.d;
      // At d*: the contact that pulls the cable hardest onto its pin leaves.
      const double scale = std::max(1.0, nu.lpNorm<Eigen::Infinity>());
      int drop = -1;
      double most = -1e-9 * scale;
      for (int a = 0; a < m; ++a)
        if (nu[2 + a] < most) {
          most = nu[2 + a];
          drop = a;
        }
      if (drop < 0) break;
      W.erase(W.begin() + drop);
    }
    d = dcur;
    for (std::size_t a = 0; a < W.size(); ++a) W[a].mu = nu[2 + static_cast<Eigen::Index>(a)];
    const Eigen::Vector2d lambda_new = nu.head<2>();

    double worst = 0.0;
    const double viol = violation(geo, h, &worst);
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
      io->length = h * n;
      return rep;
    }
    // Trust region: 0.5 rad per angle, 2 % of the length per iteration.
    double scale = 1.0;
    const double dphi_inf = d.head(n).lpNorm<Eigen::Infinity>();
    if (dphi_inf > 0.5) scale = 0.5 / dphi_inf;
    if (free_length && std::abs(d[n]) * h0 > 0.02 * h) scale = std::min(scale, 0.02 * h / (std::abs(d[n]) * h0));
    const double rho = 2.0 * nu.lpNorm<Eigen::Infinity>() + 1.0;
    const double m0 = objective(phi, h, geo) + rho * (c.lpNorm<1>() + viol);
    double wviol = 0.0;
    for (const ActiveContact& a : W)
      wviol += std::max(0.0, node_radius(Rc[a.pin], h) - (geo.p[a.node] - centre[a.pin]).norm());
    const double slope = grad.dot(d) - rho * (c.lpNorm<1>() + wviol);
    double alpha = scale, ht = h;
    for (int ls = 0; ls < 30; ++ls) {
      trial = phi + alpha * d.head(n);
      ht = free_length ? h + alpha * h0 * d[n] : h;
      geometry(left, trial, ht, &tgeo);
      const double m1 = objective(trial, ht, tgeo) + rho * (end_residual(tgeo).lpNorm<1>() + violation(tgeo, ht, nullptr));
      if (m1 <= m0 + 1e-4 * alpha * std::min(slope, 0.0) || (alpha == 1.0 && dinf < 1e-3)) break;
      alpha *= 0.5;
    }
    phi = trial;
    h = ht;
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
  const double chord = std::hypot(right.x - left.x, right.y - left.y);
  const double l_min = chord / (1.0 - options_.feasibility_margin) * (1.0 + 1e-6) + 1e-9;
  const double l_max = std::max(options_.max_length, s->length);
  const double fj = jaw_friction_;
  // Slip: the length is an unknown of the same Newton, with the jaw's friction as a constant
  // force (work term +-friction * L), so one solve lands on T_F = +-friction (dry friction,
  // rate independent). Then the limits [chord / (1 - margin), max_length] and the direction.
  // Returns false if the slide is not valid (no convergence, or it went against the force).
  int iterations = 0;
  auto slide = [&](double sgn, State* out, SolveReport* rep) {
    State sl = *s;
    if (l_min > sl.length) sl.length = std::min(l_min * (1.0 + 1e-4), l_max);
    sl.friction = friction_items(*s, sl.length);
    SolveReport rs = contact_newton(left, right, sl.length, true, sgn * fj, *s, &sl);
    iterations += rs.iterations;
    *rep = rs;
    if (!rs.ok()) return false;
    sl.left = left;
    sl.right = right;
    if ((sl.length - s->length) * sgn < 0.0) return false;  // against the force: the jaw sticks
    if (sl.length > l_max || sl.length < l_min) {          // at a limit: the length stays there
      const double lb = std::clamp(sl.length, l_min, l_max);
      sl.friction = friction_items(*s, lb);
      SolveReport rb = contact_newton(left, right, lb, false, 0.0, *s, &sl);
      iterations += rb.iterations;
      *rep = rb;
      if (!rb.ok()) return false;
    } else {
      sl.friction = friction_items(*s, sl.length);
    }
    *out = std::move(sl);
    return true;
  };
  if (!jaw_closed_ && last_slide_ != 0) {  // sliding goes on in the same direction, usually
    State out;
    SolveReport rs;
    if (slide(last_slide_, &out, &rs)) {
      *s = std::move(out);
      rs.iterations = iterations;
      return rs;
    }
  }
  State st = *s;
  if (!jaw_closed_ && l_min > st.length) st.length = std::min(l_min * (1.0 + 1e-4), l_max);
  st.friction = friction_items(*s, st.length);
  SolveReport r = contact_newton(left, right, st.length, false, 0.0, *s, &st);
  iterations += r.iterations;
  r.iterations = iterations;
  st.left = left;
  st.right = right;
  if (jaw_closed_) {
    if (r.ok()) *s = std::move(st);
    return r;
  }
  if (!r.ok() && r.status == SolveStatus::kInfeasible) return r;
  // F open, stick: the equilibrium at the current length. No equilibrium there (the cable
  // cannot reach around the pins to M): the pull exceeds any friction, T_F = +inf.
  const double tf = r.ok() ? sliding_force(st) : std::numeric_limits<double>::infinity();
  if (std::abs(tf) <= fj) {
    last_slide_ = 0;
    *s = std::move(st);
    return r;
  }
  const double sgn = tf > 0.0 ? 1.0 : -1.0;
  State out;
  SolveReport rs;
  if (slide(sgn, &out, &rs)) {
    last_slide_ = static_cast<int>(sgn);
    *s = std::move(out);
    rs.iterations = iterations;
    return rs;
  }
  if (r.ok()) {  // the slide went against the force (non-convex T_F(L)): stick
    last_slide_ = 0;
    *s = std::move(st);
    return r;
  }
  // No stick equilibrium and no slip inwards: the cable may be pushed out instead.
  if (slide(-1.0, &out, &rs)) {
    last_slide_ = -1;
    *s = std::move(out);
    rs.iterations = iterations;
    return rs;
  }
  rs.iterations = iterations;
  if (rs.ok()) rs.status = SolveStatus::kNotConverged;
  rs.message = "sliding through the open jaw: " + (rs.message.empty() ? std::string("no slip direction is consistent") : rs.message);
  return rs;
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
