#include "estimation/curvature_fit/circle_fit.hpp"

#include <ceres/autodiff_cost_function.h>
#include <ceres/covariance.h>
#include <ceres/loss_function.h>
#include <ceres/problem.h>
#include <ceres/sized_cost_function.h>
#include <ceres/solver.h>
#include <ceres/sphere_manifold.h>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <utility>

namespace pliant::curvature_fit {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPi = 3.14159265358979323846;

// Relative size below which a spread counts as zero: far above double round-off for
// metre-scale coordinates (1e-16) and far below any measurable bend (0.15 nm over 15 cm).
constexpr double kCollinearRatio = 1e-9;
// An algebraic curvature below this, times the extent of the points, is a line: the
// sagitta would be < 1.3e-7 of the extent, and a geometric (cx, cy, r) fit would only chase
// the centre towards infinity.
constexpr double kStraightCurvatureTimesSpan = 1e-6;
// A geometric fit that ran off to a radius this many times the extent found a line.
constexpr double kMaxRadiusOverSpan = 1e4;

// --- robust loss --------------------------------------------------------------------------

// Ceres convention: a residual block f costs 0.5 * rho(|f|^2); rho[1] = rho', rho[2] = rho''.
void evaluate_loss(const ceres::LossFunction* loss, double s, double rho[3]) {
  if (loss == nullptr) {
    rho[0] = s;
    rho[1] = 1.0;
    rho[2] = 0.0;
  } else {
    loss->Evaluate(s, rho);
  }
}

ceres::LossFunction* make_loss(RobustLoss kind, double scale) {
  switch (kind) {
    case RobustLoss::kHuber:
      return new ceres::HuberLoss(scale);
    case RobustLoss::kCauchy:
      return new ceres::CauchyLoss(scale);
    case RobustLoss::kNone:
      break;
  }
  return nullptr;
}

// Residual variance that turns ceres::Covariance's (sum_i rho'_i J_i^T J_i)^-1 into the
// covariance of the estimate. For the plain loss it is SSR / (d n - p). For a robust loss it
// is Huber's M-estimator formula (Robust Statistics, 1981, sec. 7.6),
//   Cov = [sum psi^2 / (d n - p)] / [mean psi']^2 * (sum J^T J)^-1,
// rewritten with sum J^T J ~ (sum rho' / n)^-1 * sum rho' J^T J. psi and psi' are the
// first and second derivatives of 0.5 rho(f^2) per residual component; for a d-vector block
// with an isotropic loss on |f|^2 the per-direction average of psi' is rho' + (2/d) s rho''.
// Returns NaN when the loss leaves no effective inliers (mean psi' <= 0) or dof <= 0.
double residual_variance(const std::vector<double>& squared_norms, const ceres::LossFunction* loss,
                         int residual_dim, int num_params) {
  const double n = static_cast<double>(squared_norms.size());
  const double dof = residual_dim * n - num_params;
  if (dof <= 0.0) return kNaN;
  double sum_psi2 = 0.0, sum_w = 0.0, sum_dpsi = 0.0;
  for (double s : squared_norms) {
    double rho[3];
    evaluate_loss(loss, s, rho);
    sum_psi2 += rho[1] * rho[1] * s;
    sum_w += rho[1];
    sum_dpsi += rho[1] + (2.0 / residual_dim) * s * rho[2];
  }
  if (!(sum_dpsi > 0.0)) return kNaN;
  const double mean_dpsi = sum_dpsi / n;
  return (sum_psi2 / dof) * (sum_w / n) / (mean_dpsi * mean_dpsi);
}

// --- cost functions -----------------------------------------------------------------------

// Geometric in-plane residual |p - c| - r over the parameter block (cx, cy, r).
class CircleResidual final : public ceres::SizedCostFunction<1, 3> {
 public:
  CircleResidual(double x, double y) : x_(x), y_(y) {}
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const double* p = parameters[0];
    const double dx = x_ - p[0];
    const double dy = y_ - p[1];
    const double d = std::hypot(dx, dy);
    residuals[0] = d - p[2];
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      // At the centre the distance has no gradient; any unit direction is a subgradient.
      jacobians[0][0] = d > 0.0 ? -dx / d : 0.0;
      jacobians[0][1] = d > 0.0 ? -dy / d : 0.0;
      jacobians[0][2] = -1.0;
    }
    return true;
  }

 private:
  double x_, y_;
};

