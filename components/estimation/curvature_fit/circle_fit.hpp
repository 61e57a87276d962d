#pragma once
// Needle-curvature identification by circle fitting (seed 000, ch. VI, "Curvature
// identification"): a bevel-tip needle inserted without rotation follows a planar arc of
// constant curvature. Fit a plane to the 3-D tip points, project them onto it, and fit a
// circle; kappa = 1/r is the model curvature used by the EKF and the steering law.
//
// Pure library (Eigen + Ceres, no DDS). Units: metres throughout (points, radii, centres,
// residuals, loss scale); curvature in 1/m; angles in rad. See README.md in this folder
// for the method, the choice of loss, and what the standard errors mean.

#include <ceres/types.h>

#include <Eigen/Core>
#include <limits>
#include <string>
#include <vector>

namespace pliant::curvature_fit {

enum class FitStatus {
  kOk,
  kTooFewPoints,  // fewer finite points than CircleFitOptions::min_points
  kDegenerate,    // coincident or collinear points, or curvature not distinguishable from 0
                  // (a straight needle): the radius/centre are then not meaningful
  kSolverFailed,  // Ceres did not converge, failed, or the options were invalid
};
const char* to_string(FitStatus status);

enum class RobustLoss {
  kNone,    // plain least squares
  kHuber,   // quadratic within loss_scale, linear beyond (convex)
  kCauchy,  // log(1 + (d/loss_scale)^2): influence of gross outliers decays to 0
};
const char* to_string(RobustLoss loss);

enum class FitMethod {
  // The published protocol: SVD plane, projection, 2-D circle on (cx, cy, r).
  kPlaneThenCircle,
  // The above as the initial guess, then one 3-D least-squares problem over centre (3),
  // unit normal (2, on the sphere) and r, with residuals (out-of-plane, in-plane radial)
  // per point, robust loss on the point-to-circle distance. It makes the plane robust too.
  kJoint3d,
};
const char* to_string(FitMethod method);

struct CircleFitOptions {
  FitMethod method = FitMethod::kPlaneThenCircle;
  // Cauchy at 5 mm. For tracker noise of 1 mm (Aurora spec) to 3 mm (the reference
  // simulations) inliers sit well inside the scale, so r-hat loses < 1 % (1 mm) to ~6 % (3 mm)
  // of least-squares precision; a point 20 mm off pulls like a 1.2 mm residual (Huber at the
  // same scale: 5 mm, i.e. only 4x less than least squares). Cauchy is not convex, but the
  // Pratt start is inside the basin for the arcs of interest. See README for the numbers.
  RobustLoss loss = RobustLoss::kCauchy;
  double loss_scale = 0.005;  // m; residual size where the robust loss departs from L2
  int min_points = 10;        // finite points required (>= 4: the SE needs n - 3 > 0)
  int max_iterations = 100;   // Ceres iterations per solve
  // A fit is kDegenerate ("straight") unless kappa_hat / SE(kappa_hat) >= this. For straight
  // needles (150 mm, 1-3 mm noise, 2000 simulated insertions) the statistic behaves like a
  // slightly heavy-tailed |N(0,1)|: 99th percentile 2.8, P(> 4) ~ 1e-3. The reference needle
  // (r = 12.1 cm) scores ~ 90 at 1 mm and ~ 30 at 3 mm noise.
  double min_curvature_significance = 4.0;

