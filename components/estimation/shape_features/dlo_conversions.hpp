#pragma once
// Conversions between the DLO shape-servoing IDL samples (idl/dlo.idl, idl/shape_servo.idl)
// and the Eigen types of the pure libraries. Shared by the shape_features,
// interaction_matrix, shape_servo and dlo_metrics components (one copy, here).

#include "estimation/shape_features/contour.hpp"
#include "pliant/idl/dlo_traits.hpp"
#include "pliant/idl/shape_servo_traits.hpp"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace pliant::dlo {

using Pose6d = Eigen::Matrix<double, 6, 1>;

/// Points of a Contour2D as a K x 2 contour (px). Returns false (and *why) unless quality is
/// CONTOUR_OK, there are >= 2 points and all are finite.
bool contour_from_msg(const sensing::Contour2D& msg, Contour* out, std::string* why);
/// [x1 y1 theta1 x2 y2 theta2] (m, rad) of a DualGripperState's poses.
Pose6d pose_from_msg(const actuation::DualGripperState& msg);
/// Velocity command sample from a 6-vector (m/s, rad/s).
void fill_command(const Pose6d& v, actuation::DualGripperCommand* cmd);
Eigen::VectorXd vector_from(const std::vector<double>& v);
std::vector<double> to_std(const Eigen::VectorXd& v);
/// Row-major rows x cols matrix of an InteractionMatrix sample; empty if !valid or sizes mismatch.
Eigen::MatrixXd matrix_from_msg(const estimation::InteractionMatrix& msg);

}  // namespace pliant::dlo