// Point-to-circle distance in 3-D as two components, so that |f|^2 is the squared distance:
// the out-of-plane offset h = (p - c).n and the in-plane radial error |q| - r.
struct Circle3dResidual {
  explicit Circle3dResidual(const Eigen::Vector3d& p) : p_(p) {}
  template <typename T>
  bool operator()(const T* c, const T* n, const T* r, T* f) const {
    const T d[3] = {T(p_.x()) - c[0], T(p_.y()) - c[1], T(p_.z()) - c[2]};
    const T h = d[0] * n[0] + d[1] * n[1] + d[2] * n[2];
    const T q[3] = {d[0] - h * n[0], d[1] - h * n[1], d[2] - h * n[2]};
    // The epsilon (1e-30 m^2) keeps the derivative finite for a point on the axis.
    const T rho = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + T(1e-30));
    f[0] = h;
    f[1] = rho - r[0];
    return true;
  }

 private:
  Eigen::Vector3d p_;
};

ceres::Solver::Options solver_options(const CircleFitOptions& options) {
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = options.max_iterations;
  // Tight tolerances: the SE is only honest if r-hat is the minimiser, not a point on the
  // way to it; these problems are tiny, so the extra iterations are free.
  so.function_tolerance = 1e-12;
  so.gradient_tolerance = 1e-14;
  so.parameter_tolerance = 1e-12;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  so.num_threads = 1;
  return so;
}

// Variance of one scalar parameter from ceres::Covariance; NaN when the Jacobian is
// rank-deficient at the solution (the radius is then not identifiable).
double parameter_variance(ceres::Problem& problem, const double* block, int block_size, int index) {
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.num_threads = 1;
  ceres::Covariance covariance(co);
  std::vector<std::pair<const double*, const double*>> blocks = {{block, block}};
  if (!covariance.Compute(blocks, &problem)) return kNaN;
  std::vector<double> cov(static_cast<size_t>(block_size) * block_size);
  if (!covariance.GetCovarianceBlockInTangentSpace(block, block, cov.data())) return kNaN;
  return cov[static_cast<size_t>(index) * block_size + index];
}

// Angle spanned by the points seen from the centre: 2 pi minus the largest angular gap.
double arc_angle(const Eigen::Matrix2Xd& xy, const Eigen::Vector2d& c) {
  std::vector<double> a(static_cast<size_t>(xy.cols()));
  for (Eigen::Index i = 0; i < xy.cols(); ++i) {
    a[static_cast<size_t>(i)] = std::atan2(xy(1, i) - c.y(), xy(0, i) - c.x());
  }
  if (a.size() < 2) return 0.0;
  std::sort(a.begin(), a.end());
  double max_gap = a.front() + 2.0 * kPi - a.back();
  for (size_t i = 1; i < a.size(); ++i) max_gap = std::max(max_gap, a[i] - a[i - 1]);
  return 2.0 * kPi - max_gap;
}

void add_solver_stats(const ceres::Solver::Summary& s, CircleFitSummary* out, bool first) {
  out->termination_type = s.termination_type;
  out->num_iterations += s.num_successful_steps + s.num_unsuccessful_steps;
  if (first) out->initial_cost = s.initial_cost;
  out->final_cost = s.final_cost;
}

