#pragma once
// A synthetic, nonlinear cable-like plant for tests and evaluations of the shape-servoing
// libraries (NOT a physical model; the physical one is components/models/cable). Pure Eigen.
//
// The centreline is the cubic Hermite curve between the two gripper positions p1, p2 with end
// tangents stiffness * |p2 - p1| * (cos theta_i, sin theta_i), resampled to K points equally
// spaced in arc length, then imaged by an unknown similarity camera (uncalibrated):
// u = u0 + f (cos a x - sin a y), v = v0 - f (sin a x + cos a y) (image y down). The map from
// the 6 gripper DOF to the contour is smooth and strongly nonlinear in the angles, which is
// what the interaction-matrix estimators have to track.

#include "estimation/interaction_matrix/interaction_estimator.hpp"

#include <Eigen/Core>

namespace pliant::dlo {

struct SyntheticPlant {
  int points = 100;            // K
  double stiffness = 1.0;      // tangent length / chord length
  double focal_px_per_m = 1500.0;
  double camera_angle = 0.1;   // rad
  double u0 = 968.0, v0 = 1100.0;  // px

  /// K x 2 contour (px) for gripper poses [x1 y1 theta1 x2 y2 theta2] (m, rad). Throws
  /// std::invalid_argument if the grippers coincide.
  Eigen::Matrix<double, Eigen::Dynamic, 2> contour(const Vector6& pose) const;
  /// Finite-difference Jacobian d(stacked contour)/d(pose) (2K x 6), px/m and px/rad.
  Eigen::MatrixXd contour_jacobian(const Vector6& pose, double h = 1e-6) const;
};

}  // namespace pliant::dlo