  // False (and *why names the field) when an option is out of range.
  bool IsValid(std::string* why) const;
};

// Least-squares plane through 3-D points: centroid plus the SVD of the centred points.
struct PlaneFit {
  FitStatus status = FitStatus::kTooFewPoints;  // kOk, kTooFewPoints (< 3), kDegenerate
  std::string message;                          // why, when status != kOk
  int num_points = 0;                           // finite points used
  int num_nonfinite_dropped = 0;
  Eigen::Vector3d centroid = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  // Orthonormal, right-handed (u x v = normal). u is the direction of largest spread
  // (along the insertion for an arc shorter than a half circle), v the second.
  Eigen::Vector3d u = Eigen::Vector3d::UnitX();
  Eigen::Vector3d v = Eigen::Vector3d::UnitY();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d singular_values = Eigen::Vector3d::Zero();  // of the centred n x 3 matrix, m
  double rms_out_of_plane = std::numeric_limits<double>::quiet_NaN();  // m
};

// Non-finite points are ignored (and counted). kDegenerate when all points coincide or lie
// on a line to within 1e-9 of their extent: the plane is then undefined.
PlaneFit fit_plane(const std::vector<Eigen::Vector3d>& points);

// In-plane coordinates ((p - centroid).u, (p - centroid).v), one column per point (m).
Eigen::Matrix2Xd project_to_plane(const PlaneFit& plane, const std::vector<Eigen::Vector3d>& points);
// Inverse of project_to_plane for a point of the plane.
Eigen::Vector3d plane_to_world(const PlaneFit& plane, const Eigen::Vector2d& xy);

// Pratt's algebraic circle fit (1987): minimises sum (A z + B x + C y + D)^2, z = x^2 + y^2,
// subject to B^2 + C^2 - 4AD = 1. Unlike Kasa's fit it is not biased towards small circles
// on short arcs, and a line (A = 0) is a regular solution, so a straight input gives
// curvature ~ 0 instead of a huge, noisy radius. Used as the initial guess.
struct AlgebraicCircle {
  bool ok = false;  // false for fewer than 3 points or all points coincident/non-finite
  Eigen::Vector2d center = Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  double radius = std::numeric_limits<double>::quiet_NaN();  // m; +inf for an exact line
  double curvature = std::numeric_limits<double>::quiet_NaN();  // 1/m, >= 0
};
AlgebraicCircle fit_circle_pratt(const Eigen::Matrix2Xd& xy);

struct CircleFitSummary {
  FitStatus status = FitStatus::kTooFewPoints;
  std::string message;  // why, when status != kOk
  FitMethod method = FitMethod::kPlaneThenCircle;
  RobustLoss loss = RobustLoss::kCauchy;
  double loss_scale = 0.0;  // m

  int num_points = 0;  // finite points used
  int num_nonfinite_dropped = 0;

  PlaneFit plane;  // the SVD plane (for kJoint3d: the initial plane)

  // The circle, world frame. Set whenever a geometric fit ran, including kDegenerate
  // results that failed the significance test: curvature +- curvature_se then bounds how
  // bent a "straight" needle can be.
  Eigen::Vector3d center = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  Eigen::Vector3d normal = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  double radius = std::numeric_limits<double>::quiet_NaN();        // m
  double radius_se = std::numeric_limits<double>::quiet_NaN();     // m
  double curvature = std::numeric_limits<double>::quiet_NaN();     // 1/m, = 1/radius
  double curvature_se = std::numeric_limits<double>::quiet_NaN();  // 1/m, = radius_se/radius^2
  double curvature_significance = std::numeric_limits<double>::quiet_NaN();  // kappa / SE

  // Plain (non-robust) RMS point-to-circle distance: in-plane for kPlaneThenCircle, 3-D for
  // kJoint3d. Large values mean the path is not one circular arc.
  double rms_residual = std::numeric_limits<double>::quiet_NaN();  // m
  // Per-axis residual SD behind the SE: sqrt(SSR / (dof)) for the plain loss, Huber's
  // M-estimator generalisation for robust losses (see README).
  double sigma_hat = std::numeric_limits<double>::quiet_NaN();  // m
  double arc_angle = std::numeric_limits<double>::quiet_NaN();  // rad, angle the points span
  double algebraic_radius = std::numeric_limits<double>::quiet_NaN();  // Pratt start, m

  ceres::TerminationType termination_type = ceres::FAILURE;
  int num_iterations = 0;  // successful + unsuccessful Ceres steps (all solves)
  double initial_cost = std::numeric_limits<double>::quiet_NaN();
  double final_cost = std::numeric_limits<double>::quiet_NaN();
  bool covariance_ok = false;

  bool ok() const { return status == FitStatus::kOk; }
  // One line, in the spirit of ceres::Solver::Summary::BriefReport().
  std::string BriefReport() const;
  // Multi-line table of everything above.
  std::string FullReport() const;
};

// Fits a circle to 3-D points; see FitMethod. Non-finite points are dropped and counted.
// radius_se is the standard error of r from ceres::Covariance at the solution, scaled by the
// residual variance (SSR/(n-3) for the plain loss): it describes the scatter of r-hat over
// repeated insertions of the *same* needle path with independent tracker noise. It does not
// include systematic errors (tracker distortion, a non-circular path).
CircleFitSummary fit_circle(const std::vector<Eigen::Vector3d>& points,
                            const CircleFitOptions& options = CircleFitOptions());

// The 2-D stage alone, in a given plane (kOk, e.g. fitted to a longer record that contains
// these points): project, Pratt, geometric (cx, cy, r). Use it when the points alone do not
// pin down the plane (a short or nearly straight stretch: the SVD normal then follows the
// noise). options.method is ignored; summary.plane is `plane` as given.
CircleFitSummary fit_circle_in_plane(const PlaneFit& plane,
                                     const std::vector<Eigen::Vector3d>& points,
                                     const CircleFitOptions& options = CircleFitOptions());

}  // namespace pliant::curvature_fit