// Fills radius/curvature/SE/significance from r, var(r) (unit-variance) and sigma^2.
void set_radius(double r, double var_r, double sigma2, CircleFitSummary* out) {
  out->radius = r;
  out->curvature = 1.0 / r;
  out->sigma_hat = std::sqrt(sigma2);
  out->covariance_ok = std::isfinite(var_r) && std::isfinite(sigma2);
  if (!out->covariance_ok) {
    out->radius_se = out->curvature_se = out->curvature_significance = kNaN;
    return;
  }
  out->radius_se = std::sqrt(std::max(0.0, var_r * sigma2));
  // Delta method: d(1/r)/dr = -1/r^2.
  out->curvature_se = out->radius_se / (r * r);
  out->curvature_significance = out->radius_se > 0.0 ? r / out->radius_se : kInf;
}

// Applies the straightness test to a finished fit; returns true if still kOk.
bool check_significance(double min_z, CircleFitSummary* out) {
  if (!out->covariance_ok) {
    out->status = FitStatus::kDegenerate;
    out->message = "radius not identifiable (rank-deficient covariance): the points are "
                   "consistent with a straight line";
    return false;
  }
  if (out->curvature_significance < min_z) {
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  "curvature %.4g +- %.2g 1/m is not distinguishable from 0 (%.2f SE < %.2f): "
                  "straight needle",
                  out->curvature, out->curvature_se, out->curvature_significance, min_z);
    out->status = FitStatus::kDegenerate;
    out->message = buf;
    return false;
  }
  return true;
}

bool solver_failed(const ceres::Solver::Summary& s, CircleFitSummary* out) {
  if (s.termination_type == ceres::CONVERGENCE) return false;
  out->status = FitStatus::kSolverFailed;
  out->message = std::string("Ceres terminated with ") +
                 ceres::TerminationTypeToString(s.termination_type) + ": " + s.message;
  return true;
}

void fit_joint_3d(const std::vector<Eigen::Vector3d>& pts, const CircleFitOptions& options,
                  CircleFitSummary* out) {
  double c[3] = {out->center.x(), out->center.y(), out->center.z()};
  double n[3] = {out->normal.x(), out->normal.y(), out->normal.z()};
  double r = out->radius;
  ceres::Problem problem;
  ceres::LossFunction* loss = make_loss(options.loss, options.loss_scale);
  for (const auto& p : pts) {
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<Circle3dResidual, 2, 3, 3, 1>(new Circle3dResidual(p)),
        loss, c, n, &r);
  }
  problem.SetManifold(n, new ceres::SphereManifold<3>());
  ceres::Solver::Summary s;
  ceres::Solve(solver_options(options), &problem, &s);
  add_solver_stats(s, out, false);
  if (solver_failed(s, out)) return;

  const Eigen::Vector3d center(c[0], c[1], c[2]);
  Eigen::Vector3d normal = Eigen::Vector3d(n[0], n[1], n[2]).normalized();
  if (normal.dot(out->plane.normal) < 0.0) normal = -normal;  // keep the plane's orientation
  // r < 0 would describe the same circle but break the r > 0 contract; it is not reachable
  // from a positive start, so treat it as a failure rather than flip it silently.
  if (!(r > 0.0) || !std::isfinite(r) || !center.allFinite()) {
    out->status = FitStatus::kSolverFailed;
    out->message = "joint 3-D fit left the valid region (r <= 0 or non-finite)";
    return;
  }

  std::vector<double> sq(pts.size());
  double ssr = 0.0;
  // In-plane basis of the refined plane, for the arc angle.
  const Eigen::Vector3d e1 = (out->plane.u - out->plane.u.dot(normal) * normal).normalized();
  const Eigen::Vector3d e2 = normal.cross(e1);
  Eigen::Matrix2Xd xy(2, static_cast<Eigen::Index>(pts.size()));
  for (size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector3d d = pts[i] - center;
    const double h = d.dot(normal);
    const Eigen::Vector3d q = d - h * normal;
    const double e = q.norm() - r;
    sq[i] = h * h + e * e;
    ssr += sq[i];
    xy(0, static_cast<Eigen::Index>(i)) = d.dot(e1);
    xy(1, static_cast<Eigen::Index>(i)) = d.dot(e2);
  }
  out->center = center;
  out->normal = normal;
  out->rms_residual = std::sqrt(ssr / static_cast<double>(pts.size()));
  out->arc_angle = arc_angle(xy, Eigen::Vector2d::Zero());
  const double var_r = parameter_variance(problem, &r, 1, 0);
  const double sigma2 = residual_variance(sq, loss, 2, 6);
  set_radius(r, var_r, sigma2, out);
  if (!std::isfinite(sigma2) && options.loss != RobustLoss::kNone) {
    out->status = FitStatus::kSolverFailed;
    out->message = "robust loss scale leaves no effective inliers: SE undefined";
    return;
  }
  check_significance(options.min_curvature_significance, out);
}

