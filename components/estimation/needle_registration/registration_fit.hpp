#pragma once
// Tracker-to-entry registration of the needle bench (issue 14): the insertion unit visits
// known encoder poses (carriage depth, shaft angle) carrying a fixture coil at a known,
// off-axis mount on its rotation stage; the tracked coil poses (tracker frame) and the poses
// the encoders say the coil had (task frame) give the rigid transform T_tracker<-task.
// Pure library (Eigen + Ceres), no DDS; the needle_registration component binds it.
//
// Model, per station i (the unit standing still at encoder depth d_i, angle th_i):
//   fixture in the task frame   F_i = Trans(0, 0, d_i) Rz(th_i) M    (M: the mount, a design value)
//   tracked coil centre         p_i = R F_i.t + t + e_p
//   tracked coil axis (5-DOF)   a_i = R F_i.R z  + e_a
// The fit: a closed-form Kabsch start from the centres, then Ceres over (rotation
// perturbation about the tracker axes, translation) with position and axis residuals, each
// group whitened by its own residual RMS (re-estimated once: the field distortion makes the
// position scatter larger than the device's white noise), under a Huber loss. Standard
// errors from the Ceres covariance of that whitened problem.
//
// Conventions as the magnetic_tracker's `registration`: x y z (mm), roll pitch yaw (deg),
// R = Rz(yaw) Ry(pitch) Rx(roll), p_tracker = R p_task + t.
#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace pliant::needle_registration {

/// From x y z (mm) roll pitch yaw (deg). Throws std::invalid_argument("<what>: ...") for a
/// wrong size or a non-finite value.
Eigen::Isometry3d pose_from_mm_deg(const std::vector<double>& v, const std::string& what);
/// The inverse: x y z (mm) roll pitch yaw (deg).
std::array<double, 6> mm_deg_from_pose(const Eigen::Isometry3d& T);

/// The fixture coil in the task frame at encoder depth (m) and shaft angle (rad): the coil
/// rides on the carriage (+z of the task frame) and turns with the rotation stage about it.
Eigen::Isometry3d fixture_in_task(const Eigen::Isometry3d& mount, double depth, double angle);

/// One station: the unit at rest, the mean of its tracked fixture frames.
struct Station {
  double depth = 0.0;  ///< m, insertion encoder
  double angle = 0.0;  ///< rad, shaft encoder
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< m, mean coil centre, tracker frame
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();     ///< unit, mean coil axis, tracker frame
  int frames = 0;
};

struct FitOptions {
  int min_stations = 4;
  /// The stations' fixture centres (task frame) must span at least this in their second
  /// principal direction (RMS distance from the best line), m: collinear or coincident
  /// centres leave the rotation about that line to the axes alone.
  double min_spread = 0.005;
  double huber_scale = 2.0;  ///< whitened residual where the loss turns linear
  bool IsValid(std::string* why = nullptr) const;
};

struct Fit {
  Eigen::Isometry3d tracker_from_task = Eigen::Isometry3d::Identity();
  Eigen::Vector3d translation_se = Eigen::Vector3d::Zero();  ///< m, per tracker axis
  Eigen::Vector3d rotation_se = Eigen::Vector3d::Zero();     ///< rad, small rotation about each tracker axis
  double position_rms = 0.0;       ///< m, RMS of |station position residual|
  double axis_rms = 0.0;           ///< rad, RMS of the station axis angle residual
  double max_position_residual = 0.0;  ///< m
  int stations = 0;
  int iterations = 0;  ///< Ceres iterations (both passes)
};

/// Throws std::invalid_argument naming the problem: fewer than min_stations stations, a
/// non-finite or zero-length input, centres all at one point or on one line (degenerate),
/// a fit that does not converge.
Fit fit_registration(const std::vector<Station>& stations, const Eigen::Isometry3d& mount,
                     const FitOptions& options = {});

}  // namespace pliant::needle_registration
