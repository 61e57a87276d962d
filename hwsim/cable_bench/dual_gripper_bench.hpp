#pragma once
// Cable bench physics (pure, no DDS): two velocity-commanded planar grippers holding a cable
// (models/cable PlanarCable, quasi-static elastica solved each step with warm start), with
// velocity and workspace limits, a command watchdog, and random reachable targets.
//
// Each step(dt): the commanded velocities (zero when the last command is older than
// command_timeout) are clipped to the velocity limits, integrated over dt, clipped to the
// workspace box; the cable is re-solved from the previous shape. If the new ends are
// infeasible (farther apart than the cable allows) or the solve fails, the grippers stay
// where they were for this step (a taut cable stops the arms) and the step counts as
// saturated. Velocities reported = the pose change actually made / dt.

#include <cstdint>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "models/cable/planar_cable.hpp"

namespace pliant::hwsim {

using cable::GripperPose;

struct DualGripperOptions {
  cable::CableOptions cable;                       ///< length, segments, stiffness, solver
  GripperPose left_start{-0.17, 0.0, 0.6};         ///< m, m, rad
  GripperPose right_start{0.17, 0.0, -0.6};        ///< m, m, rad
  double max_linear_speed = 0.05;                  ///< m/s per axis
  double max_angular_speed = 0.5;                  ///< rad/s
  double workspace_half_x = 0.35;                  ///< m, |x| <= this for both grippers
  double workspace_half_y = 0.25;                  ///< m, |y| <= this
  double max_abs_theta = 3.14159265358979323846;   ///< rad, |theta| <= this
  double command_timeout = 0.2;                    ///< s: older command -> zero velocity
  bool IsValid(std::string* why) const;
};

/// A drawn target: gripper poses and the cable shape reached from the start by a straight
/// motion in pose space (continuation, so it is the shape the cable really takes there).
struct CableTarget {
  GripperPose left, right;
  std::vector<Eigen::Vector2d> centreline;  ///< m, K points, left end first
  double energy = 0.0;                       ///< J, bending energy of that shape
  int attempts = 0;                          ///< draws needed
};

class DualGripperBench {
 public:
  /// Throws std::invalid_argument on bad options or when the start poses give no cable shape.
  explicit DualGripperBench(const DualGripperOptions& options);

  /// Velocity command (m/s, m/s, rad/s) received at time t (s, bench clock). Non-finite
  /// components are treated as 0 and counted.
  void command(const GripperPose& left_velocity, const GripperPose& right_velocity, double t);
  /// Advances to time t + dt (dt > 0). Returns true if a limit clipped this step.
  bool step(double t, double dt);

  const cable::PlanarCable& cable() const { return cable_; }
  /// The left gripper's (F's) jaw: closed clamps, open lets the cable slide through it beyond
  /// `jaw_friction` N (cable::PlanarCable::set_left_jaw). Takes effect from the next step.
  void set_left_jaw(bool closed, double jaw_friction) { cable_.set_left_jaw(closed, jaw_friction); }
  const GripperPose& left() const { return cable_.left(); }
  const GripperPose& right() const { return cable_.right(); }
  const GripperPose& left_velocity() const { return lv_; }
  const GripperPose& right_velocity() const { return rv_; }
  bool saturated() const { return saturated_; }
  bool command_stale(double t) const { return !has_command_ || t - command_time_ > options_.command_timeout; }

  struct Counters {
    std::uint64_t steps = 0, clipped_velocity = 0, clipped_workspace = 0, infeasible = 0, solve_failures = 0,
                  non_finite = 0, stale_steps = 0;
  };
  const Counters& counters() const { return counters_; }
  const std::string& last_failure() const { return last_failure_; }

  /// The target at given gripper poses: reached from the start shape by continuation along
  /// the straight pose path in `substeps` steps (so bistable shapes are the branch a straight
  /// motion reaches), which must be inside the workspace, feasible and stable. Throws
  /// std::invalid_argument saying which of these fails.
  static CableTarget target_at(const DualGripperOptions& options, const GripperPose& left, const GripperPose& right,
                               int K, int substeps = 40);

  /// Draws a random reachable target: each gripper displaced uniformly within
  /// +-translation_fraction * L per axis and rotated within +-rotation_rad from the start poses;
  /// accepted if inside the workspace, feasible, reached by continuation from the start
  /// shape in `substeps` steps, stable, and `accept(centreline)` holds (e.g. inside the image).
  /// Throws std::runtime_error after max_attempts failed draws.
  static CableTarget draw_target(const DualGripperOptions& options, std::mt19937_64& rng,
                                 double translation_fraction, double rotation_rad, int K,
                                 const std::function<bool(const std::vector<Eigen::Vector2d>&)>& accept,
                                 int max_attempts = 200, int substeps = 40);

 private:
  bool in_workspace(const GripperPose& p) const;
  GripperPose clip_workspace(const GripperPose& p, bool* clipped) const;

  DualGripperOptions options_;
  cable::PlanarCable cable_;
  GripperPose cmd_l_, cmd_r_, lv_, rv_;
  double command_time_ = 0.0;
  bool has_command_ = false;
  bool saturated_ = false;
  Counters counters_;
  std::string last_failure_;
};

}  // namespace pliant::hwsim