std::string fmt_double(const char* format, double value) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, value);
  return buf;
}

}  // namespace

// --- enums --------------------------------------------------------------------------------

const char* to_string(FitStatus status) {
  switch (status) {
    case FitStatus::kOk:
      return "OK";
    case FitStatus::kTooFewPoints:
      return "TOO_FEW_POINTS";
    case FitStatus::kDegenerate:
      return "DEGENERATE";
    case FitStatus::kSolverFailed:
      return "SOLVER_FAILED";
  }
  return "UNKNOWN";
}

const char* to_string(RobustLoss loss) {
  switch (loss) {
    case RobustLoss::kNone:
      return "NONE";
    case RobustLoss::kHuber:
      return "HUBER";
    case RobustLoss::kCauchy:
      return "CAUCHY";
  }
  return "UNKNOWN";
}

const char* to_string(FitMethod method) {
  switch (method) {
    case FitMethod::kPlaneThenCircle:
      return "PLANE_THEN_CIRCLE";
    case FitMethod::kJoint3d:
      return "JOINT_3D";
  }
  return "UNKNOWN";
}

bool CircleFitOptions::IsValid(std::string* why) const {
  auto fail = [why](const std::string& msg) {
    if (why != nullptr) *why = msg;
    return false;
  };
  if (method != FitMethod::kPlaneThenCircle && method != FitMethod::kJoint3d) {
    return fail("method: unknown FitMethod value");
  }
  if (loss != RobustLoss::kNone && loss != RobustLoss::kHuber && loss != RobustLoss::kCauchy) {
    return fail("loss: unknown RobustLoss value");
  }
  if (!(loss_scale > 0.0) || !std::isfinite(loss_scale)) {
    return fail("loss_scale must be finite and > 0 (m), got " + fmt_double("%g", loss_scale));
  }
  if (min_points < 4) {
    return fail("min_points must be >= 4 (the SE needs n - 3 > 0 degrees of freedom), got " +
                std::to_string(min_points));
  }
  if (max_iterations < 1) {
    return fail("max_iterations must be >= 1, got " + std::to_string(max_iterations));
  }
  if (!(min_curvature_significance >= 0.0) || !std::isfinite(min_curvature_significance)) {
    return fail("min_curvature_significance must be finite and >= 0, got " +
                fmt_double("%g", min_curvature_significance));
  }
  return true;
}

// --- plane --------------------------------------------------------------------------------

PlaneFit fit_plane(const std::vector<Eigen::Vector3d>& points) {
  PlaneFit plane;
  std::vector<const Eigen::Vector3d*> good;
  good.reserve(points.size());
  for (const auto& p : points) {
    if (p.allFinite()) {
      good.push_back(&p);
    } else {
      ++plane.num_nonfinite_dropped;
    }
  }
  plane.num_points = static_cast<int>(good.size());
  if (good.size() < 3) {
    plane.status = FitStatus::kTooFewPoints;
    plane.message = "a plane needs 3 finite points, got " + std::to_string(good.size());
    return plane;
  }
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto* p : good) centroid += *p;
  centroid /= static_cast<double>(good.size());
  Eigen::MatrixX3d centred(static_cast<Eigen::Index>(good.size()), 3);
  for (size_t i = 0; i < good.size(); ++i) {
    centred.row(static_cast<Eigen::Index>(i)) = (*good[i] - centroid).transpose();
  }
  Eigen::JacobiSVD<Eigen::MatrixX3d> svd(centred, Eigen::ComputeFullV);
  const Eigen::Vector3d sv = svd.singularValues();
  const Eigen::Matrix3d V = svd.matrixV();
  plane.centroid = centroid;
  plane.singular_values = sv;
  plane.u = V.col(0);
  plane.v = V.col(1);
  plane.normal = plane.u.cross(plane.v).normalized();
  plane.rms_out_of_plane = sv(2) / std::sqrt(static_cast<double>(good.size()));
  if (!(sv(0) > 0.0)) {
    plane.status = FitStatus::kDegenerate;
    plane.message = "all points coincide";
  } else if (sv(1) <= kCollinearRatio * sv(0)) {
    plane.status = FitStatus::kDegenerate;
    plane.message = "points are collinear: no plane (a straight needle has curvature 0)";
  } else {
    plane.status = FitStatus::kOk;
  }
  return plane;
}

Eigen::Matrix2Xd project_to_plane(const PlaneFit& plane, const std::vector<Eigen::Vector3d>& points) {
  Eigen::Matrix2Xd xy(2, static_cast<Eigen::Index>(points.size()));
  for (size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d d = points[i] - plane.centroid;
    xy(0, static_cast<Eigen::Index>(i)) = d.dot(plane.u);
    xy(1, static_cast<Eigen::Index>(i)) = d.dot(plane.v);
  }
  return xy;
}

Eigen::Vector3d plane_to_world(const PlaneFit& plane, const Eigen::Vector2d& xy) {
  return plane.centroid + xy.x() * plane.u + xy.y() * plane.v;
}

// --- Pratt --------------------------------------------------------------------------------

AlgebraicCircle fit_circle_pratt(const Eigen::Matrix2Xd& xy_in) {
  AlgebraicCircle out;
  std::vector<Eigen::Index> cols;
  for (Eigen::Index i = 0; i < xy_in.cols(); ++i) {
    if (xy_in.col(i).allFinite()) cols.push_back(i);
  }
  if (cols.size() < 3) return out;
  const double n = static_cast<double>(cols.size());
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (auto i : cols) mean += xy_in.col(i);
  mean /= n;
  // Centre and scale to unit RMS radius: the 4x4 moment matrix mixes z ~ x^2 with 1, and
  // would otherwise be badly conditioned for coordinates far from 1 m.
  double ms = 0.0;
  for (auto i : cols) ms += (xy_in.col(i) - mean).squaredNorm();
  const double scale = std::sqrt(ms / n);
  if (!(scale > 0.0)) return out;

  Eigen::Matrix4d M = Eigen::Matrix4d::Zero();
  for (auto i : cols) {
    const Eigen::Vector2d p = (xy_in.col(i) - mean) / scale;
    const Eigen::Vector4d z(p.squaredNorm(), p.x(), p.y(), 1.0);
    M.noalias() += z * z.transpose();
  }
  M /= n;

  // Minimise a^T M a subject to a^T N a = 1 with N the Pratt constraint matrix. With
  // a = M^{-1/2} w this becomes the symmetric eigenproblem M^{1/2} N^{-1} M^{1/2} w = eta w;
  // by Sylvester's law it has 3 positive and 1 negative eigenvalue, and the fit is the
  // eigenvector of the smallest positive one (eta = the algebraic cost).
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> es(M);
  const Eigen::Vector4d lam = es.eigenvalues();  // ascending
  Eigen::Vector4d a;
  if (lam(0) <= 1e-14 * lam(3)) {
    a = es.eigenvectors().col(0);  // the points fit a circle or line exactly
  } else {
    const Eigen::Matrix4d V = es.eigenvectors();
    const Eigen::Matrix4d sqrtM = V * lam.cwiseSqrt().asDiagonal() * V.transpose();
    const Eigen::Matrix4d isqrtM = V * lam.cwiseSqrt().cwiseInverse().asDiagonal() * V.transpose();
    Eigen::Matrix4d Ninv = Eigen::Matrix4d::Zero();
    Ninv(0, 3) = Ninv(3, 0) = -0.5;
    Ninv(1, 1) = Ninv(2, 2) = 1.0;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> es2(sqrtM * Ninv * sqrtM);
    int best = -1;
    for (int k = 0; k < 4; ++k) {
      if (es2.eigenvalues()(k) > 0.0) {
        best = k;
        break;  // ascending order: the first positive is the smallest positive
      }
    }
    if (best < 0) return out;
    a = isqrtM * es2.eigenvectors().col(best);
  }
  const double constraint = a(1) * a(1) + a(2) * a(2) - 4.0 * a(0) * a(3);
  if (!(constraint > 0.0)) return out;
  a /= std::sqrt(constraint);
  out.ok = true;
  out.curvature = 2.0 * std::abs(a(0)) / scale;
  if (a(0) == 0.0) {
    out.radius = kInf;
    return out;
  }
  out.center = mean + scale * Eigen::Vector2d(-a(1) / (2.0 * a(0)), -a(2) / (2.0 * a(0)));
  out.radius = scale / (2.0 * std::abs(a(0)));
  return out;
}

// --- circle -------------------------------------------------------------------------------

namespace {

// Validates the options and drops non-finite points; false when `out` is already final.
bool prepare(const std::vector<Eigen::Vector3d>& points, const CircleFitOptions& options,
             std::vector<Eigen::Vector3d>& pts, CircleFitSummary& out) {
  out.method = options.method;
  out.loss = options.loss;
  out.loss_scale = options.loss_scale;
  std::string why;
  if (!options.IsValid(&why)) {
    out.status = FitStatus::kSolverFailed;
    out.message = "invalid options: " + why;
    return false;
  }

  pts.reserve(points.size());
  for (const auto& p : points) {
    if (p.allFinite()) {
      pts.push_back(p);
    } else {
      ++out.num_nonfinite_dropped;
    }
  }
  out.num_points = static_cast<int>(pts.size());
  if (out.num_points < options.min_points) {
    out.status = FitStatus::kTooFewPoints;
    out.message = "need " + std::to_string(options.min_points) + " finite points, got " +
                  std::to_string(out.num_points);
    return false;
  }

  return true;
}

// The 2-D stage on out.plane (which must be kOk): projection, Pratt, geometric (cx, cy, r).
void fit_projected(const std::vector<Eigen::Vector3d>& pts, const CircleFitOptions& options,
                   CircleFitSummary& out) {
  out.normal = out.plane.normal;
  const Eigen::Matrix2Xd xy = project_to_plane(out.plane, pts);
  const double span = xy.row(0).maxCoeff() - xy.row(0).minCoeff();

  const AlgebraicCircle pratt = fit_circle_pratt(xy);
  out.algebraic_radius = pratt.radius;
  if (!pratt.ok) {
    out.status = FitStatus::kDegenerate;
    out.message = "algebraic circle fit has no solution";
    return;
  }
  if (pratt.curvature * span < kStraightCurvatureTimesSpan) {
    out.status = FitStatus::kDegenerate;
    out.curvature = pratt.curvature;
    out.radius = pratt.radius;
    out.message = "points lie on a straight line (algebraic curvature " +
                  fmt_double("%.3g", pratt.curvature) + " 1/m)";
    return;
  }

  // Geometric fit in the plane on (cx, cy, r).
  double p[3] = {pratt.center.x(), pratt.center.y(), pratt.radius};
  ceres::Problem problem;
  ceres::LossFunction* loss = make_loss(options.loss, options.loss_scale);
  for (Eigen::Index i = 0; i < xy.cols(); ++i) {
    problem.AddResidualBlock(new CircleResidual(xy(0, i), xy(1, i)), loss, p);
  }
  ceres::Solver::Summary s;
  ceres::Solve(solver_options(options), &problem, &s);
  add_solver_stats(s, &out, true);
  const double r = std::abs(p[2]);  // (c, -r) describes the same circle
  const Eigen::Vector2d c2(p[0], p[1]);
  if (std::isfinite(r) && r > kMaxRadiusOverSpan * span) {
    out.status = FitStatus::kDegenerate;
    out.radius = r;
    out.curvature = 1.0 / r;
    out.message = "geometric fit ran off to r = " + fmt_double("%.3g", r) +
                  " m: the points are consistent with a straight line";
    return;
  }
  const bool hard_failure = s.termination_type != ceres::CONVERGENCE &&
                            s.termination_type != ceres::NO_CONVERGENCE;
  if (hard_failure || !std::isfinite(r) || !c2.allFinite() || !(r > 0.0)) {
    if (!solver_failed(s, &out)) {
      out.status = FitStatus::kSolverFailed;
      out.message = "circle fit returned a non-finite or zero radius";
    }
    return;
  }

  std::vector<double> sq(static_cast<size_t>(xy.cols()));
  double ssr = 0.0;
  Eigen::Matrix3d info = Eigen::Matrix3d::Zero();  // sum rho' J^T J, as ceres::Covariance sees it
  for (Eigen::Index i = 0; i < xy.cols(); ++i) {
    const Eigen::Vector2d d = xy.col(i) - c2;
    const double dn = d.norm();
    const double e = dn - r;
    sq[static_cast<size_t>(i)] = e * e;
    ssr += e * e;
    double rho[3];
    evaluate_loss(loss, e * e, rho);
    const Eigen::Vector3d J = dn > 0.0 ? Eigen::Vector3d(-d.x() / dn, -d.y() / dn, -1.0)
                                       : Eigen::Vector3d(0.0, 0.0, -1.0);
    info.noalias() += rho[1] * J * J.transpose();
  }
  out.center = plane_to_world(out.plane, c2);
  out.rms_residual = std::sqrt(ssr / static_cast<double>(xy.cols()));
  out.arc_angle = arc_angle(xy, c2);
  // Near-straight points make (cx, cy, r) unidentifiable; ceres::Covariance would refuse
  // too, but logs an error each time. Its DENSE_SVD limit is 1e-14 on this ratio.
  const Eigen::Vector3d lam = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(info).eigenvalues();
  const bool identifiable = lam(0) >= 1e-13 * lam(2) && lam(2) > 0.0;
  const double var_r = identifiable ? parameter_variance(problem, p, 3, 2) : kNaN;
  const double sigma2 = residual_variance(sq, loss, 1, 3);
  set_radius(r, var_r, sigma2, &out);
  if (!std::isfinite(sigma2) && options.loss != RobustLoss::kNone) {
    out.status = FitStatus::kSolverFailed;
    out.message = "robust loss scale leaves no effective inliers: SE undefined";
    return;
  }
  out.status = FitStatus::kOk;
  // A straight line is approached only as r -> infinity, so on near-straight data the
  // solver may run out of iterations on a flat valley: that is a straight needle, not a
  // solver failure, if the curvature reached is insignificant.
  if (!check_significance(options.min_curvature_significance, &out)) return;
  if (solver_failed(s, &out)) return;

}

}  // namespace

CircleFitSummary fit_circle(const std::vector<Eigen::Vector3d>& points,
                            const CircleFitOptions& options) {
  CircleFitSummary out;
  std::vector<Eigen::Vector3d> pts;
  if (!prepare(points, options, pts, out)) return out;
  out.plane = fit_plane(pts);
  if (out.plane.status != FitStatus::kOk) {
    out.status = out.plane.status;
    out.message = "plane fit: " + out.plane.message;
    if (out.plane.status == FitStatus::kDegenerate) {
      out.curvature = 0.0;  // exactly straight: the honest answer, with an undefined radius
      out.radius = kInf;
    }
    return out;
  }
  fit_projected(pts, options, out);
  if (out.ok() && options.method == FitMethod::kJoint3d) fit_joint_3d(pts, options, &out);
  return out;
}

CircleFitSummary fit_circle_in_plane(const PlaneFit& plane,
                                     const std::vector<Eigen::Vector3d>& points,
                                     const CircleFitOptions& options) {
  CircleFitSummary out;
  std::vector<Eigen::Vector3d> pts;
  if (!prepare(points, options, pts, out)) return out;
  out.method = FitMethod::kPlaneThenCircle;
  if (plane.status != FitStatus::kOk) {
    out.status = FitStatus::kDegenerate;
    out.message = "the given plane is not a valid fit (" + std::string(to_string(plane.status)) +
                  ")";
    return out;
  }
  out.plane = plane;
  fit_projected(pts, options, out);
  return out;
}

// --- reports ------------------------------------------------------------------------------

std::string CircleFitSummary::BriefReport() const {
  char buf[320];
  std::snprintf(buf, sizeof buf,
                "Circle fit: %s, r = %.5g +- %.2g m, kappa = %.5g +- %.2g 1/m, n = %d, "
                "rms = %.3g m, %s after %d iterations",
                to_string(status), radius, radius_se, curvature, curvature_se, num_points,
                rms_residual, ceres::TerminationTypeToString(termination_type), num_iterations);
  std::string s = buf;
  if (status != FitStatus::kOk && !message.empty()) s += " (" + message + ")";
  return s;
}

std::string CircleFitSummary::FullReport() const {
  std::ostringstream o;
  auto row = [&o](const char* name, const std::string& value) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%-28s", name);
    o << buf << value << '\n';
  };
  auto num = [](double v, const char* unit) { return fmt_double("%.9g", v) + " " + unit; };
  auto vec = [](const Eigen::Vector3d& v) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "(%.6g, %.6g, %.6g)", v.x(), v.y(), v.z());
    return std::string(buf);
  };
  o << "\nCurvature fit report\n--------------------\n";
  row("Status", to_string(status));
  if (!message.empty()) row("Message", message);
  row("Method", to_string(method));
  row("Robust loss", std::string(to_string(loss)) + " (scale " + num(loss_scale, "m") + ")");
  row("Points used", std::to_string(num_points));
  row("Non-finite points dropped", std::to_string(num_nonfinite_dropped));
  o << "\nPlane\n";
  row("  centroid", vec(plane.centroid) + " m");
  row("  normal", vec(plane.normal));
  row("  singular values", vec(plane.singular_values) + " m");
  row("  RMS out-of-plane", num(plane.rms_out_of_plane, "m"));
  o << "\nCircle\n";
  row("  radius", num(radius, "m"));
  row("  radius SE", num(radius_se, "m"));
  row("  curvature", num(curvature, "1/m"));
  row("  curvature SE", num(curvature_se, "1/m"));
  row("  curvature / SE", fmt_double("%.4g", curvature_significance));
  row("  centre", vec(center) + " m");
  row("  normal", vec(normal));
  row("  arc angle", num(arc_angle, "rad"));
  row("  RMS geometric residual", num(rms_residual, "m"));
  row("  sigma hat", num(sigma_hat, "m"));
  row("  algebraic (Pratt) radius", num(algebraic_radius, "m"));
  o << "\nSolver\n";
  row("  termination", ceres::TerminationTypeToString(termination_type));
  row("  iterations", std::to_string(num_iterations));
  row("  initial cost", fmt_double("%.9g", initial_cost));
  row("  final cost", fmt_double("%.9g", final_cost));
  row("  covariance", covariance_ok ? "ok" : "unavailable");
  return o.str();
}

}  // namespace pliant::curvature_fit
